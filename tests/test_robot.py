"""The robot description (issue 18, item 4): lamina's URDF loads in yourdfpy, and its
forward kinematics — flange, TCP, laser — equal the core's arm (lamina::motion's DH
frames) at random joint values; the MJCF of the same robot agrees in MuJoCo."""

from __future__ import annotations

import lamina
import numpy as np
import pytest
from lamina import _lamina
from lamina.robot import JOINTS

yourdfpy = pytest.importorskip("yourdfpy", reason="yourdfpy is in the test extra")


def test_urdf_kinematics_equal_the_core_arm(cli, tmp_path) -> None:
    he = np.eye(4)
    he[:3, :3] = lamina.zyz_to_matrix(0.3, 1.2, -0.4)
    he[:3, 3] = [0.02, -0.05, 0.11]
    lamina.HandEye(he).save(str(tmp_path / "he.toml"))
    r = cli("robot", "--urdf", str(tmp_path / "arm.urdf"), "--hand-eye", str(tmp_path / "he.toml"),
            "--mjcf", str(tmp_path / "arm.xml"))
    assert r.returncode == 0, r.stderr
    u = yourdfpy.URDF.load(str(tmp_path / "arm.urdf"))
    assert u.validate()
    assert u.actuated_joint_names == JOINTS[:7]  # finger2 mimics finger1
    arm = _lamina.arm_model()
    for i, (lo, hi) in enumerate(arm.limits):
        lim = u.joint_map[f"j{i + 1}"].limit
        assert (lim.lower, lim.upper, lim.velocity) == pytest.approx((lo, hi, arm.max_speed[i]))
    depth = float(_lamina.tcp_depth(None))
    g = np.random.default_rng(4)
    for _ in range(20):
        q = np.array([g.uniform(lo, hi) for lo, hi in arm.limits])
        jaw = g.uniform(0, 0.035)
        u.update_cfg(np.append(q, jaw))
        flange = np.array(_lamina.arm_frames(q.tolist())[-1])
        np.testing.assert_allclose(u.get_transform("flange", "base_link"), flange, atol=1e-9)
        tcp = flange.copy()
        tcp[:3, 3] += depth * flange[:3, 2]
        np.testing.assert_allclose(u.get_transform("tcp", "base_link"), tcp, atol=1e-9)
        np.testing.assert_allclose(u.get_transform("laser", "base_link"), flange @ he, atol=1e-9)
        # the jaws open symmetrically along the flange's x
        f1, f2 = (u.get_transform(f"finger{k}", "flange")[:3, 3] for k in (1, 2))
        np.testing.assert_allclose([f1[0], f2[0]], [-jaw, jaw], atol=1e-12)

    mujoco = pytest.importorskip("mujoco", reason="MuJoCo is in the sim extra")
    m = mujoco.MjModel.from_xml_path(str(tmp_path / "arm.xml"))
    d = mujoco.MjData(m)
    for _ in range(5):
        q = np.array([g.uniform(lo, hi) for lo, hi in arm.limits])
        d.qpos[:6] = q
        mujoco.mj_kinematics(m, d)
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "flange")
        flange = np.array(_lamina.arm_frames(q.tolist())[-1])
        np.testing.assert_allclose(d.xpos[b], flange[:3, 3], atol=1e-9)
        np.testing.assert_allclose(d.xmat[b].reshape(3, 3), flange[:3, :3], atol=1e-9)


def test_robot_prints_the_urdf(cli) -> None:
    r = cli("robot")
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith('<?xml version="1.0"?>\n<robot name=') and r.stdout.rstrip().endswith("</robot>")
