"""Filters against independent numpy computations and PCL's published numbers."""

import lamina
import numpy as np
import pytest
from lamina import filter as F


@pytest.fixture(scope="module")
def blob():
    rng = np.random.default_rng(0)
    return np.vstack([rng.normal(0, 0.05, (1500, 3)), rng.uniform(-1, 1, (60, 3))])


def brute_knn(p, k):
    d = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=2)
    idx = np.argsort(d, axis=1, kind="stable")[:, :k]
    return idx, np.take_along_axis(d, idx, 1)


def test_knn_matches_brute_force(blob):
    idx, dist = F.knn(blob, 8)
    bi, bd = brute_knn(blob, 8)
    np.testing.assert_allclose(dist, bd, atol=1e-12)
    assert (idx[:, 0] == np.arange(len(blob))).all()
    with pytest.raises(lamina.InvalidInputError, match="k = 2000"):
        F.knn(blob, 2000)


def test_statistical_outlier_matches_its_definition(blob):
    k, m = 10, 1.0
    kept, means, thr = F.statistical_outlier(blob, mean_k=k, stddev_mul=m)
    _, bd = brute_knn(blob, k + 1)
    mean = bd[:, 1:].mean(1)
    np.testing.assert_allclose(means, mean, atol=1e-12)
    want_thr = mean.mean() + m * mean.std(ddof=1)
    assert abs(thr - want_thr) < 1e-12
    np.testing.assert_array_equal(kept, np.nonzero(mean <= want_thr)[0])
    neg, _, _ = F.statistical_outlier(blob, mean_k=k, stddev_mul=m, negative=True)
    assert len(kept) + len(neg) == len(blob)


def test_radius_outlier_and_pass_through(blob):
    kept = F.radius_outlier(blob, 0.05, 5)
    d = np.linalg.norm(blob[:, None] - blob[None], axis=2)
    np.testing.assert_array_equal(kept, np.nonzero((d <= 0.05).sum(1) - 1 >= 5)[0])
    pts = blob.copy()
    pts[3] = np.nan
    k = F.pass_through(pts, "z", -0.02, 0.03)
    z = pts[:, 2]
    np.testing.assert_array_equal(k, np.nonzero((z >= -0.02) & (z <= 0.03))[0])
    kn = F.pass_through(pts, "z", -0.02, 0.03, negative=True)
    assert 3 not in kn and len(k) + len(kn) == len(pts) - 1
    kb = F.crop_box(pts, [-0.1, -0.1, -0.1], [0.1, 0.1, 0.1])
    np.testing.assert_array_equal(kb, np.nonzero(np.all(np.abs(pts) <= 0.1, axis=1))[0])


def test_voxel_grid_centroids_and_counts(blob):
    leaf = 0.03
    out = F.voxel_grid(blob, [leaf])
    cells = np.floor(blob.astype(np.float32) * np.float32(1 / np.float32(leaf))).astype(np.int64)
    uniq, inv = np.unique(cells, axis=0, return_inverse=True)
    assert len(out.points) == len(uniq)
    cent = np.zeros((len(uniq), 3))
    np.add.at(cent, inv.ravel(), blob)
    cent /= np.bincount(inv.ravel())[:, None]
    key = lambda a: np.lexsort((a[:, 0], a[:, 1], a[:, 2]))  # noqa: E731  (z-major, x fastest, as the voxel index)
    np.testing.assert_allclose(out.points, cent[key(uniq)], atol=1e-12)
    dense = F.voxel_grid(blob, [leaf], min_points_per_voxel=5)
    assert len(dense.points) == (np.bincount(inv.ravel()) >= 5).sum()
    for bad in ([0.0], [-0.01], [0.01, 0.0, 0.01]):
        with pytest.raises(lamina.InvalidInputError, match="leaf"):
            F.voxel_grid(blob, bad)


def test_normals_point_toward_the_viewpoint():
    rng = np.random.default_rng(1)
    xy = rng.uniform(-1, 1, (2000, 2))
    pts = np.column_stack([xy, 0.3 * xy[:, 0]])  # plane z = 0.3 x
    n, curv = F.estimate_normals(pts, k=12, viewpoint=[0, 0, -5])
    want = np.array([0.3, 0, -1]) / np.linalg.norm([0.3, 0, -1])
    np.testing.assert_allclose(n, np.tile(want, (len(pts), 1)), atol=1e-8)  # eigen-solver accuracy
    assert np.abs(curv).max() < 1e-12
    vps = np.tile([0, 0, 5.0], (len(pts), 1))
    n2, _ = F.estimate_normals(pts, radius=0.1, viewpoints=vps)
    np.testing.assert_allclose(n2, -n, atol=1e-8)


def test_mls_flattens_noise_on_a_plane_and_upsamples():
    rng = np.random.default_rng(2)
    xy = rng.uniform(-0.2, 0.2, (3000, 2))
    pts = np.column_stack([xy, rng.normal(0, 0.002, 3000)])
    p, n, c, src = F.moving_least_squares(pts, 0.03)
    assert len(p) == 3000 and (src == np.arange(3000)).all()
    assert np.abs(p[:, 2]).std() < 0.25 * pts[:, 2].std()
    assert np.quantile(np.abs(np.abs(n[:, 2]) - 1), 0.95) < 0.01  # the domain border extrapolates
    up, _, _, s2 = F.moving_least_squares(pts[:100], 0.03, upsampling="sample_local_plane", upsampling_radius=0.01, upsampling_step=0.005)
    assert len(up) > 100 and set(np.unique(s2)) <= set(range(100))


def test_pcl_numbers_through_the_python_api(shared):
    bun = lamina.Cloud.read(shared("pcl/bun0.pcd")).points
    assert len(F.pass_through(bun, "z", 0.05, 0.1)) == 42
    assert len(F.voxel_grid(bun, [0.02]).points) == 103
    assert len(F.voxel_grid(bun, [0.02], filter_axis="z", filter_limits=(0.05, 0.1)).points) == 14
    assert len(F.statistical_outlier(bun, 50, 1.0)[0]) == 352
    _, n, c, _ = F.moving_least_squares(bun, 0.03)
    np.testing.assert_allclose(np.abs(n[0]), [0.111894, 0.594906, 0.795969], atol=1e-3)
    assert abs(c[0] - 0.012019) < 1e-3
    v, f = lamina.segmentation.convex_hull_3d(bun)
    assert len(f) == 206
    mug = lamina.Cloud.read(shared("pcl/table_scene_mug_stereo_textured.pcd")).points
    assert len(F.pass_through(mug, "z", 0.0, 1.1)) == 139656
    assert len(F.pass_through(mug, "z", 0.0, 1.5)) == 139897


def test_bad_inputs_are_errors_or_documented_empty_results():
    with pytest.raises(lamina.InvalidInputError, match="mean_k"):
        F.statistical_outlier(np.zeros((5, 3)), mean_k=10)
    with pytest.raises(lamina.InvalidInputError, match="n × 3"):
        F.pass_through(np.zeros((5, 2)))
    nan = np.full((10, 3), np.nan)
    assert len(F.pass_through(nan)) == 0
    assert len(F.voxel_grid(nan, [0.01]).points) == 0
    with pytest.raises(lamina.InvalidInputError, match="limits"):
        F.pass_through(np.zeros((3, 3)), "z", 1.0, 0.0)
    with pytest.raises(lamina.InvalidInputError, match="axis"):
        F.pass_through(np.zeros((3, 3)), "w")
    empty = np.zeros((0, 3))
    assert len(F.pass_through(empty)) == 0 and len(F.voxel_grid(empty, [0.01]).points) == 0
