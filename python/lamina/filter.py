"""Point filters with PCL's semantics (numpy in, numpy out; indices are int64 into the
input). The heavy work runs in the Rust core (``crates/lamina/src/filter``).

Functions
---------
pass_through(points, axis="z", min, max, negative=False) -> kept indices
crop_box(points, min, max, negative=False) -> kept indices
statistical_outlier(points, mean_k=50, stddev_mul=1.0, negative=False) -> (kept, mean distances, threshold)
radius_outlier(points, radius, min_neighbors, negative=False) -> kept indices
voxel_grid(points, leaf, mode="centroid", min_points_per_voxel=0, ...) -> dict cloud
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

from ._lamina import (
    crop_box,
    estimate_normals,
    knn,
    moving_least_squares,
    pass_through,
    radius_outlier,
    statistical_outlier,
    voxel_grid,
)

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
