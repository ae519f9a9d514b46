"""Segmentation: steps against hand-made cases, PCL's tutorial on real LMS400 data, the
simulated tabletop against its ground truth, and the `lamina segment` command."""

import json

import lamina
import numpy as np
import pytest
from conftest import point_triangle_distance
from lamina import segmentation as S


def test_ransac_finds_a_known_plane_and_returns_none_without_one():
    rng = np.random.default_rng(0)
    xy = rng.uniform(-1, 1, (3000, 2))
    plane = np.column_stack([xy, 0.2 + 0.1 * xy[:, 0] + rng.normal(0, 0.001, 3000)])
    noise = rng.uniform(-1, 1, (1000, 3))
    pts = np.vstack([plane, noise])
    coeff, inl = S.ransac_plane(pts, 0.005, seed=3)
    n = np.array([-0.1, 0, 1]) / np.linalg.norm([-0.1, 0, 1])
    c = np.array(coeff)
    c *= np.sign(c[2])
    np.testing.assert_allclose(c[:3], n, atol=2e-3)
    assert abs(c[3] + 0.2 * n[2]) < 2e-3
    assert (inl < 3000).mean() > 0.99 and len(inl) > 2900
    again = S.ransac_plane(pts, 0.005, seed=3)
    np.testing.assert_array_equal(again[1], inl)
    # constrained to a vertical normal, the tilted plane (5.7°) is refused at 2°
    r = S.ransac_plane(pts, 0.005, axis=[0, 0, 1], eps_angle=np.radians(2), seed=1)
    assert r is None or len(r[1]) < 1500
    assert S.ransac_plane(np.zeros((2, 3)), 0.01) is None
    with pytest.raises(lamina.InvalidInputError, match="threshold"):
        S.ransac_plane(pts, 0.0)


def test_hull_prism_and_clusters_on_a_hand_made_table():
    # a 1 × 1 table at z = 0, two boxes standing on it, one box beside it
    rng = np.random.default_rng(1)
    table = np.column_stack([rng.uniform(0, 1, (4000, 2)), np.zeros(4000)])
    box = lambda c, n: c + rng.uniform(-0.05, 0.05, (n, 3))  # noqa: E731
    a, b, out = box([0.2, 0.2, 0.1], 300), box([0.7, 0.6, 0.1], 500), box([1.5, 0.5, 0.1], 200)
    pts = np.vstack([table, a, b, out])
    coeff = [0.0, 0.0, 1.0, 0.0]
    hull_i = S.convex_hull_2d(table[:, :2])
    hull = table[hull_i]
    inside = S.polygonal_prism(pts, coeff, hull, 0.01, 0.5)
    np.testing.assert_array_equal(inside, np.arange(4000, 4800))
    cl = S.euclidean_clusters(pts, 0.03, 50, 10000, indices=inside)
    assert [len(c) for c in cl] == [500, 300]
    np.testing.assert_array_equal(cl[0], np.arange(4300, 4800))
    # the square's hull has its 4 corners (up to sampling): area ≈ 1
    h = table[hull_i, :2]
    area = 0.5 * abs(np.dot(h[:, 0], np.roll(h[:, 1], 1)) - np.dot(h[:, 1], np.roll(h[:, 0], 1)))
    assert 0.97 < area <= 1.0
    proj = S.project_on_plane(np.array([[0.3, 0.4, 2.0]]), [0, 0, 2.0, -1.0])
    np.testing.assert_allclose(proj, [[0.3, 0.4, 0.5]])


def test_clusters_match_a_brute_force_connected_components():
    rng = np.random.default_rng(4)
    pts = rng.uniform(0, 1, (800, 3))
    tol = 0.07
    d = np.linalg.norm(pts[:, None] - pts[None], axis=2) <= tol
    label = -np.ones(len(pts), int)
    for s in range(len(pts)):
        if label[s] >= 0:
            continue
        stack, label[s] = [s], s
        while stack:
            i = stack.pop()
            for j in np.nonzero(d[i] & (label < 0))[0]:
                label[j] = s
                stack.append(j)
    sizes = sorted(np.bincount(label)[np.bincount(label) > 0], reverse=True)
    got = [len(c) for c in S.euclidean_clusters(pts, tol)]
    assert got == list(sizes)


def test_pcl_cluster_tutorial_on_real_lms400_data(shared):
    c = lamina.Cloud.read(shared("pcl/table_scene_lms400_downsampled.pcd"))
    sets = ["sor.enabled=false", "mls.enabled=false", "voxel_grid.enabled=false", "prism.enabled=false",
            "plane.threshold=0.02", "plane.iterations=100", "plane.count=2",
            "cluster.tolerance=0.02", "cluster.min_size=100", "cluster.max_size=25000"]
    seg = lamina.segment(c, set=sets)
    sizes = [len(x) for x in seg.clusters]
    want = [4883, 1386, 320, 290, 120]
    assert len(sizes) == 5 and all(abs(g - w) <= 0.03 * w for g, w in zip(sizes, want)), sizes
    assert len(seg.planes) == 2


@pytest.fixture(scope="module")
def tabletop():
    scene = lamina.load_scene("builtin:tabletop")
    res = lamina.simulate(scene, seed=1, passes=2)
    return scene, res, lamina.segment(res.cloud)


def test_tabletop_one_cluster_per_object_within_the_noise(tabletop):
    scene, res, seg = tabletop
    objects = scene.objects()
    assert len(seg.clusters) == len(objects) == 5
    # σ of the model at the working range (1.0–1.3 m) plus the per-scan bias spread
    sigma = np.hypot(0.003 + 0.007 * (1.3 - 0.7) / 2.3, 0.004 / np.sqrt(3))
    matched = set()
    for c in seg.clusters:
        centre = c.points.mean(0)
        dists = [np.linalg.norm(v.mean(0)[:2] - centre[:2]) for _, v, _ in objects]
        k = int(np.argmin(dists))
        assert dists[k] < 0.06, dists
        matched.add(k)
        name, v, f = objects[k]
        rng = np.random.default_rng(0)
        sample = c.points[rng.choice(len(c), min(150, len(c)), replace=False)]
        d = np.array([point_triangle_distance(p, v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]).min() for p in sample])
        assert np.quantile(d, 0.99) <= 3 * sigma, (name, np.quantile(d, 0.99), 3 * sigma)
    assert matched == set(range(5)), "each object is one cluster"


def test_tabletop_table_plane_within_1mm_and_0_1_degree(tabletop):
    _, _, seg = tabletop
    a, b, c, d = seg.planes[0].coefficients
    tilt = np.degrees(np.arccos(abs(c) / np.linalg.norm([a, b, c])))
    assert tilt < 0.1, tilt
    assert abs(d / c) < 0.001, d  # the true table top is z = 0
    assert c > 0, "normal turned toward the sensor"
    assert seg.planes[0].rms < 0.006


def test_segment_cli_writes_objects_and_summary(cli, tmp_path):
    sim = tmp_path / "sim"
    r = cli("simulate", "--scene", "builtin:tabletop", "--out", str(sim))
    assert r.returncode == 0, r.stderr
    out = tmp_path / "seg"
    r = cli("segment", str(sim / "scan.carmen"), "--out", str(out), "--set", "cluster.min_size=120")
    assert r.returncode == 0, r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert [s["name"] for s in summary["stages"]] == ["sor", "mls", "voxel_grid", "plane_0", "prism", "cluster"]
    assert len(summary["clusters"]) == 5 and summary["planes"][0]["inliers"] > 10000
    sizes = [c["size"] for c in summary["clusters"]]
    assert sizes == sorted(sizes, reverse=True)
    for c in summary["clusters"]:
        obj = lamina.Cloud.read(out / c["file"])
        assert len(obj) == c["size"] and obj.viewpoints is not None
        np.testing.assert_allclose(obj.points.mean(0), c["centroid"], atol=1e-12)
    assert (out / "table.ply").exists() and "[cluster]" in (out / "config.toml").read_text()
    # a cloud file works too, and --config with --set
    (tmp_path / "cfg.toml").write_text("[mls]\nenabled = false\n[voxel_grid]\nleaf = 0.005\n")
    r = cli("segment", str(sim / "cloud.ply"), "--out", str(tmp_path / "seg2"), "--config", str(tmp_path / "cfg.toml"), "--set", "sor.enabled=false")
    assert r.returncode == 0, r.stderr
    s2 = json.loads((tmp_path / "seg2" / "summary.json").read_text())
    assert [s["name"] for s in s2["stages"]] == ["voxel_grid", "plane_0", "prism", "cluster"]


@pytest.mark.parametrize(
    "args,match",
    [
        (["--set", "voxel_grid.leaf=0"], "leaf"),
        (["--set", "voxel_grid.lief=0.01"], "voxel_grid.lief: unknown parameter"),
        (["--set", "nostage.x=1"], "unknown stage"),
        (["--set", "sor.mean_k=100000000"], "mean_k"),
        (["--set", "plane.threshold=abc"], "plane.threshold: must be a number"),
    ],
)
def test_segment_cli_bad_parameters(cli, tmp_path, args, match):
    c = lamina.Cloud(np.random.default_rng(0).uniform(0, 1, (500, 3)))
    c.write(tmp_path / "c.ply")
    r = cli("segment", str(tmp_path / "c.ply"), "--out", str(tmp_path / "o"), *args)
    assert r.returncode == 1 and match in r.stderr, r.stderr
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_print_config_is_the_default_toml(cli, tmp_path):
    r = cli("segment", "--print-config")
    assert r.returncode == 0 and r.stdout == lamina.segmentation.default_config()
    (tmp_path / "my.toml").write_text(r.stdout)
    c = lamina.Cloud(np.random.default_rng(0).uniform(0, 1, (300, 3)))
    c.write(tmp_path / "c.ply")
    r = cli("segment", str(tmp_path / "c.ply"), "--out", str(tmp_path / "o"), "--config", str(tmp_path / "my.toml"))
    assert r.returncode == 0, r.stderr
    r = cli("segment", str(tmp_path / "c.ply"))
    assert r.returncode == 1 and "--out" in r.stderr


def test_segment_on_degenerate_clouds():
    with pytest.raises(lamina.InvalidInputError, match="no finite point"):
        lamina.segment(lamina.Cloud(np.full((10, 3), np.nan)))
    with pytest.raises(lamina.InvalidInputError, match="no finite point"):
        lamina.segment(lamina.Cloud(np.zeros((0, 3))))
    # no plane there: a documented empty result (sparse random points, nothing on a table)
    rng = np.random.default_rng(0)
    seg = lamina.segment(lamina.Cloud(rng.uniform(0, 1, (300, 3))), set=["sor.enabled=false", "mls.enabled=false", "plane.threshold=0.0001"])
    assert seg.clusters == [] or all(len(c) >= 100 for c in seg.clusters)
    # NaN points are dropped, not propagated
    pts = rng.uniform(0, 1, (400, 3))
    pts[::7] = np.nan
    seg = lamina.segment(lamina.Cloud(pts), set=["mls.enabled=false", "plane.enabled=false", "cluster.min_size=1"])
    assert np.isfinite(seg.filtered.points).all()
