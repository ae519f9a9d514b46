"""`lamina eval` and lamina.evaluation against analytic cases."""

import json

import lamina
import numpy as np
import pytest
from lamina.evaluation import evaluate, topology


def patch(n=10, side=0.1, z=0.0):
    g = np.linspace(0, side, n + 1)
    x, y = np.meshgrid(g, g, indexing="ij")
    v = np.c_[x.ravel(), y.ravel(), np.full(x.size, z)]
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    a = (i * (n + 1) + j).ravel()
    f = np.r_[np.c_[a, a + n + 1, a + n + 2], np.c_[a, a + n + 2, a + 1]].astype(np.uint32)
    return v, f


def test_shifted_patch_api_and_cli(cli, tmp_path):
    v, f = patch()
    w = v + [0, 0, 0.002]
    r = evaluate((v, f), (w, f), samples=20_000, seed=1)
    for k in ("accuracy", "completeness", "chamfer_l1", "hausdorff"):
        assert r[k] == pytest.approx(0.002, abs=1e-12)
    assert [x["f"] for x in r["fscore"]] == [0.0, 0.0, 1.0]
    assert r["relative"]["chamfer_l1"] == pytest.approx(0.002 / (0.1 * np.sqrt(2)))
    t = r["topology"]
    assert t["boundary_loops"] == 1 and t["oriented"] and not t["watertight"] and t["genus"] == 0
    lamina.write_mesh(str(tmp_path / "a.ply"), v, f)
    lamina.write_mesh(str(tmp_path / "b.obj"), w, f)
    p = cli("eval", str(tmp_path / "a.ply"), "--truth", str(tmp_path / "b.obj"), "--samples", "5000", "--json")
    assert p.returncode == 0, p.stderr
    j = json.loads(p.stdout)
    assert j["chamfer_l1"] == pytest.approx(0.002, abs=1e-12) and j["truth"] == "mesh"
    # the truth as a point sample (the shifted vertices)
    lamina.Cloud(points=w).write(tmp_path / "pts.ply")
    p = cli("eval", str(tmp_path / "a.ply"), "--truth", str(tmp_path / "pts.ply"))
    assert p.returncode == 0, p.stderr
    assert "chamfer_l1" in p.stdout and "points" in p.stdout
    p = cli("eval", str(tmp_path / "a.ply"), "--truth", str(tmp_path / "missing.ply"))
    assert p.returncode == 1 and "missing.ply" in p.stderr


# ../shared/data/meshes/SOURCE.md, computed independently with trimesh 5.2.4:
# (watertight, Euler characteristic, components, genus)
TRIMESH = {
    "bob_tri": (True, 0, 1, 1),
    "bunny": (True, 2, 1, 0),
    "fandisk": (True, 2, 1, 0),
    "spot": (True, 2, 1, 0),
    "ycb_mustard_bottle": (True, 2, 1, 0),
}


def test_topology_matches_trimesh_on_the_shared_meshes(shared):
    for name, (wt, chi, comp, genus) in TRIMESH.items():
        v, f = lamina.read_mesh(str(shared(f"meshes/{name}.obj")))
        t = topology(v, f)
        assert (t["watertight"], t["euler_characteristic"], t["components"], t["genus"]) == (wt, chi, comp, genus), name
        assert t["oriented"] and t["edge_manifold"]
    v, f = lamina.read_mesh(str(shared("meshes/teapot.obj")))
    assert not topology(v, f)["watertight"]  # trimesh: False as well


def test_built_in_objects_are_closed_unions_of_parts():
    import os
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        p = os.path.join(d, "t.toml")
        open(p, "w").write('[[object]]\nbuiltin = "t"\nposition = [0.0, 0.9]\n')
        v, f = lamina.load_scene(p).ground_truth()
    t = topology(v, f)
    # the T is two closed boxes that overlap: watertight, genus 0 each, and they cross
    assert (t["components"], t["faces"], t["watertight"], t["genus"]) == (2, 24, True, 0)
    assert t["self_intersections"] > 0
    r = evaluate((v, f), (v, f), samples=5000)
    assert r["chamfer_l1"] < 1e-12 and r["fscore"][0]["f"] == 1.0
