"""The simulated rig, checked against geometry computed here with numpy."""

import lamina
import numpy as np
import pytest
from conftest import point_triangle_distance, ray_hits


@pytest.fixture(scope="module")
def exact():
    scene = lamina.load_scene("builtin:tabletop")
    return lamina.simulate(scene, noise=False, spacing=0.004)


def near_triangles(v, f, lo, hi, pad):
    tlo = v[f].min(axis=1)
    thi = v[f].max(axis=1)
    return f[np.all((thi >= lo - pad) & (tlo <= hi + pad), axis=1)]


def test_noise_free_points_lie_on_the_ground_truth(exact):
    v, f = exact.scene.ground_truth()
    pts = exact.cloud.points
    assert len(pts) > 20000
    rng = np.random.default_rng(0)
    for i in rng.choice(len(pts), 400, replace=False):
        p = pts[i]
        tri = near_triangles(v, f, p, p, 1e-4)
        assert len(tri), f"point {i} far from every triangle"
        d = point_triangle_distance(p, v[tri[:, 0]], v[tri[:, 1]], v[tri[:, 2]]).min()
        assert d < 1e-6, (i, d)


def test_nothing_lies_between_a_point_and_its_viewpoint(exact):
    v, f = exact.scene.ground_truth()
    pts, vps = exact.cloud.points, exact.cloud.viewpoints
    rng = np.random.default_rng(1)
    for i in rng.choice(len(pts), 300, replace=False):
        o, p = vps[i], pts[i]
        tri = near_triangles(v, f, np.minimum(o, p), np.maximum(o, p), 1e-6)
        t = ray_hits(o, p - o, v[tri[:, 0]], v[tri[:, 1]], v[tri[:, 2]])
        assert t.min() > 1 - 1e-6, (i, t.min())  # the first hit is the point itself


def test_log_and_cloud_agree_and_viewpoints_are_the_laser_centre(exact):
    log, cloud = exact.log, exact.cloud
    valid = (log.ranges >= 0.7) & (log.ranges <= 3.0)
    assert valid.sum() == len(cloud)
    np.testing.assert_array_equal(np.nonzero(valid)[0], cloud.scan)
    np.testing.assert_array_equal(np.nonzero(valid)[1], cloud.ray)
    # |point − viewpoint| is the range
    d = np.linalg.norm(cloud.points - cloud.viewpoints, axis=1)
    np.testing.assert_allclose(d, log.ranges[valid], atol=1e-12)


def test_a_plane_at_known_height_and_the_noise_statistics(tmp_path):
    (tmp_path / "plane.toml").write_text("[table]\nheight = 0.25\ncenter = [0.0, 0.9]\nsize = [2.5, 2.5]\n")
    scene = lamina.Scene.load(str(tmp_path / "plane.toml"))
    # straight-down sweep: γ = 0 throughout, laser 1.2 m above the plane
    he = lamina.HandEye()
    r = lamina.zyz_to_matrix(np.pi / 2, np.pi / 2, 0.0)
    pos = np.array([0.0, 0.9, 0.25 + 1.2]) - r @ he.matrix[:3, 3]
    p0 = np.r_[pos * 1000, 90, 90, 0]
    p1 = p0.copy()
    p1[0] += 200
    traj = lamina.Trajectory(np.vstack([p0, p1]), np.array([[1, 3000, 2.0]]))
    ex = lamina.simulate(scene, traj, noise=False)
    np.testing.assert_allclose(ex.cloud.points[:, 2], 0.25, atol=1e-9)
    noisy = lamina.simulate(scene, traj, noise=True, seed=5)
    # residual along each ray, bias removed per scan
    k = slice(60, 81)  # near the optical axis: true ranges within 1.6% of 1.2 m
    res = noisy.log.ranges[:, k] - ex.log.ranges[:, k]
    within = res - res.mean(axis=1, keepdims=True)
    sigma = np.sqrt((within**2).sum() / (within.size - res.shape[0]))
    want = 0.003 + (0.010 - 0.003) * (1.2 - 0.7) / (3.0 - 0.7)
    assert abs(sigma / want - 1) < 0.1, (sigma, want)
    bias = res.mean(axis=1)
    assert np.abs(bias).max() < 0.004 + 5 * want / np.sqrt(21)
    assert abs(bias.std() / np.sqrt(0.004**2 / 3 + want**2 / 21) - 1) < 0.1


def test_same_seed_same_log_and_chunking_does_not_matter():
    scene = lamina.load_scene("builtin:t")
    a = lamina.simulate(scene, seed=9, spacing=0.01)
    b = lamina.simulate(scene, seed=9, spacing=0.01, chunk=7)
    np.testing.assert_array_equal(a.log.ranges, b.log.ranges)
    c = lamina.simulate(scene, seed=10, spacing=0.01)
    assert not np.array_equal(a.log.ranges, c.log.ranges)


def test_scene_files_with_shared_meshes(tmp_path, shared):
    bunny = shared("meshes/bunny.obj")
    (tmp_path / "s.toml").write_text(
        f'[table]\nheight = 0.0\ncenter = [0.0, 0.9]\nsize = [1.2, 0.8]\n[[object]]\nmesh = "{bunny}"\nfit = 0.2\nposition = [0.1, 0.9]\nrotation_zyz_deg = [30, 0, 0]\n'
    )
    scene = lamina.Scene.load(str(tmp_path / "s.toml"))
    (name, v, f), = scene.objects()
    ext = v.max(0) - v.min(0)
    assert abs(v[:, 2].min()) < 1e-12 and abs(ext.max() - 0.2) < 1e-12
    res = lamina.simulate(scene, noise=False, spacing=0.0025)
    above = res.cloud.points[:, 2] > 0.005
    assert above.sum() > 1000
    assert np.all(np.abs(res.cloud.points[above, :2].mean(0) - [0.1, 0.9]) < 0.05)


def test_multi_pass_sweeps_see_more_of_the_objects():
    scene = lamina.load_scene("builtin:doll")
    one = lamina.simulate(scene, noise=False, passes=1, spacing=0.004)
    four = lamina.simulate(scene, noise=False, passes=4, spacing=0.004)
    above1 = (one.cloud.points[:, 2] > 0.003).sum()
    above4 = (four.cloud.points[:, 2] > 0.003).sum()
    assert above4 > 3 * above1
    assert len(np.unique(np.round(four.trajectory.poses_mm_deg[:, 3]))) == 4
