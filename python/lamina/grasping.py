"""Grasps for a parallel-jaw gripper (default Schunk PG 70) on meshes, per part
(``lamina grasps``). The planning runs in the Rust core (``lamina::grasp``); see
docs/grasping.md for the method, the score and the gripper file.

Each grasp is a dict: ``part``, ``score`` (0–1), the gripper's TCP frame at the grasp
(``position`` m, ``quaternion_xyzw``, ``zyz_deg``, 4 × 4 ``matrix``; x closes, z approaches,
origin midway between the contacts), ``closing_axis``, ``approach``, ``opening`` (m, to
command before closing), ``width``, ``contacts``, ``normals``, ``friction_angle_deg``,
``force`` (N, to hold the weight).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from . import _lamina
from .interop import mesh_arrays
from .workspace import Workspace, object_files, write_text_atomic

__all__ = ["DEFAULT_GRIPPER", "plan_grasps", "grasps_for_meshes", "object_grasps", "grasps_document", "grasps_for_dir",
           "write_json"]

DEFAULT_GRIPPER = _lamina.default_gripper_toml()


def plan_grasps(mesh, parts=None, obstacles=(), gripper: str | os.PathLike | None = None,
                table_z: float | None = None, friction: float = 0.4, **kw) -> _lamina.GraspPlan:
    """Ranked grasps on ``mesh`` (any mesh of :mod:`lamina.interop`: a path, ``(V, F)``, a
    trimesh or Open3D mesh), per part (``parts``: one label per face), avoiding
    ``obstacles`` (meshes too) and the table plane ``z = table_z``.
    ``gripper``: a gripper TOML file (default: the PG 70). Options: ``samples``,
    ``approaches``, ``clearance``, ``density`` (kg/m³), ``mass`` (kg), ``per_part``, ``seed``."""
    v, f = mesh_arrays(mesh)
    obs = [mesh_arrays(o) for o in obstacles]
    text = None if gripper is None else Path(gripper).read_text()
    labels = None if parts is None else np.ascontiguousarray(parts, dtype=np.uint32)
    return _lamina.plan_grasps(v, f, labels, obs, text, os.fspath(gripper) if gripper else "gripper",
                               friction=friction, table_z=table_z, **kw)


def grasps_for_meshes(meshes: dict, gripper=None, table_z: float | None = None, parts: dict | None = None,
                      progress=None, **kw) -> dict:
    """Grasps for every mesh of ``meshes`` (name → ``(V, F)``), each avoiding the others and
    the table plane ``z = table_z``; per part where ``parts`` (name → one label per face)
    has the mesh. ``progress(done, total)`` after each mesh. The grasps.json document
    (:func:`grasps_document` of :func:`object_grasps` for each)."""
    entries = []
    for i in range(len(meshes)):
        entries.append(object_grasps(meshes, i, gripper, table_z, parts, **kw))
        if progress is not None:
            progress(i + 1, len(meshes))
    return grasps_document(table_z, entries)


def object_grasps(meshes: dict, i: int, gripper=None, table_z: float | None = None, parts: dict | None = None,
                  **kw) -> dict:
    """Mesh ``i`` of ``meshes``'s entry of grasps.json (its grasps, avoiding the others and
    the table), with the gripper's description under ``"gripper"`` — one object's share of
    :func:`grasps_for_meshes`, for running the objects apart."""
    items = list(meshes.items())
    name, m = items[i]
    others = [o for j, (_, o) in enumerate(items) if j != i]
    r = plan_grasps(m, (parts or {}).get(name), others, gripper, table_z, **kw).to_dict()
    return {"file": name, **r}


def grasps_document(table_z: float | None, entries: list[dict]) -> dict:
    """grasps.json from the objects' :func:`object_grasps` entries, in order."""
    objects: list[dict] = []
    out: dict = {"table_z": table_z, "objects": objects}
    for e in entries:
        e = dict(e)
        out["gripper"] = e.pop("gripper")
        objects.append(e)
    return out


def grasps_for_dir(d: str | os.PathLike, gripper=None, table_z: float | None = None, **kw) -> dict:
    """Grasps for every ``object_NN.ply`` of a directory, each avoiding the others (and the
    table: ``table_z``, or the plane of a `lamina segment` summary there, in its
    ``segment/`` or in the ``segment/`` beside it — a run folder's ``closed/``), per part where ``parts/object_NN/labelled.ply`` is there or beside the
    directory (:func:`part_labels`). A `lamina parts` output folder (``labelled.ply``, no
    objects) gives its mesh's grasps per part."""
    from .parts import part_labels, read_labelled_ply

    ws = Workspace(d)
    files = object_files(d)
    tz = table_z if table_z is not None else ws.table_z()
    if tz is None:  # a run folder's closed/ or meshes/: its segment/ is beside it
        tz = Workspace(Path(d).resolve().parent).table_z()
    labelled = Path(d) / "labelled.ply"
    if not files and labelled.exists():
        v, f, labels = read_labelled_ply(labelled)
        return grasps_for_meshes({labelled.name: (v, f)}, gripper, tz, {labelled.name: labels}, **kw)
    if not files:
        raise FileNotFoundError(f"{d}: no object_NN.ply meshes (nor a `lamina parts` labelled.ply)")
    meshes = {f.name: mesh_arrays(f.path) for f in files}
    parts = {}
    for f in files:
        labels = part_labels(d, f.number, len(meshes[f.name][1]))
        if labels is not None:
            parts[f.name] = labels
    return grasps_for_meshes(meshes, gripper, tz, parts, **kw)


def write_json(result: dict, path: str | os.PathLike) -> None:
    """Writes the result as JSON, atomically."""
    write_text_atomic(path, json.dumps(result, indent=1))
