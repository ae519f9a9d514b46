"""lamina's clouds in the tools of its neighbours (issue 18, item 3).

PCL 1.13 — what Debian ships (`apt-get install pcl-tools`; .ci/run installs it) — loads
a PCD or PLY whose x/y/z are doubles as an empty cloud. lamina writes float32 with PCL's
field names, and these tests run PCL's own command-line tools on lamina's files: the
conversions keep every point (coordinates to 1e-6 m), and the filters give the counts
computed here by brute force, and by lamina's own filters on the same file.

Skips, saying why, without the tools; fails when LAMINA_REQUIRE_PCL=1 (.ci/run sets it
once the tools are installed).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from lamina.cloud import Cloud, read_pcd, write_precision
from lamina.filter import radius_outlier, statistical_outlier, voxel_grid

PCL_FIELDS = ["x", "y", "z", "normal_x", "normal_y", "normal_z", "curvature", "vp_x", "vp_y", "vp_z", "intensity",
              "scan", "ray"]


def _pcl(tool: str) -> str:
    exe = shutil.which(tool)
    if exe is None:
        if os.environ.get("LAMINA_REQUIRE_PCL") == "1":
            pytest.fail(f"{tool} is required (LAMINA_REQUIRE_PCL=1) but absent")
        pytest.skip(f"PCL's {tool} is not installed (apt-get install pcl-tools; .ci/run does)")
    return exe


def _run(tool: str, *args: str) -> str:
    """Runs a PCL tool → its output (they print to stdout and stderr; the exit status is
    not reliable: several return 0 after an error)."""
    r = subprocess.run([_pcl(tool), *args], capture_output=True, text=True, timeout=120)
    text = r.stdout + r.stderr
    assert r.returncode == 0 and "ERROR" not in text and "Error" not in text, text
    return text


def _sample(n: int = 2000, seed: int = 3) -> Cloud:
    """A cloud with every attribute lamina writes, coordinates of a workcell (up to 1.5 m)."""
    g = np.random.default_rng(seed)
    p = g.uniform([-0.4, 0.2, 0.0], [0.6, 1.5, 0.4], (n, 3))
    nrm = g.normal(size=(n, 3))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    return Cloud(p, normals=nrm, viewpoints=p + [0.0, 0.0, 0.5], scan=(np.arange(n) // 50).astype(np.uint32),
                 ray=(np.arange(n) % 50).astype(np.uint32), intensity=g.uniform(0, 255, n),
                 curvature=g.uniform(0, 1 / 3, n))


@pytest.mark.parametrize("encoding", ["binary", "ascii", "binary_compressed"])
def test_pcl_reads_lamina_pcd_with_every_field(tmp_path: Path, encoding: str) -> None:
    c = _sample()
    src = tmp_path / "c.pcd"
    c.write(src, encoding=encoding)
    text = _run("pcl_pcd2ply", str(src), str(tmp_path / "pcl.ply"))
    assert f": {len(c)} points]" in text, text
    dims = re.search(r"Available dimensions: (.*)", text)
    assert dims is not None and dims.group(1).split() == PCL_FIELDS
    # PCL wrote it back (PCL's PLY, PCL's field names): lamina reads what PCL read
    back = Cloud.read(tmp_path / "pcl.ply")
    assert len(back) == len(c)
    np.testing.assert_allclose(back.points, c.points, rtol=0, atol=1e-6)
    assert back.normals is not None and back.intensity is not None and back.curvature is not None
    np.testing.assert_allclose(back.normals, c.normals, rtol=0, atol=1e-6)
    np.testing.assert_allclose(back.intensity, c.intensity, rtol=1e-6)
    np.testing.assert_allclose(back.curvature, c.curvature, rtol=0, atol=1e-7)
    assert back.scan is not None and back.ray is not None
    assert (back.scan == c.scan).all() and (back.ray == c.ray).all()


@pytest.mark.parametrize("encoding", ["binary", "ascii"])
def test_pcl_reads_lamina_ply(tmp_path: Path, encoding: str) -> None:
    c = _sample(seed=4)
    src = tmp_path / "c.ply"
    c.write(src, encoding=encoding)
    text = _run("pcl_ply2pcd", str(src), str(tmp_path / "pcl.pcd"))
    assert f": {len(c)} points]" in text, text
    back, header = read_pcd(tmp_path / "pcl.pcd")
    assert (header.width * header.height, len(back)) == (len(c), len(c))
    np.testing.assert_allclose(back.points, c.points, rtol=0, atol=1e-6)
    # PCL's PLY reader takes Open3D's nx ny nz as its own normal_x…z, and every other field
    assert header.fields == PCL_FIELDS
    assert back.normals is not None
    np.testing.assert_allclose(back.normals, c.normals, rtol=0, atol=1e-6)


def test_double_precision_is_what_pcl_113_cannot_filter(tmp_path: Path) -> None:
    """The reason for the float32 default, shown: PCL 1.13's voxel grid turns a double
    cloud into nothing; the same points at float32 give the expected voxels."""
    c = Cloud(_sample().points)
    c.write(tmp_path / "d.pcd", precision="double")
    with write_precision("double"):
        c.write(tmp_path / "d2.pcd")
    c.write(tmp_path / "f.pcd")
    assert (tmp_path / "d.pcd").read_bytes() == (tmp_path / "d2.pcd").read_bytes()
    assert b"SIZE 8 8 8" in (tmp_path / "d.pcd").read_bytes()[:300]
    assert b"SIZE 4 4 4" in (tmp_path / "f.pcd").read_bytes()[:300]
    text = _run("pcl_voxel_grid", str(tmp_path / "d.pcd"), str(tmp_path / "dv.pcd"), "-leaf", "0.1,0.1,0.1")
    assert "Computing [done" in text and ": 0 points]" in text.split("Computing")[1], text
    text = _run("pcl_voxel_grid", str(tmp_path / "f.pcd"), str(tmp_path / "fv.pcd"), "-leaf", "0.1,0.1,0.1")
    assert ": 0 points]" not in text.split("Computing")[1], text


def _voxel_cells(points: np.ndarray, leaf: float) -> int:
    """Occupied voxels as PCL counts them: floor(p · (1/leaf)) in float32."""
    p = points.astype(np.float32)
    inv = np.float32(1.0) / np.float32(leaf)
    return len(np.unique(np.floor(p * inv).astype(np.int64), axis=0))


def test_pcl_voxel_grid_on_lamina_pcd_gives_the_brute_force_count(tmp_path: Path) -> None:
    g = np.random.default_rng(7)
    leaf = 0.05
    p = g.uniform([-0.4, 0.2, 0.0], [0.6, 1.5, 0.4], (20000, 3))
    # keep points clear of voxel faces, so float32 rounding cannot move one across
    frac = (p / leaf) % 1.0
    p = p[((frac > 1e-3) & (frac < 1 - 1e-3)).all(axis=1)]
    Cloud(p).write(tmp_path / "c.pcd")
    text = _run("pcl_voxel_grid", str(tmp_path / "c.pcd"), str(tmp_path / "v.pcd"), "-leaf", f"{leaf},{leaf},{leaf}")
    want = _voxel_cells(p, leaf)
    assert 1000 < want < len(p)
    pcl_cloud, _ = read_pcd(tmp_path / "v.pcd")
    assert len(pcl_cloud) == want, text
    assert len(voxel_grid(p, leaf)) == want
    # the centroids agree with lamina's (float32 sums in PCL: a few µm)
    ours = voxel_grid(p, leaf).points
    key = lambda a: np.lexsort(np.floor(a / leaf).T)  # noqa: E731
    np.testing.assert_allclose(np.asarray(pcl_cloud.points)[key(pcl_cloud.points)], ours[key(ours)], rtol=0, atol=1e-5)


def test_pcl_radius_outlier_removal_on_lamina_pcd(tmp_path: Path) -> None:
    g = np.random.default_rng(11)
    # clusters and scattered points: the filter has something to remove
    centres = g.uniform(-0.5, 0.5, (20, 3))
    p = np.vstack([centres[g.integers(0, 20, 3000)] + g.normal(0, 0.02, (3000, 3)), g.uniform(-0.7, 0.7, (500, 3))])
    Cloud(p).write(tmp_path / "c.pcd")
    r, k = 0.03, 4
    text = _run("pcl_outlier_removal", str(tmp_path / "c.pcd"), str(tmp_path / "o.pcd"),
                "-method", "radius", "-radius", str(r), "-min_pts", str(k))
    d2 = ((p[:, None, :] - p[None, :, :]) ** 2).sum(-1)
    others = (d2 <= r * r).sum(1) - 1
    want = int((others >= k).sum())
    assert 0 < want < len(p)
    out, _ = read_pcd(tmp_path / "o.pcd")
    assert len(out) == want, text
    assert len(radius_outlier(p, r, k)) == want


def test_pcl_statistical_outlier_removal_on_real_lms400_data(tmp_path: Path, shared) -> None:
    """PCL's LMS400 table scene, rewritten by lamina: PCL's filter keeps the same points
    from lamina's file as from PCL's own, and lamina's filter agrees."""
    src = shared("pcl/table_scene_lms400_downsampled.pcd")
    c, _ = read_pcd(src)
    c.write(tmp_path / "lamina.pcd")
    args = ["-method", "statistical", "-mean_k", "50", "-std_dev_mul", "1.0"]
    _run("pcl_outlier_removal", str(src), str(tmp_path / "from_pcl.pcd"), *args)
    _run("pcl_outlier_removal", str(tmp_path / "lamina.pcd"), str(tmp_path / "from_lamina.pcd"), *args)
    a, _ = read_pcd(tmp_path / "from_pcl.pcd")
    b, _ = read_pcd(tmp_path / "from_lamina.pcd")
    assert 0 < len(a) < len(c)
    assert len(b) == len(a)
    np.testing.assert_array_equal(b.points, a.points)
    kept, _, _ = statistical_outlier(np.asarray(c.points), 50, 1.0)
    assert len(kept) == len(a)


def test_open3d_reads_lamina_ply_and_pcd(tmp_path: Path) -> None:
    o3d = pytest.importorskip("open3d", reason="Open3D is a benchmark peer (make bench installs it)")
    c = _sample(seed=5)
    for name in ("c.ply", "c.pcd"):
        c.write(tmp_path / name)
        pc = o3d.io.read_point_cloud(str(tmp_path / name))
        np.testing.assert_allclose(np.asarray(pc.points), c.points, rtol=0, atol=1e-6)
        np.testing.assert_allclose(np.asarray(pc.normals), c.normals, rtol=0, atol=1e-6)


@pytest.mark.parametrize("suffix", [".las", ".laz"])
def test_las_export_reads_back_in_laspy(tmp_path: Path, cli, suffix: str) -> None:
    laspy = pytest.importorskip("laspy", reason="laspy is in the las extra")
    if suffix == ".laz" and not laspy.LazBackend.detect_available():
        pytest.skip("no LAZ backend (pip install 'laspy[lazrs]')")
    c = _sample(seed=6)
    c.write(tmp_path / "c.ply", precision="double")
    r = cli("export", str(tmp_path / "c.ply"), "--out", str(tmp_path / f"c{suffix}"))
    assert r.returncode == 0, r.stderr
    las = laspy.read(tmp_path / f"c{suffix}")
    assert las.header.point_count == len(c) and str(las.header.version) == "1.4"
    xyz = np.column_stack([las.x, las.y, las.z])
    np.testing.assert_allclose(xyz, c.points, rtol=0, atol=0.5e-6 + 1e-12)  # 1 µm steps
    assert c.intensity is not None
    np.testing.assert_array_equal(np.asarray(las.intensity), np.rint(c.intensity).astype(np.uint16))
    np.testing.assert_array_equal(np.asarray(las.scan), c.scan)
    np.testing.assert_array_equal(np.asarray(las.ray), c.ray)
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temporary left


class _O3DLikeMesh:
    """What lamina reads of an open3d.geometry.TriangleMesh: vertices and triangles."""

    def __init__(self, v, f):
        self.vertices, self.triangles = v, f


class _O3DLikeCloud:
    def __init__(self, p, n=None):
        self.points, self.normals = p, n if n is not None else np.zeros((0, 3))

    def has_normals(self) -> bool:
        return len(self.normals) > 0


def test_functions_take_the_neighbours_meshes_and_clouds(tmp_path: Path) -> None:
    """trimesh and Open3D-shaped meshes and clouds go where (V, F) and Clouds go, with the
    same results; to_trimesh / to_open3d hand lamina's back."""
    import lamina
    from lamina.classify import Database, classify
    from lamina.evaluation import evaluate
    from lamina.grasping import plan_grasps
    from lamina.interop import as_cloud, mesh_arrays, to_trimesh
    from lamina.neighbors import knn
    from lamina.parts import segment_parts

    trimesh = pytest.importorskip("trimesh", reason="trimesh comes with yourdfpy (the test extra)")
    (_, v, f), = lamina.load_scene("builtin:t").objects()
    tm = trimesh.Trimesh(vertices=v, faces=f, process=False)
    o3 = _O3DLikeMesh(v, f.astype(np.int32))
    for m in (tm, o3, (v, f)):
        mv, mf = mesh_arrays(m)
        assert mv.dtype == np.float64 and mf.dtype == np.uint32
        np.testing.assert_array_equal(mv, v)
        np.testing.assert_array_equal(mf, f)
    # the same answers from each form
    want = plan_grasps((v, f), table_z=0.0, samples=400, per_part=2).to_dict()
    for m in (tm, o3):
        assert plan_grasps(m, table_z=0.0, samples=400, per_part=2).to_dict() == want
    e = evaluate((v, f), (v, f), samples=2000)
    assert evaluate(tm, o3, samples=2000) == e and e["chamfer_l1"] < 1e-12
    p = segment_parts(v, f)
    assert (segment_parts(tm).face_part == p.face_part).all()
    db = Database()
    db.add("t", v, f, "t")
    assert classify(tm, db=db)["label"] == classify(v, f, db)["label"] == "t"
    # clouds: an Open3D-shaped one (with normals), a trimesh PointCloud, an array
    c = lamina.simulate(lamina.load_scene("builtin:jug"), seed=0).cloud
    pc = _O3DLikeCloud(c.points, c.points * 0 + [0, 0, 1.0])
    ac = as_cloud(pc)
    np.testing.assert_array_equal(ac.points, c.points)
    assert ac.normals is not None and (ac.normals[:, 2] == 1).all()
    a = knn(c, 4, "kdtree")
    for other in (pc, trimesh.PointCloud(c.points), np.asarray(c.points)):
        np.testing.assert_array_equal(knn(other, 4, "kdtree").indices, a.indices)
    # an Open3D cloud holds points (and normals): the same segmentation as those points alone
    bare = lamina.segment(lamina.Cloud(c.points))
    seg = lamina.segment(_O3DLikeCloud(c.points))
    assert len(bare.planes) >= 1 and len(bare.filtered) > 1000
    np.testing.assert_array_equal(seg.filtered.points, bare.filtered.points)
    assert [p.coefficients for p in seg.planes] == [p.coefficients for p in bare.planes]
    # out again
    back = to_trimesh((v, f))
    np.testing.assert_array_equal(back.vertices, v)
    np.testing.assert_array_equal(back.faces, f)
    with pytest.raises(lamina.InvalidInputError, match="not a mesh"):
        mesh_arrays(42)
    with pytest.raises(lamina.InvalidInputError, match="refers to vertex"):
        mesh_arrays((v, f + len(v)))


def test_to_open3d_round_trips(tmp_path: Path) -> None:
    o3d = pytest.importorskip("open3d", reason="Open3D is a benchmark peer (make bench installs it)")
    import lamina
    from lamina.interop import as_cloud, mesh_arrays, to_open3d

    (_, v, f), = lamina.load_scene("builtin:jug").objects()
    m = to_open3d((v, f))
    assert isinstance(m, o3d.geometry.TriangleMesh)
    mv, mf = mesh_arrays(m)
    np.testing.assert_array_equal(mv, v)
    np.testing.assert_array_equal(mf, f)
    c = _sample(seed=8)
    pc = to_open3d(c)
    back = as_cloud(pc)
    np.testing.assert_array_equal(back.points, c.points)
    np.testing.assert_array_equal(back.normals, c.normals)
