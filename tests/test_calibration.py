"""Calibration from Python and the CLI: absolute orientation against known transforms,
and the hand-eye calibration of a simulated rig whose true transform is the thesis's
perturbed by 5 mm and 2° (the core's tests check the full accuracy targets; these check
the front: files, options, errors, and that the result is used by the other commands)."""

import json
import math

import lamina
import numpy as np
import pytest
from conftest import json_result
from lamina.calibration import absolute_orientation, calibrate, calibration_trajectory, difference, perturbed


def _rot(axis, deg):
    """Rodrigues' formula, written out here independently of the package."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    t = math.radians(deg)
    return np.eye(3) + math.sin(t) * k + (1 - math.cos(t)) * k @ k


SHIFT = 0.005 * np.array([0.6, 0.7, -0.4]) / np.linalg.norm([0.6, 0.7, -0.4])


def _truth() -> lamina.HandEye:
    return perturbed(lamina.HandEye(), SHIFT, [0.3, -0.5, 0.8], math.radians(2.0))


def _errors(a: lamina.HandEye, b: lamina.HandEye):
    dt, dr = difference(a, b)
    return dt, math.degrees(dr)


def test_perturbed_and_difference():
    he = lamina.HandEye()
    p = _truth()
    # by hand: the translation moved by SHIFT, the rotation turned by 2° on the left
    assert np.allclose(p.matrix[:3, 3], he.matrix[:3, 3] + SHIFT, atol=1e-15)
    assert np.allclose(p.matrix[:3, :3], _rot([0.3, -0.5, 0.8], 2.0) @ he.matrix[:3, :3], atol=1e-15)
    dt, dr = difference(he, p)
    assert abs(dt - 0.005) < 1e-12 and abs(math.degrees(dr) - 2.0) < 1e-9


def test_absolute_orientation():
    rng = np.random.default_rng(0)
    src = rng.uniform(-1, 1, (40, 3))
    r, t = _rot([1, 2, 3], 37.0), np.array([0.1, -0.4, 2.0])
    for method in ("horn", "umeyama"):
        s = absolute_orientation(src, 1.7 * src @ r.T + t, scale=True, method=method)
        assert np.allclose(s.rotation, r, atol=1e-12) and np.allclose(s.translation, t, atol=1e-12)
        assert abs(s.scale - 1.7) < 1e-12 and s.rms < 1e-12
        assert np.allclose(s.apply(src), 1.7 * src @ r.T + t)
    with pytest.raises(lamina.InvalidInputError, match="collinear"):
        line = np.outer(np.arange(5.0), [1.0, 2.0, 3.0])
        absolute_orientation(line, line)
    with pytest.raises(lamina.InvalidInputError, match="at least 3"):
        absolute_orientation(src[:2], src[:2])
    with pytest.raises(lamina.InvalidInputError):
        absolute_orientation(src, src, method="svd")


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    """A short calibration run (60 orientations × 10 scans) of the calibration scene."""
    d = tmp_path_factory.mktemp("calib")
    truth = _truth()
    truth.save(str(d / "true.toml"))
    scene = lamina.load_scene("builtin:calibration")
    traj = calibration_trajectory(scene, poses=60, sweep=10, seed=3)
    res = lamina.simulate(scene, traj, hand_eye=truth, seed=3)
    res.log.write(d / "scan.carmen")
    return d, truth, res


def test_calibration_from_python_reports_honest_uncertainty(rig):
    _, truth, res = rig
    c = calibrate(res.log, "sphere", 0.075)
    dt, dr = _errors(c.hand_eye, truth)
    r = c.report
    assert r.scans > 500 and r.points > 5000 and r.converged
    s_t = math.sqrt(sum(s * s for s in r.std_translation))
    s_r = math.degrees(math.sqrt(sum(s * s for s in r.std_rotation)))
    # 600 noisy scans: about a millimetre; the error is within 4 σ of what it reports
    assert dt < 4 * s_t and dr < 4 * s_r, (dt, s_t, dr, s_r)
    assert dt < 3e-3 and dr < 0.3
    assert r.rms < 0.5 * r.initial_rms
    assert {d.kind for d in r.directions} <= {"observable", "weak", "unobservable"}
    # the thesis values are 5 mm and 2° off; the estimate is much closer
    dt0, dr0 = _errors(lamina.HandEye(), truth)
    assert dt < 0.5 * dt0 and dr < 0.2 * dr0


def test_calibrate_cli_writes_a_hand_eye_every_command_reads(rig, cli, tmp_path):
    d, truth, _ = rig
    out = tmp_path / "he.toml"
    p = cli("calibrate", str(d / "scan.carmen"), "--target", "sphere:0.075", "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert "residual RMS" in p.stdout and out.exists()
    he = lamina.HandEye.load(str(out))
    dt, dr = _errors(he, truth)
    assert dt < 3e-3 and dr < 0.3
    text = out.read_text()
    assert "[calibration]" in text and 'target = "sphere"' in text and "std_translation_mm" in text
    # read by the other commands
    p = cli("transform", str(d / "scan.carmen"), "--hand-eye", str(out), "--out", str(tmp_path / "c.ply"))
    assert p.returncode == 0, p.stderr
    # JSON report, the plane target, a range offset
    p = cli("calibrate", str(d / "scan.carmen"), "--target", "plane", "--range-offset", "--json",
            "--out", str(tmp_path / "plane.toml"))
    r = json_result(p, "calibrate")
    assert r["out"] == str(tmp_path / "plane.toml")
    assert r["target"] == "plane" and abs(r["normal"][2]) > 0.999 and "std_range_offset" in r
    # the simulated rig has no range offset: the estimate is near 0 (within 4 σ)
    b = lamina.HandEye.load(str(tmp_path / "plane.toml")).range_offset
    assert abs(b) < 4 * r["std_range_offset"] + 1e-4, (b, r["std_range_offset"])


def test_calibrate_cli_errors_one_line_nothing_written(rig, cli, tmp_path):
    d, _, _ = rig
    for args in (["--target", "cube"], ["--target", "sphere:big"], ["--target", "sphere:-1"],
                 ["--target", "sphere:0.5"]):
        out = tmp_path / "x.toml"
        p = cli("calibrate", str(d / "scan.carmen"), *args, "--out", str(out))
        assert p.returncode == 1, (args, p.stdout, p.stderr)
        assert len(p.stderr.strip().splitlines()) == 1 and "error" in p.stderr, p.stderr
        assert not out.exists()
    p = cli("calibrate", str(tmp_path / "missing.carmen"), "--target", "plane", "--out", str(tmp_path / "y.toml"))
    assert p.returncode == 1 and "no such file" in p.stderr


def test_simulate_makes_calibration_data(cli, tmp_path):
    p = cli("simulate", "--scene", "builtin:calibration", "--calibration", "5", "--calibration-sweep", "4",
            "--out", str(tmp_path / "s"))
    assert p.returncode == 0, p.stderr
    log = lamina.ScanLog.read(tmp_path / "s" / "scan.carmen")
    assert len(log) == 20
    # 5 orientations, each a straight sweep: within one, the orientation is constant
    ang = log.poses[:, 3:].reshape(5, 4, 3)
    assert np.allclose(ang, ang[:, :1, :], atol=1e-9)
    assert np.ptp(ang[:, 0, :], axis=0).max() > 0.1
    p = cli("simulate", "--scene", "builtin:calibration", "--calibration", "5", "--path",
            str(tmp_path / "s" / "sweep.path"), "--out", str(tmp_path / "t"))
    assert p.returncode == 1


def test_the_table_is_thinner_with_the_calibrated_hand_eye(rig, cli, tmp_path):
    """`lamina segment` reports the table plane's RMS: the thickness check."""
    d, truth, _ = rig
    rms = {}
    for name, he in (("thesis", None), ("true", d / "true.toml")):
        args = ["segment", str(d / "scan.carmen"), "--out", str(tmp_path / name)]
        if he is not None:
            args += ["--hand-eye", str(he)]
        p = cli(*args)
        assert p.returncode == 0, p.stderr
        summary = json.loads((tmp_path / name / "summary.json").read_text())
        rms[name] = summary["planes"][0]["rms"]
        assert "rms" in p.stdout
    assert rms["true"] < 0.85 * rms["thesis"], rms
