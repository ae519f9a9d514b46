"""Frames: rotations, the hand-eye transform and the polar → base mapping, checked
against matrices built here with numpy."""

import math

import lamina
import numpy as np
import pytest


def rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


def rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def test_zyz_is_rz_ry_rz_and_round_trips():
    rng = np.random.default_rng(0)
    for a, b, g in zip(rng.uniform(-3, 3, 200), rng.uniform(0.01, 3.1, 200), rng.uniform(-3, 3, 200)):
        m = lamina.zyz_to_matrix(a, b, g)
        np.testing.assert_allclose(m, rz(a) @ ry(b) @ rz(g), atol=1e-15)
        np.testing.assert_allclose(lamina.matrix_to_zyz(m), (a, b, g), atol=1e-9)
    # β = 0: only α + γ matters; the matrix survives
    m = lamina.zyz_to_matrix(0.4, 0.0, 0.3)
    np.testing.assert_allclose(lamina.zyz_to_matrix(*lamina.matrix_to_zyz(m)), m, atol=1e-12)


def test_rpy_and_quaternion_conventions_of_ros():
    r, p, y = 0.1, -0.4, 2.0
    m = lamina.rpy_to_matrix(r, p, y)
    np.testing.assert_allclose(m, rz(y) @ ry(p) @ rx(r), atol=1e-15)
    np.testing.assert_allclose(lamina.matrix_to_rpy(m), (r, p, y), atol=1e-12)
    h = math.sqrt(0.5)
    np.testing.assert_allclose(lamina.quaternion_to_matrix([h, 0, 0, h]), rx(math.pi / 2), atol=1e-15)
    q = lamina.matrix_to_quaternion(m)
    np.testing.assert_allclose(lamina.quaternion_to_matrix(q), m, atol=1e-12)
    with pytest.raises(lamina.InvalidInputError):
        lamina.quaternion_to_matrix([0, 0, 0, 0])
    with pytest.raises(lamina.InvalidInputError, match="3 × 3"):
        lamina.matrix_to_zyz(np.eye(4))


def test_thesis_hand_eye_and_the_reading_at_one_metre():
    phi = math.radians(1.03914)
    want = np.eye(4)
    want[:3, :3] = ry(phi) @ rx(math.pi / 2)
    want[:3, 3] = [0.012, -0.1053, 0.1076]
    he = lamina.HandEye()
    np.testing.assert_allclose(he.matrix, want, atol=1e-15)
    sc = lamina.Scanner()
    assert sc.rays == 141 == 2 * (125 - 55) + 1
    ranges = np.zeros((1, 141))
    ranges[0, 70] = 1.0  # θ = 55° + 70 · 0.5° = 90°
    c = lamina.transform(ranges, np.zeros((1, 6)))
    assert len(c) == 1 and c.ray[0] == 70 and c.scan[0] == 0
    np.testing.assert_allclose(c.points[0], want[:3, 3] + want[:3, :3] @ [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(c.viewpoints[0], want[:3, 3])


def test_transform_matches_the_homogeneous_product_scan_by_scan():
    rng = np.random.default_rng(1)
    S = 20
    ranges = rng.uniform(0.5, 3.2, (S, 141))  # some outside 0.7–3 m: invalid
    ranges[3, 10] = np.nan
    poses = np.column_stack([rng.uniform(-1, 1, (S, 3)), rng.uniform(-3, 3, S), rng.uniform(0, 3, S), rng.uniform(-3, 3, S)])
    he = lamina.HandEye()
    c = lamina.transform(ranges, poses, hand_eye=he)
    th = np.radians(55 + 0.5 * np.arange(141))
    pts = []
    for s in range(S):
        t = np.eye(4)
        t[:3, :3] = rz(poses[s, 3]) @ ry(poses[s, 4]) @ rz(poses[s, 5])
        t[:3, 3] = poses[s, :3]
        P = np.vstack([ranges[s] * np.sin(th), ranges[s] * np.cos(th), np.zeros(141), np.ones(141)])
        ok = np.isfinite(ranges[s]) & (ranges[s] >= 0.7) & (ranges[s] <= 3.0)
        pts.append(((t @ he.matrix) @ P)[:3, ok].T)
    np.testing.assert_allclose(c.points, np.vstack(pts), atol=1e-12)


def test_hand_eye_file_round_trip_and_errors(tmp_path):
    m = np.eye(4)
    m[:3, :3] = rz(0.3) @ ry(0.2)
    m[:3, 3] = [0.01, 0.02, 0.03]
    he = lamina.HandEye(m)
    p = tmp_path / "he.toml"
    he.save(str(p))
    text = p.read_text()
    assert "matrix = [" in text and "translation_mm" in text and "rotation_zyz_deg" in text
    np.testing.assert_allclose(lamina.HandEye.load(str(p)).matrix, m, atol=1e-15)
    bad = m.copy()
    bad[0, 0] = 2
    with pytest.raises(lamina.InvalidInputError, match="orthonormal"):
        lamina.HandEye(bad)
    (tmp_path / "b.toml").write_text("matrix = [[1, 0, 0, 0]]\n")
    with pytest.raises(lamina.ConfigError, match="16 numbers"):
        lamina.HandEye.load(str(tmp_path / "b.toml"))
    with pytest.raises(FileNotFoundError):
        lamina.HandEye.load(str(tmp_path / "none.toml"))
    assert issubclass(lamina.ParseError, lamina.LaminaError)


def test_bad_shapes_are_errors_not_crashes():
    with pytest.raises(lamina.InvalidInputError, match="141"):
        lamina.transform(np.ones((2, 140)), np.zeros((2, 6)))
    with pytest.raises(lamina.InvalidInputError, match="n × 6"):
        lamina.transform(np.ones((2, 141)), np.zeros((2, 5)))
    with pytest.raises(lamina.InvalidInputError, match="non-finite"):
        lamina.transform(np.ones((1, 141)), np.full((1, 6), np.nan))
    with pytest.raises(lamina.InvalidInputError):
        lamina.Scanner(step_deg=0)
    # a non-contiguous view is accepted (copied)
    r = np.ones((4, 282))[:, ::2]
    assert len(lamina.transform(r, np.zeros((4, 6)))) == 4 * 141
