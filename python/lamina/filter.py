"""Point filters with PCL's semantics (numpy in, numpy out; indices are int64 into the
input). The heavy work runs in the Rust core (``crates/lamina/src/filter``).

Functions
---------
pass_through(points, axis="z", min, max, negative=False) -> kept indices
crop_box(points, min, max, negative=False) -> kept indices
statistical_outlier(points, mean_k=50, stddev_mul=1.0, negative=False) -> (kept, mean distances, threshold)
radius_outlier(points, radius, min_neighbors, negative=False) -> kept indices
voxel_grid(points or cloud, leaf, mode="centroid", min_points_per_voxel=0, ...) -> Cloud
estimate_normals(points, k=None | radius=None, viewpoints=None, viewpoint=(0,0,0)) -> (normals, curvature)
moving_least_squares(points, search_radius, polynomial_order=2, upsampling="none", ...) -> (points, normals, curvature, source)
knn(points, k, queries=None) -> (indices n × k, distances n × k)

Examples
--------
>>> import numpy as np
>>> from lamina.filter import pass_through
>>> pts = np.array([[0, 0, 0.0], [0, 0, 1.0], [0, 0, np.nan]])
>>> pass_through(pts, "z", 0.5, 2.0).tolist()
[1]
"""

from __future__ import annotations

import numpy as np

from . import _lamina
from ._lamina import (
    crop_box,
    estimate_normals,
    knn,
    moving_least_squares,
    pass_through,
    radius_outlier,
    statistical_outlier,
)
from .cloud import Cloud

__all__ = [
    "pass_through",
    "crop_box",
    "statistical_outlier",
    "radius_outlier",
    "voxel_grid",
    "estimate_normals",
    "moving_least_squares",
    "knn",
]


def voxel_grid(cloud: Cloud | np.ndarray, leaf: float | list[float], mode: str = "centroid", min_points_per_voxel: int = 0,
               filter_axis: str | None = None, filter_limits: tuple[float, float] | None = None,
               filter_negative: bool = False) -> Cloud:
    """PCL's VoxelGrid on a cloud (or an n × 3 array of points): one point per occupied
    voxel of size ``leaf`` (one number or three), the centroid or the voxel centre
    (``mode``); normals, viewpoints, curvature and intensity averaged when the cloud
    has them."""
    c = cloud if isinstance(cloud, Cloud) else Cloud(np.asarray(cloud))
    leaf = [float(x) for x in np.broadcast_to(np.asarray(leaf, dtype=np.float64), (3,))]
    return Cloud._from_core(_lamina.voxel_grid(c._core(), leaf, mode, min_points_per_voxel, filter_axis, filter_limits,
                                               filter_negative))
