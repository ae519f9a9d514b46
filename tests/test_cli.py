"""The command line: the acquisition program's outputs, exact round trips, and one
clear line with nothing partial on bad input."""

import json

import lamina
import numpy as np
import pytest


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    from conftest import run_cli

    out = tmp_path_factory.mktemp("sim")
    r = run_cli("simulate", "--scene", "builtin:jug", "--seed", "3", "--spacing", "0.004", "--out", str(out))
    assert r.returncode == 0, r.stderr
    return out, r.stdout


def test_simulate_writes_the_five_files(simulated):
    out, stdout = simulated
    for n in ("scan.carmen", "cloud.obj", "cloud.ply", "sweep.path", "ground_truth.ply"):
        assert (out / n).stat().st_size > 0, n
        assert n in stdout
    assert not [p for p in out.iterdir() if p.name.startswith(".")], "no staging files left"


def test_path_to_carmen_to_cloud_equals_simulate(simulated, cli, tmp_path):
    out, _ = simulated
    ply = lamina.Cloud.read(out / "cloud.ply")
    obj = lamina.Cloud.read(out / "cloud.obj")
    # same order; the OBJ's text is exact, the PLY's float32 (the default precision)
    np.testing.assert_array_equal(obj.points.astype(np.float32).astype(np.float64), ply.points)
    r = cli("transform", str(out / "scan.carmen"), "--out", str(tmp_path / "t.ply"))
    assert r.returncode == 0, r.stderr
    t = lamina.Cloud.read(tmp_path / "t.ply")
    for k in ("points", "viewpoints", "scan", "ray"):
        np.testing.assert_array_equal(getattr(t, k), getattr(ply, k), err_msg=k)
    # following the written .path again reproduces the log to the bit
    r = cli("simulate", "--scene", "builtin:jug", "--seed", "3", "--path", str(out / "sweep.path"), "--out", str(tmp_path / "again"))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "again" / "scan.carmen").read_bytes() == (out / "scan.carmen").read_bytes()


def test_hand_eye_option_changes_the_cloud(simulated, cli, tmp_path):
    out, _ = simulated
    m = lamina.HandEye().matrix.copy()
    m[0, 3] += 0.01
    lamina.HandEye(m).save(str(tmp_path / "he.toml"))
    r = cli("transform", str(out / "scan.carmen"), "--hand-eye", str(tmp_path / "he.toml"), "--out", str(tmp_path / "s.obj"))
    assert r.returncode == 0, r.stderr
    a = lamina.Cloud.read(tmp_path / "s.obj").points
    b = lamina.Cloud.read(out / "cloud.obj").points
    assert a.shape == b.shape and np.abs(a - b).max() > 0.005


@pytest.mark.parametrize(
    "content,match",
    [
        (None, "no such file"),
        ("", "no scan"),
        ("FLASER 141 1 1\n", "FLASER announces 141 ranges, line has 2"),
        ("\x89PNG\r\n\x1a\n\x00\x00", "not a text file"),
        ("ODOM 1 2 0.1 0 0 0 12.5 myhost 12.6\n", "plain 2D CARMEN log"),
    ],
)
def test_transform_bad_input_one_line_nothing_written(cli, tmp_path, content, match):
    log = tmp_path / "in.carmen"
    if content is not None:
        log.write_bytes(content.encode("latin-1"))
    dest = tmp_path / "out.ply"
    r = cli("transform", str(log), "--out", str(dest))
    assert r.returncode == 1
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("lamina: error:") and match in lines[0], r.stderr
    assert not dest.exists()
    assert list(tmp_path.iterdir()) == ([log] if content is not None else [])


def test_simulate_bad_scene_and_path(cli, tmp_path):
    (tmp_path / "s.toml").write_text("[[object]]\nbuiltin = \"unicorn\"\n")
    r = cli("simulate", "--scene", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o"))
    assert r.returncode == 1 and "unknown builtin 'unicorn'" in r.stderr
    (tmp_path / "p.path").write_text("0 0 0 0 0 0\n1 5\n")
    r = cli("simulate", "--path", str(tmp_path / "p.path"), "--out", str(tmp_path / "o"))
    assert r.returncode == 1 and "p.path:2:" in r.stderr
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_demo(cli, tmp_path):
    r = cli("demo", "--out", str(tmp_path / "d"), timeout=300)
    assert r.returncode == 0, r.stderr
    assert "cloud.ply" in r.stdout and (tmp_path / "d" / "cloud.ply").exists()
    # the first step: an acquisition from the emulated rig
    acq = json.loads((tmp_path / "d" / "acquire" / "summary.json").read_text())
    assert acq["scans"] > 500 and "acquired from an emulated LMS4000" in r.stdout
    # the second: the small table scanned actively, its coverage growing sweep by sweep
    act = json.loads((tmp_path / "d" / "active" / "summary.json").read_text())
    assert [s["kind"] for s in act["sweeps"]] == ["first", "nbv", "nbv", "nbv"] and "active scan" in r.stdout
    cov = [s["coverage"][0] for s in act["sweeps"]]
    assert cov == sorted(cov) and cov[-1] > cov[0] + 0.2
    meshes = sorted((tmp_path / "d" / "meshes").glob("object_*.ply"))
    objects = sorted((tmp_path / "d" / "segment").glob("object_*.ply"))
    assert len(meshes) == len(objects) >= 4
    assert "ground truth" in r.stdout and "F@2mm" in r.stdout
    # every file and folder the demo wrote has the mode `touch` / `mkdir` give there
    (tmp_path / "touched").touch()
    (tmp_path / "made").mkdir()
    fmode = (tmp_path / "touched").stat().st_mode & 0o777
    dmode = (tmp_path / "made").stat().st_mode & 0o777
    wrong = [(str(p.relative_to(tmp_path)), oct(p.stat().st_mode & 0o777)) for p in (tmp_path / "d").rglob("*")
             if p.stat().st_mode & 0o777 != (dmode if p.is_dir() else fmode)]
    assert not wrong, wrong[:10]
    # grasps for every object, on its closed mesh
    closed = sorted((tmp_path / "d" / "closed").glob("object_*.ply"))
    assert len(closed) == len(objects)
    g = json.loads((tmp_path / "d" / "grasps.json").read_text())
    assert len(g["objects"]) == len(objects) and all(o["grasps"] for o in g["objects"])
    assert r.stdout.count("best grasp ") == len(objects) and r.stdout.count("class ") >= len(objects)
    assert r.stdout.count(" parts, ") == len(objects)
    # each object's parts: printed with their areas, written beside closed/ (the labels
    # its grasps were planned with)
    assert r.stdout.count("    parts (cm²") == len(objects)
    for k in range(len(objects)):
        assert (tmp_path / "d" / "parts" / f"object_{k:02d}" / "labelled.ply").is_file()
    # a pick per object: each report's verdict is the one printed, and most succeed
    reports = sorted((tmp_path / "d" / "pick").glob("object_*/report.json"))
    verdicts = [json.loads(p.read_text())["success"] for p in reports]
    assert r.stdout.count(": success (") == sum(verdicts) >= 3
    for p in reports:
        assert (p.parent / "trajectory.csv").exists() and (p.parent / "world.xml").exists()
