"""A reconstructed mesh against the truth (``lamina eval``): accuracy and completeness
(mean distances both ways on area-weighted samples), Chamfer-L1, Hausdorff, F-scores,
normal consistency, and the mesh's topology (manifold, boundary loops, components,
watertight, oriented, self-intersections, genus). Distances are metres and, under
``relative``, fractions of the truth's bounding-box diagonal. docs/eval.md explains each.
"""

from __future__ import annotations

import os

import numpy as np

from . import _lamina
from ._errors import ParseError
from .cloud import Cloud
from .interop import as_cloud, mesh_arrays

__all__ = ["evaluate", "topology", "read_truth", "sample_surface", "DISTANCES"]

DISTANCES = ("accuracy", "completeness", "chamfer_l1", "hausdorff")


def read_truth(path: str | os.PathLike):
    """A truth file → (vertices, faces or None, normals or None): a mesh (OBJ, PLY with
    faces, STL) or a dense point sample (PLY/PCD/OBJ points, normals used if present)."""
    try:
        v, f = _lamina.read_mesh(os.fspath(path))
        if len(f):
            return v, f, None
    except ParseError as e:
        if "no faces" not in str(e):
            raise
    c = Cloud.read(path)
    return c.points, None, c.normals


def evaluate(mesh, truth, samples: int = 100_000, seed: int = 0, taus=(0.001, 0.002, 0.005), threads: int = 0) -> dict:
    """``mesh``: any mesh of :mod:`lamina.interop` ((vertices, faces), a path, a trimesh or
    Open3D mesh). ``truth``: a mesh, a cloud (:class:`~lamina.Cloud` or an Open3D one:
    points, normals if any), or a path (see :func:`read_truth`).
    Returns the metrics as a dict (``relative`` holds the distances over the diagonal)."""
    v, f = mesh_arrays(mesh)
    if isinstance(truth, (str, os.PathLike)):
        tv, tf, tn = read_truth(truth)
    elif isinstance(truth, (tuple, list)) or hasattr(truth, "faces") or hasattr(truth, "triangles"):
        tv, tf = mesh_arrays(truth)
        tn = None
    else:
        c = as_cloud(truth)
        tv, tf, tn = c.points, None, c.normals
    tv = np.ascontiguousarray(tv, dtype=np.float64)
    tf = None if tf is None else np.ascontiguousarray(tf, dtype=np.uint32)
    tn = None if tn is None else np.ascontiguousarray(tn, dtype=np.float64)
    r = _lamina.evaluate_mesh(v, f, tv, tf, tn, samples, seed, list(taus), threads)
    d = r.to_dict()
    d["truth"] = "mesh" if tf is not None and len(tf) else "points"
    d["relative"] = {k: getattr(r, k) / r.diagonal if r.diagonal > 0 else float("nan") for k in DISTANCES}
    return d


def topology(vertices, faces) -> dict:
    """The mesh's topology as a dict, JSON-ready (see :func:`evaluate`)."""
    return _lamina.mesh_topology(np.ascontiguousarray(vertices, dtype=np.float64),
                                 np.ascontiguousarray(faces, dtype=np.uint32)).to_dict()


def sample_surface(vertices, faces, n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``n`` points uniform by area on a mesh, with the unit normal of the face each lies
    on: ``(points n × 3, normals n × 3)`` — the core's sampler (``TriMesh::sample_surface``,
    the one the accuracy metrics use). InvalidInputError when the mesh has no area."""
    return _lamina.mesh_sample_surface(np.ascontiguousarray(vertices, dtype=np.float64),
                                       np.ascontiguousarray(faces, dtype=np.uint32), n, seed)

