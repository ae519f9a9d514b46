"""Meshes and clouds of the neighbours, in and out: what every lamina function that takes a
mesh or a cloud accepts, by duck typing (no hard dependency on trimesh or Open3D), and
``to_trimesh`` / ``to_open3d`` to hand lamina's results over.

A mesh may be: a path (.ply, .obj, .stl), ``(V, F)``, anything with ``vertices`` and
``faces`` (lamina's :class:`~lamina.reconstruct.Mesh`, ``trimesh.Trimesh``), or anything
with ``vertices`` and ``triangles`` (``open3d.geometry.TriangleMesh``). A cloud may be a
:class:`~lamina.Cloud`, an ``n × 3`` array, anything with ``points`` (an Open3D
``PointCloud``, its ``normals`` kept when it has them) or ``vertices`` (a trimesh
``PointCloud`` or mesh: its vertices).

Must not: compute (it converts), or import trimesh or Open3D unless asked to build one.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from . import _lamina
from ._errors import InvalidInputError
from .cloud import Cloud

__all__ = ["mesh_arrays", "as_cloud", "points_array", "to_trimesh", "to_open3d"]


def mesh_arrays(mesh: Any, faces: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """``(V, F)`` as the core takes them (float64 n × 3, uint32 m × 3) from any mesh above;
    ``faces`` given: ``mesh`` is the vertices."""
    if faces is not None:
        v, f = mesh, faces
    elif isinstance(mesh, (str, os.PathLike)):
        return _lamina.read_mesh(os.fspath(mesh))
    elif isinstance(mesh, (tuple, list)) and len(mesh) == 2:
        v, f = mesh
    elif hasattr(mesh, "vertices") and hasattr(mesh, "faces"):
        v, f = mesh.vertices, mesh.faces
    elif hasattr(mesh, "vertices") and hasattr(mesh, "triangles"):
        v, f = mesh.vertices, mesh.triangles
    else:
        raise InvalidInputError(f"not a mesh: {type(mesh).__name__} (give a path, (V, F), a trimesh.Trimesh, an "
                                "open3d TriangleMesh or anything with vertices and faces)")
    v = np.ascontiguousarray(np.asarray(v), dtype=np.float64)
    f = np.asarray(f)
    if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or (f.size and f.shape[1] != 3):
        raise InvalidInputError(f"a mesh needs n × 3 vertices and m × 3 triangles, got {v.shape} and {f.shape}")
    if f.size and (f.min() < 0 or f.max() >= len(v)):
        raise InvalidInputError(f"a triangle refers to vertex {int(f.max()) if f.max() >= len(v) else int(f.min())} "
                                f"of {len(v)}")
    return v, np.ascontiguousarray(f.reshape(-1, 3), dtype=np.uint32)


def as_cloud(cloud: Any) -> Cloud:
    """A :class:`~lamina.Cloud` from any cloud above (a Cloud is returned as it is)."""
    if isinstance(cloud, Cloud):
        return cloud
    if isinstance(cloud, np.ndarray):
        return Cloud(np.asarray(cloud, dtype=np.float64))
    if hasattr(cloud, "points"):  # Open3D's PointCloud
        pts = np.asarray(cloud.points, dtype=np.float64)
        has = getattr(cloud, "has_normals", None)
        nrm = np.asarray(cloud.normals, dtype=np.float64) if callable(has) and has() else None
        return Cloud(pts, normals=nrm)
    if hasattr(cloud, "vertices"):  # trimesh's PointCloud (or a mesh's vertices)
        return Cloud(np.asarray(cloud.vertices, dtype=np.float64))
    try:
        return Cloud(np.asarray(cloud, dtype=np.float64).reshape(-1, 3))
    except (TypeError, ValueError):
        raise InvalidInputError(f"not a cloud: {type(cloud).__name__} (give a lamina.Cloud, an n × 3 array, an "
                                "open3d PointCloud or a trimesh PointCloud)") from None


def points_array(cloud: Any) -> np.ndarray:
    """The ``n × 3`` float64 points of any cloud above."""
    return np.ascontiguousarray(as_cloud(cloud).points, dtype=np.float64)


def to_trimesh(mesh: Any):
    """A ``trimesh.Trimesh`` of any mesh above (vertices and faces as they are: not merged
    or reordered)."""
    try:
        import trimesh
    except ImportError:
        raise InvalidInputError("to_trimesh needs trimesh: pip install trimesh") from None
    v, f = mesh_arrays(mesh)
    return trimesh.Trimesh(vertices=v, faces=f.astype(np.int64), process=False)


def to_open3d(x: Any):
    """An Open3D ``TriangleMesh`` of a mesh, or a ``PointCloud`` of a cloud (with its
    normals)."""
    try:
        import open3d as o3d
    except ImportError:
        raise InvalidInputError("to_open3d needs Open3D: pip install open3d") from None
    def mesh(v, f):
        return o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(v), o3d.utility.Vector3iVector(f.astype(np.int32)))

    if isinstance(x, (str, os.PathLike)):
        if not os.fspath(x).lower().endswith(".pcd"):
            v, f = _lamina.read_mesh(os.fspath(x))
            if len(f):
                return mesh(v, f)
        c = Cloud.read(x)
    elif not isinstance(x, (Cloud, np.ndarray)) and (
            hasattr(x, "faces") or hasattr(x, "triangles") or (isinstance(x, (tuple, list)) and len(x) == 2)):
        return mesh(*mesh_arrays(x))
    else:
        c = as_cloud(x)
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(c.points, dtype=np.float64)))
    if c.normals is not None:
        pc.normals = o3d.utility.Vector3dVector(np.asarray(c.normals, dtype=np.float64))
    return pc
