"""The proximity graphs from Python and `lamina knn`, against brute force (numpy)."""

import lamina
import numpy as np
import pytest
from lamina.cloud import Cloud
from lamina.neighbors import KdTree, ProximityGraph, ThesisGraph, graph_from_cloud, knn, thesis_graph_from_cloud


def brute_knn(pts: np.ndarray, k: int, rows: np.ndarray) -> np.ndarray:
    """Sorted distances from pts[rows] to their k nearest other points."""
    d = np.linalg.norm(pts[rows, None, :] - pts[None, :, :], axis=2)
    d[np.arange(len(rows)), rows] = np.inf
    return np.sort(d, axis=1)[:, :k]


@pytest.fixture(scope="module")
def obj_cloud(tmp_path_factory):
    """A noisy LMS400 sweep of the jug alone (no table), in scan order."""
    p = tmp_path_factory.mktemp("scene") / "jug.toml"
    p.write_text('[[object]]\nbuiltin = "jug"\nposition = [0.0, 0.9]\n')
    return lamina.simulate(lamina.load_scene(str(p)), spacing=0.001, seed=2).cloud


def test_graph_knn_equals_brute_force(obj_cloud):
    pts = obj_cloud.points
    g = graph_from_cloud(obj_cloud)
    assert len(g) == len(pts) and g.live == len(pts)
    idx, dist = g.knn_all(10)
    rows = np.random.default_rng(0).choice(len(pts), 500, replace=False)
    truth = brute_knn(pts, 10, rows)
    np.testing.assert_allclose(dist[rows], truth, atol=1e-12)
    # the ids are the points at those distances, none is the point itself
    got = np.linalg.norm(pts[idx[rows]] - pts[rows, None, :], axis=2)
    np.testing.assert_allclose(got, dist[rows], atol=1e-12)
    assert not (idx[rows] == rows[:, None]).any()
    # single queries agree with the batch
    i, d = g.knn(int(rows[0]), 10)
    np.testing.assert_array_equal(d, dist[rows[0]])
    # a point not in the graph; a radius query
    q = pts[rows[1]] + 0.003
    i, d = g.knn_point(q.tolist(), 7)
    np.testing.assert_allclose(d, np.sort(np.linalg.norm(pts - q, axis=1))[:7], atol=1e-12)
    i, d = g.radius(int(rows[2]), 0.01)
    all_d = np.linalg.norm(pts - pts[rows[2]], axis=1)
    assert len(i) == int((all_d <= 0.01).sum()) - 1


def test_scan_by_scan_and_removal(obj_cloud):
    pts = obj_cloud.points
    g = ProximityGraph()
    cut = np.flatnonzero(np.diff(obj_cloud.scan.astype(np.int64))) + 1
    for a, b in zip(np.r_[0, cut], np.r_[cut, len(pts)]):
        g.insert_scan(pts[a:b], obj_cloud.viewpoints[a].tolist())
    g.flush()
    whole = graph_from_cloud(obj_cloud)
    np.testing.assert_array_equal(g.knn_all(10)[1], whole.knn_all(10)[1])
    # remove 30% at random: no list points at a removed node, results exact for the rest
    rng = np.random.default_rng(1)
    gone = rng.choice(len(pts), int(0.3 * len(pts)), replace=False)
    assert g.remove_many(gone.astype(np.int64)) == len(gone)
    alive = np.ones(len(pts), bool)
    alive[gone] = False
    for n in rng.choice(np.flatnonzero(alive), 300, replace=False):
        assert alive[g.neighbors(int(n))].all()
    rest = np.flatnonzero(alive)
    idx, dist = g.knn_all(10)
    rows = rng.choice(len(rest), 200, replace=False)
    truth = brute_knn(pts[rest], 10, rows)
    np.testing.assert_allclose(dist[rest[rows]], truth, atol=1e-12)
    assert (idx[gone] == -1).all()
    assert g.remove(int(gone[0])) is False
    with pytest.raises(lamina.InvalidInputError, match="not in the graph"):
        g.knn(len(pts), 3)


def test_thesis_graph_is_approximate_as_published(obj_cloud):
    g = thesis_graph_from_cloud(obj_cloud)
    idx, dist = g.knn_all(10)
    rows = np.random.default_rng(3).choice(len(obj_cloud), 400, replace=False)
    truth = brute_knn(obj_cloud.points, 10, rows)
    recall = (dist[rows] <= truth[:, -1:] + 1e-9).mean()
    assert 0.6 < recall < 1.0, recall  # Table 5.1: 80–98 %
    with pytest.raises(ValueError, match="scan order"):
        thesis_graph_from_cloud(Cloud(points=obj_cloud.points))


def test_knn_methods_agree_and_unordered_clouds_work(obj_cloud):
    shuffled = Cloud(points=obj_cloud.points[np.random.default_rng(4).permutation(len(obj_cloud))])
    a = knn(shuffled, 8, "graph")
    b = knn(shuffled, 8, "kdtree")
    np.testing.assert_allclose(a.distances, b.distances, atol=1e-12)
    assert a.seconds_build > 0 and a.seconds_query > 0
    t = KdTree(shuffled.points)
    i, d = t.knn(shuffled.points[:5], 1)
    np.testing.assert_array_equal(d[:, 0], 0.0)
    with pytest.raises(ValueError):
        knn(shuffled, 0)
    with pytest.raises(lamina.InvalidInputError):
        ProximityGraph(v=0)
    assert isinstance(ThesisGraph(), ThesisGraph)


def test_from_log_numbers_nodes_as_transform_does(tmp_path):
    from lamina.neighbors import graph_from_log

    p = tmp_path / "t.toml"
    p.write_text('[[object]]\nbuiltin = "t"\nposition = [0.0, 0.9]\n')
    res = lamina.simulate(lamina.load_scene(str(p)), spacing=0.003, seed=5)
    a = graph_from_log(res.log)
    b = graph_from_cloud(res.cloud)
    assert len(a) == len(res.cloud)
    np.testing.assert_array_equal(a.knn_all(5)[1], b.knn_all(5)[1])


def test_nan_and_duplicates():
    pts = np.array([[0.0, 0, 0], [0, 0, 0], [np.nan, 0, 0], [0.001, 0, 0], [0.003, 0, 0]])
    g = ProximityGraph.from_cloud(Cloud(pts)._core())
    i, d = g.knn(0, 3)
    assert list(i) == [1, 3, 4] and d[0] == 0.0
    i, d = g.knn(2, 3)
    assert len(i) == 0
    assert g.live == 4


def test_knn_cli(obj_cloud, cli, tmp_path):
    src = tmp_path / "c.ply"
    obj_cloud.write(src)
    for m in ("graph", "kdtree"):
        r = cli("knn", str(src), "--k", "6", "--method", m, "--threads", "1", "--out", str(tmp_path / f"{m}.npz"))
        assert r.returncode == 0, r.stderr
    g, k = np.load(tmp_path / "graph.npz"), np.load(tmp_path / "kdtree.npz")
    assert g["indices"].shape == (len(obj_cloud), 6) and g["indices"].dtype == np.int64
    np.testing.assert_allclose(g["distances"], k["distances"], atol=1e-12)
    assert np.all(np.diff(g["distances"], axis=1) >= 0)
    assert float(g["seconds_build"]) > 0 and float(g["seconds_query"]) > 0
    r = cli("knn", str(src), "--k", "6", "--out", str(tmp_path / "x.txt"))
    assert r.returncode == 1 and "npz" in r.stderr and not (tmp_path / "x.txt").exists()


def test_segment_on_the_graph_matches_the_kd_tree(cli, tmp_path):
    r = cli("simulate", "--scene", "builtin:tabletop", "--spacing", "0.005", "--out", str(tmp_path / "s"))
    assert r.returncode == 0, r.stderr
    log = tmp_path / "s" / "scan.carmen"
    for m in ("kdtree", "graph"):
        r = cli("segment", str(log), "--neighbors", m, "--out", str(tmp_path / m), timeout=300)
        assert r.returncode == 0, r.stderr
    import json

    a = json.loads((tmp_path / "kdtree" / "summary.json").read_text())
    b = json.loads((tmp_path / "graph" / "summary.json").read_text())
    assert [s["points_out"] for s in a["stages"]] == [s["points_out"] for s in b["stages"]]
    assert [c["size"] for c in a["clusters"]] == [c["size"] for c in b["clusters"]]
    assert len(a["clusters"]) >= 4
