"""Surface reconstruction (``lamina reconstruct``): one triangle mesh per object.

Methods: ``scangrid`` — the scan-grid mesher (docs/meshing.md): neighbouring readings of
consecutive scans become triangles unless a depth jump or a grazing view separates them;
``quadedge`` — the thesis's incremental viewpoint triangulation made robust (an exact
quad-edge Delaunay triangulation in the scanner's 2D domain, lifted to the points);
``proximity`` — the mesh from proximity alone (independent set, graph Voronoi
diagram, planar embedding); ``watertight`` — a closed mesh from the rays (signed distance with free-space carving,
marching tetrahedra). The first two need each point's scan, ray and viewpoint: a ``.carmen`` log, a cloud written by
``lamina transform``/``simulate``, or — for ``lamina segment`` output, whose voxel grid
drops them — the raw points of each object, taken from the log (``--from``).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import _lamina
from ._errors import InvalidInputError
from .cloud import Cloud
from .workspace import object_files, staged

__all__ = ["METHODS", "Mesh", "scan_grid", "quad_edge", "proximity", "watertight", "smooth", "reconstruct", "object_points", "object_readings", "reconstruct_objects", "write_meshes", "reconstruct_dir"]

METHODS = ("quadedge", "scangrid", "proximity", "watertight")  # the first is the default: the best on bench_mesh


@dataclass
class Mesh:
    """A mesh and what made it (``info``: the mesher's counts and parameters)."""

    vertices: np.ndarray
    faces: np.ndarray
    info: dict = field(default_factory=dict)

    def write(self, path: str | os.PathLike) -> None:
        """.ply, .obj or .stl, atomically."""
        _lamina.write_mesh(os.fspath(path), self.vertices, self.faces)


def _has_grid(c: Cloud) -> bool:
    return c.scan is not None and c.ray is not None and c.viewpoints is not None


def _grid_cloud(cloud: Cloud, who: str) -> _lamina.Cloud:
    """The cloud as the grid meshers take it; a clear error without its scan grid."""
    if not _has_grid(cloud):
        raise InvalidInputError(f"{who} needs each point's scan, ray and viewpoint: give a .carmen log or a cloud from "
                         "`lamina transform`/`simulate` (the voxel grid of `lamina segment` drops them; use --from LOG)")
    return cloud._core()


def _result(r: _lamina.GridMesh | _lamina.ProximityMesh, method: str) -> Mesh:
    """A mesher's record as a Mesh; its other fields (``pass_`` as ``pass``) go to ``info``."""
    info = {k.rstrip("_"): getattr(r, k) for k in type(r).__match_args__ if k not in ("vertices", "faces")}
    return Mesh(r.vertices, r.faces, {"method": method, **info})


def scan_grid(cloud: Cloud, max_edge: float | None = None, min_view_cos: float = 0.1, overlap: float | None = None,
              pass_jump: float = 20.0, zip: bool = True) -> Mesh:
    """The scan-grid mesher on a cloud that knows its scans, rays and viewpoints; the
    passes of a multi-pass sweep are merged (overlaps removed, seams zippered unless
    ``zip=False``)."""
    r = _lamina.scan_grid_mesh(_grid_cloud(cloud, "the scan-grid mesher"), max_edge, min_view_cos, overlap, pass_jump, zip)
    return _result(r, "scangrid")


def smooth(cloud: Cloud, radius: float) -> Cloud:
    """The cloud's points projected by MLS (order 2, ``radius``), each keeping its scan,
    ray and viewpoint (points MLS cannot fit are dropped)."""
    from . import filter as F

    pts, _, _, src = F.moving_least_squares(np.ascontiguousarray(cloud.points, dtype=np.float64), radius)
    pick = lambda a: None if a is None else a[src]  # noqa: E731
    return Cloud(points=pts, viewpoints=pick(cloud.viewpoints), scan=pick(cloud.scan), ray=pick(cloud.ray))


def quad_edge(cloud: Cloud, max_edge: float | None = None, min_view_cos: float = 0.1, overlap: float | None = None,
              pass_jump: float = 20.0, zip: bool = True) -> Mesh:
    """The robust incremental viewpoint triangulation (docs/meshing.md); passes merged as
    :func:`scan_grid` merges them."""
    r = _lamina.viewpoint_mesh(_grid_cloud(cloud, "the viewpoint triangulation"), max_edge, min_view_cos, overlap,
                               pass_jump, zip)
    return _result(r, "quadedge")


def proximity(cloud: Cloud, k: int = 8, h: int = 3, max_face: int = 6) -> Mesh:
    """The mesh from proximity alone (Dumitriu et al.): sites of an h-hop independent set
    of the neighbour graph, joined where their graph-Voronoi cells touch, faces from a
    planar embedding (docs/meshing.md). Works on any cloud; uses the scan grid if known."""
    r = _lamina.proximity_mesh(cloud._core(), k, h, max_face)
    return _result(r, "proximity")


def watertight(cloud: Cloud, voxel: float = 0.0025, truncation: float = 0.01, floor: float | None = None,
               shadow_depth: float = 0.03, min_component: float = 0.0, free: Cloud | None = None,
               close_gaps: float = 0.03) -> Mesh:
    """A closed, oriented, manifold mesh of the readings (each needs its viewpoint): what
    the rays saw is kept, what they never reached is closed (docs/meshing.md). ``free``:
    readings around the object (the table's, a neighbour's) whose rays only carve free
    space. The smallest closed components, together under ``min_component`` of the total
    volume, are dropped (off by default: the closing makes one component per object)."""
    if cloud.viewpoints is None or (free is not None and free.viewpoints is None):
        raise InvalidInputError("watertight closing needs each point's viewpoint")
    v, f = _lamina.watertight_mesh(cloud._core(), voxel, truncation, floor, 64_000_000, shadow_depth, min_component,
                                   None if free is None else free._core(), close_gaps)
    return Mesh(v, f, {"method": "watertight", "voxel": voxel, "truncation": truncation, "floor": floor,
                       "shadow_depth": shadow_depth, "min_component": min_component, "close_gaps": close_gaps})


def reconstruct(cloud: Cloud, method: str = "quadedge", mls: float | None = 0.015, **kw) -> Mesh:
    """One mesh from a cloud by ``method`` (see :data:`METHODS`). ``mls``: first project
    the points by moving least squares over this radius (the pipeline's default, 1.5 cm;
    ``None`` or 0 meshes the readings as they are) — it halves the mesh's distance to the
    surface on LMS400 data (docs/meshing.md)."""
    from .interop import as_cloud

    cloud = as_cloud(cloud)
    if method not in METHODS:
        raise InvalidInputError(f"method '{method}' is not one of {', '.join(METHODS)}")
    if method == "watertight":  # the signed distance averages the noise itself
        return watertight(cloud, **kw)
    if mls:
        cloud = smooth(cloud, mls)
    meshers: dict[str, Callable[..., Mesh]] = {"quadedge": quad_edge, "scangrid": scan_grid, "proximity": proximity}
    mesher = meshers[method]
    m = mesher(cloud, **kw)
    m.info["mls"] = mls or 0.0
    return m


def object_points(raw: Cloud, obj: Cloud, radius: float) -> Cloud:
    """The raw points (with their scan, ray and viewpoint) within ``radius`` of an
    object's (filtered, voxelised) points: the readings the object was made of."""
    from .neighbors import KdTree

    t = KdTree(np.ascontiguousarray(obj.points, dtype=np.float64))
    _, d = t.knn(np.ascontiguousarray(raw.points, dtype=np.float64), 1)
    keep = np.flatnonzero(d[:, 0] <= radius)
    pick = lambda a: None if a is None else a[keep]  # noqa: E731
    return Cloud(points=raw.points[keep], normals=pick(raw.normals), viewpoints=pick(raw.viewpoints),
                 scan=pick(raw.scan), ray=pick(raw.ray))


def reconstruct_objects(objects, raw: Cloud | None = None, leaf: float = 0.003, method: str = "quadedge",
                        mls: float | None = 0.015, folder: str | os.PathLike | None = None, **kw) -> dict[str, Mesh]:
    """One mesh per object of ``objects`` (name → its cloud, as the segmentation gave it).
    Objects without their scan grid (the voxel grid drops it) are rebuilt from ``raw``
    (the log's cloud): its points within √3 voxel ``leaf`` of them; the watertight and
    proximity meshers take them as they are when there is no ``raw``. ``folder``: where
    the objects' files are, for messages."""
    meshes = {}
    for name, c in objects.items():
        if raw is not None:
            c = object_readings(c, raw, leaf)
        elif not _has_grid(c) and method not in ("watertight", "proximity"):
            where = Path(folder) / name if folder is not None else name
            raise InvalidInputError(f"{where}: the voxel grid dropped the scan grid; give the log with --from LOG")
        meshes[name] = reconstruct(c, method, mls, **kw)
    return meshes


def object_readings(obj: Cloud, raw: Cloud, leaf: float) -> Cloud:
    """What an object is meshed from: the object itself when it kept its scan grid, else
    the log's points within √3 voxel ``leaf`` of it (:func:`object_points`)."""
    return obj if _has_grid(obj) else object_points(raw, obj, np.sqrt(3.0) * leaf)


def write_meshes(meshes: dict[str, Mesh], out_dir: str | os.PathLike) -> None:
    """Every mesh to ``out_dir/NAME`` (all written, or none)."""
    with staged(out_dir) as stage:
        for name, m in meshes.items():
            m.write(stage / name)


def reconstruct_dir(seg_dir: str | os.PathLike, out_dir: str | os.PathLike, raw: Cloud | None = None,
                    method: str = "quadedge", mls: float | None = 0.015, **kw) -> dict[str, Mesh]:
    """Meshes every ``object_NN.ply`` of a ``lamina segment`` directory into
    ``out_dir/object_NN.ply`` (all written, or none), as :func:`reconstruct_objects`
    does with the voxel leaf of the directory's ``config.toml`` (3 mm without one)."""
    from .segmentation import folder_leaf

    seg_dir = Path(seg_dir)
    files = object_files(seg_dir)
    if not files:
        raise FileNotFoundError(f"{seg_dir}: no object_NN.ply (is it a `lamina segment` output?)")
    objects = {f.name: Cloud.read(f.path) for f in files}
    meshes = reconstruct_objects(objects, raw, folder_leaf(seg_dir), method, mls, seg_dir, **kw)
    write_meshes(meshes, out_dir)
    return meshes
