"""Readers and writers from Python: round trips, PCL's sample data, bad input."""

import lamina
import numpy as np
import pytest


def sample_cloud(n=500, seed=0):
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(n, 3))
    return lamina.Cloud(
        points=p,
        normals=p / np.linalg.norm(p, axis=1, keepdims=True),
        viewpoints=np.tile([0.0, 0.5, 1.2], (n, 1)),
        scan=(np.arange(n) // 141).astype(np.uint32),
        ray=(np.arange(n) % 141).astype(np.uint32),
    )


@pytest.mark.parametrize(
    "name,encoding",
    [("c.ply", "ascii"), ("c.ply", "binary"), ("c.ply", "binary_big_endian"), ("c.pcd", "ascii"), ("c.pcd", "binary"), ("c.pcd", "binary_compressed")],
)
def test_cloud_round_trips(tmp_path, name, encoding):
    c = sample_cloud()
    # double: every bit; float (the default): each value the float32 nearest it
    c.write(tmp_path / name, encoding=encoding, precision="double")
    back = lamina.Cloud.read(tmp_path / name)
    for k in ("points", "normals", "viewpoints", "scan", "ray"):
        np.testing.assert_array_equal(getattr(back, k), getattr(c, k), err_msg=k)
    c.write(tmp_path / name, encoding=encoding)
    back = lamina.Cloud.read(tmp_path / name)
    for k in ("points", "normals", "viewpoints"):
        want = getattr(c, k).astype(np.float32).astype(np.float64)
        assert not np.array_equal(want, getattr(c, k))
        np.testing.assert_array_equal(getattr(back, k), want, err_msg=k)
    for k in ("scan", "ray"):
        np.testing.assert_array_equal(getattr(back, k), getattr(c, k), err_msg=k)


def test_obj_cloud_and_carmen_round_trip(tmp_path):
    c = sample_cloud()
    c.write(tmp_path / "c.obj")
    lines = (tmp_path / "c.obj").read_text().splitlines()
    assert len(lines) == 500 and lines[0].startswith("v ")
    np.testing.assert_array_equal(lamina.Cloud.read(tmp_path / "c.obj").points, c.points)
    rng = np.random.default_rng(2)
    log = lamina.ScanLog(rng.uniform(0.7, 3, (30, 141)), rng.uniform(-1, 1, (30, 6)), np.arange(30) / 190)
    log.write(tmp_path / "a.carmen")
    text = (tmp_path / "a.carmen").read_text().splitlines()
    assert text[0].startswith("FLASER 141 ") and len(text[0].split()) == 143
    assert text[1].startswith("ODOM ") and len(text[1].split()) == 8
    back = lamina.ScanLog.read(tmp_path / "a.carmen")
    np.testing.assert_array_equal(back.ranges, log.ranges)
    np.testing.assert_array_equal(back.poses, log.poses)
    np.testing.assert_array_equal(back.stamps, log.stamps)


def test_pcl_samples(shared):
    c, h = lamina.read_pcd(shared("pcl/table_scene_mug_stereo_textured.pcd"))
    assert (h.width, h.height, h.encoding) == (640, 480, "binarycompressed")
    assert np.isfinite(c.points).all(axis=1).sum() == 209280  # SOURCE.md
    b = lamina.Cloud.read(shared("pcl/bun0.pcd"))
    assert len(b) == 397 and b.normals.shape == (397, 3)
    # first data line: 0.0054215998 0.11349 0.040748999, stored as float32
    np.testing.assert_array_equal(b.points[0], np.array([0.0054215998, 0.11349, 0.040748999], np.float32).astype(np.float64))


@pytest.mark.parametrize(
    "name,content,match",
    [
        ("e.carmen", "", "no scan"),
        ("t.carmen", "FLASER 141 1 2 3\nODOM 0 0 0 0 0 0\n", r"t\.carmen:1: FLASER announces 141 ranges, line has 3"),
        ("n.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nDATA ascii\n1 2 3\n", "n.pcd:.*truncated"),
        ("x.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 zz\n", "'zz' is not a number"),
        ("w.obj", "hello\n", "no vertex"),
    ],
)
def test_bad_files_raise_parse_errors(tmp_path, name, content, match):
    p = tmp_path / name
    p.write_text(content)
    with pytest.raises(lamina.ParseError, match=match):
        if name.endswith(".carmen"):
            lamina.ScanLog.read(p)
        else:
            lamina.Cloud.read(p)


def test_missing_file_and_unknown_extension(tmp_path):
    with pytest.raises(FileNotFoundError):
        lamina.Cloud.read(tmp_path / "none.ply")
    with pytest.raises(lamina.InvalidInputError, match="extension"):
        lamina.Cloud.read(tmp_path / "x.xyz")


def test_meshes_round_trip(tmp_path, shared):
    v, f = lamina.read_mesh(str(shared("meshes/bunny.obj")))
    assert f.shape == (6598, 3)
    lamina.write_mesh(str(tmp_path / "b.ply"), v, f)
    v2, f2 = lamina.read_mesh(str(tmp_path / "b.ply"))
    np.testing.assert_array_equal(v2, v)
    np.testing.assert_array_equal(f2, f)
    with pytest.raises(lamina.InvalidInputError, match="beyond"):
        lamina.write_mesh(str(tmp_path / "bad.ply"), v, f + 100000)
    assert not (tmp_path / "bad.ply").exists()
