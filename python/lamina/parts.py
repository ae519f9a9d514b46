"""Parts of a mesh from the Reeb graph of its geodesic integral (``lamina parts``); the
core's ``parts`` module does the work (docs/parts.md: the Reeb graph simplified by
persistence, arcs cut at necks; not yet the construction's parts on most scans).
Outputs: the mesh with a per-face ``part`` property (PLY), one mesh per part, and the
Reeb graph as JSON.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from . import _lamina
from ._errors import InvalidInputError
from .workspace import Workspace, staged

__all__ = ["segment_parts", "geodesic_distances", "part_areas", "write_labelled_ply", "read_labelled_ply", "write_parts", "part_labels"]


def segment_parts(vertices, faces=None, bases: int = 150, levels: int = 16, min_area: float = 0.03) -> _lamina.Parts:
    """A mesh's parts: μ per vertex, the part of each face, the Reeb graph (docs/parts.md).
    ``(vertices, faces)``, or one mesh of :mod:`lamina.interop` (a trimesh, an Open3D mesh …)."""
    from .interop import mesh_arrays

    v, f = mesh_arrays(vertices, faces)
    return _lamina.segment_parts(v, f, bases, levels, min_area)


def geodesic_distances(vertices, faces, source: int, refine: bool = True) -> np.ndarray:
    """Distances over the surface from vertex ``source`` (fast marching across the faces,
    refined by default; docs/parts.md); ``inf`` off its component."""
    if not 0 <= int(source) < 2**32:
        raise InvalidInputError(f"geodesics: source vertex {source} out of range")
    return _lamina.geodesic_distances(np.ascontiguousarray(vertices, dtype=np.float64),
                                      np.ascontiguousarray(faces, dtype=np.uint32), int(source), refine)


def part_areas(vertices, faces, face_part, parts: int | None = None) -> list[float]:
    """The area (m²) of each part 0..``parts`` (default: one more than the largest label)."""
    v, f = np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64)
    lab = np.asarray(face_part, dtype=np.int64)
    if lab.shape != (len(f),):
        raise InvalidInputError(f"{len(lab)} part labels for {len(f)} faces")
    n = int(lab.max()) + 1 if parts is None and len(lab) else (parts or 0)
    a = 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)
    return [float(x) for x in np.bincount(lab, weights=a, minlength=n)[:n]]


def write_labelled_ply(path: str | os.PathLike, vertices, faces, part) -> None:
    """Binary little-endian PLY: float64 x y z per vertex; per face the vertex list and a
    ``uint part`` property."""
    v = np.ascontiguousarray(vertices, dtype="<f8")
    f = np.ascontiguousarray(faces, dtype="<u4")
    head = ("ply\nformat binary_little_endian 1.0\ncomment lamina parts\n"
            f"element vertex {len(v)}\nproperty double x\nproperty double y\nproperty double z\n"
            f"element face {len(f)}\nproperty list uchar uint vertex_indices\nproperty uint part\nend_header\n")
    rec = np.zeros(len(f), dtype=[("n", "u1"), ("i", "<u4", (3,)), ("part", "<u4")])
    rec["n"], rec["i"], rec["part"] = 3, f, np.asarray(part, dtype="<u4")
    with open(path, "wb") as fh:
        fh.write(head.encode())
        fh.write(v.tobytes())
        fh.write(rec.tobytes())


def read_labelled_ply(path: str | os.PathLike):
    """The mesh and per-face parts of a ``labelled.ply`` written by :func:`write_labelled_ply`
    → ``(V, F, part)``; a clear error for any other file."""
    data = Path(path).read_bytes()
    if b"end_header\n" not in data[:4096]:
        raise InvalidInputError(f"{path}: not a PLY file")
    head, body = data.split(b"end_header\n", 1)
    if b"comment lamina parts" not in head or b"property uint part" not in head:
        raise InvalidInputError(f"{path}: not a labelled mesh of `lamina parts` (no per-face part property)")
    try:
        nv = int(head.split(b"element vertex ")[1].split()[0])
        nf = int(head.split(b"element face ")[1].split()[0])
    except (IndexError, ValueError):
        raise InvalidInputError(f"{path}: a malformed PLY header") from None
    rec_t = np.dtype([("n", "u1"), ("i", "<u4", (3,)), ("part", "<u4")])
    if len(body) != 24 * nv + rec_t.itemsize * nf:
        raise InvalidInputError(f"{path}: the file is truncated or has extra bytes")
    v = np.frombuffer(body[: 24 * nv], dtype="<f8").reshape(nv, 3).copy()
    rec = np.frombuffer(body[24 * nv:], dtype=rec_t, count=nf)
    if (rec["n"] != 3).any() or (rec["i"] >= nv).any():
        raise InvalidInputError(f"{path}: faces must be triangles over the file's vertices")
    return v, rec["i"].astype(np.uint32), rec["part"].astype(np.uint32)


def write_parts(vertices, faces, result: _lamina.Parts, out_dir: str | os.PathLike) -> dict:
    """Writes ``labelled.ply``, ``part_NN.ply`` and ``reeb.json`` into ``out_dir`` (all or
    nothing: staged beside it, then moved in)."""
    out_dir = Path(out_dir)
    v, f = np.asarray(vertices), np.asarray(faces)
    fp = np.asarray(result.face_part)
    with staged(out_dir, beside=True) as stage:
        write_labelled_ply(stage / "labelled.ply", v, f, fp)
        names = []
        for k in range(result.parts):
            sub = f[fp == k]
            used, inv = np.unique(sub, return_inverse=True)
            name = f"part_{k:02d}.ply"
            _lamina.write_mesh(os.fspath(stage / name), np.ascontiguousarray(v[used]),
                               np.ascontiguousarray(inv.reshape(-1, 3).astype(np.uint32)))
            names.append(name)
        nodes = result.nodes
        graph = {"nodes": [{"id": i, "mu": list(n.mu), "band": n.band, "area": n.area,
                            "position": list(n.centroid), "part": n.part} for i, n in enumerate(nodes)],
                 "arcs": [{"from": int(a), "to": int(b), "part": int(nodes[a].part) if nodes[a].part == nodes[b].part else None}
                          for a, b in result.arcs],
                 "parts": [{"id": k, "file": names[k], "faces": int((fp == k).sum()), "area": area}
                           for k, area in enumerate(part_areas(v, f, fp, result.parts))]}
        (stage / "reeb.json").write_text(json.dumps(graph, indent=1))
    return {"labelled": out_dir / "labelled.ply", "parts": [out_dir / n for n in names], "graph": out_dir / "reeb.json"}


def part_labels(folder: str | os.PathLike, number: int, faces: int):
    """The per-face parts of object ``number`` that `lamina parts` (or the pipeline) left
    in ``parts/object_NN/labelled.ply`` of ``folder`` or of its parent (a run folder's
    ``closed/``); None when there are none. Labels for another mesh (a face count other
    than ``faces``) are an error, not a guess."""
    folder = Path(folder)
    for root in (folder, folder.parent):
        lp = Workspace(root).parts_dir(number) / "labelled.ply"
        if lp.exists():
            _, f, labels = read_labelled_ply(lp)
            if len(f) != faces:
                raise InvalidInputError(f"{lp}: parts of a mesh of {len(f)} faces, not of object {number} "
                                        f"({faces} faces): run `lamina parts` on it again")
            return labels
    return None
