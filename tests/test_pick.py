"""`lamina pick` and lamina.pick: the MJCF arm against the core's kinematics (two
implementations of the same DH chain), the closed mesh's mass properties against the
box formulas, the convex pieces inside the object, a pick of a box in MuJoCo whose
result is checked by replaying the written trajectory file through a separate
controller loop, the trajectory format, and bad input."""

import json
import math

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from conftest import box_mesh, json_result  # noqa: E402
from lamina import _lamina  # noqa: E402
from lamina.pick import (  # noqa: E402
    ARM,
    TRAJECTORY_HEADER,
    convex_pieces,
    mass_properties,
    pick,
    pick_scene_dir,
    read_trajectory_csv,
    world_mjcf,
)

BOX = box_mesh((-0.02, 0.87, 0.0), (0.02, 0.93, 0.08))  # 4 × 6 × 8 cm on the table at (0, 0.9)
OTHER = box_mesh((0.15, 0.85, 0.0), (0.25, 0.95, 0.15))


def test_mass_properties_match_the_box_formulas():
    v, f = BOX
    m, com, inertia = mass_properties(v, f, density=500.0)
    a, b, c = 0.04, 0.06, 0.08
    assert m == pytest.approx(500.0 * a * b * c, rel=1e-12)
    assert np.allclose(com, [0.0, 0.9, 0.04], atol=1e-12)
    expect = m / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    assert np.allclose(inertia, expect, atol=1e-12)
    with pytest.raises(ValueError, match="no volume"):
        mass_properties(v, f[:, ::-1].copy())  # inside out


def test_convex_pieces_lie_inside_and_cover_the_surface():
    v, f = BOX
    pieces = convex_pieces(v, f, pieces=12)
    pts = np.vstack(pieces)
    lo, hi = v.min(0), v.max(0)
    assert np.all(pts >= lo - 1e-12) and np.all(pts <= hi + 1e-12)  # a convex object holds every hull
    # every corner of the box belongs to a piece (the hulls reach the real extremes)
    for corner in v:
        assert min(np.linalg.norm(p - corner, axis=1).min() for p in pieces) < 1e-12


def test_mjcf_arm_matches_the_core_kinematics():
    xml = world_mjcf([BOX], 0.0, (-0.5, 0.4, 0.5, 1.4))
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    depth = _lamina.tcp_depth()
    jq = [model.jnt_qposadr[model.joint(f"j{i + 1}").id] for i in range(6)]
    for _ in range(20):
        q = np.array([rng.uniform(lo, hi) for lo, hi in ARM.limits])
        data.qpos[jq] = q
        mujoco.mj_kinematics(model, data)
        F = np.array(_lamina.arm_frames(q.tolist())[6])
        b = model.body("flange").id
        assert np.allclose(data.xpos[b], F[:3, 3], atol=1e-9)
        assert np.allclose(data.xmat[b].reshape(3, 3), F[:3, :3], atol=1e-9)
        tcp = F[:3, 3] + depth * F[:3, 2]
        assert np.allclose(data.site_xpos[model.site("tcp").id], tcp, atol=1e-9)


def _replay(xml: str, rows: np.ndarray, body: str) -> np.ndarray:
    """A controller of its own: the file's rows linearly interpolated onto the servos at
    the physics rate from the home pose; returns the body's final position."""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    jq = [model.jnt_qposadr[model.joint(f"j{i + 1}").id] for i in range(6)]
    data.qpos[jq] = rows[0, 1:7]
    for k in (1, 2):
        data.qpos[model.jnt_qposadr[model.joint(f"f{k}").id]] = 0.035
    data.ctrl[:6], data.ctrl[6] = rows[0, 1:7], 0.035
    for _ in range(750):  # the same 1.5 s of settling
        mujoco.mj_step(model, data)
    dt = model.opt.timestep
    for k in range(int((rows[-1, 0] + 1.0) / dt)):
        t = k * dt
        data.ctrl[:6] = [np.interp(t, rows[:, 0], rows[:, c]) for c in range(1, 7)]
        data.ctrl[6] = np.interp(t, rows[:, 0], rows[:, 7]) / 2
        mujoco.mj_step(model, data)
    return data.xpos[model.body(body).id].copy()


@pytest.mark.timeout(240)
def test_pick_a_box_and_replay_its_trajectory(tmp_path, cli):
    d = tmp_path / "scene"
    (d / "closed").mkdir(parents=True)
    for k, (v, f) in enumerate([BOX, OTHER]):
        _lamina.write_mesh(str(d / "closed" / f"object_{k:02d}.ply"), v, f)
    goal = (-0.25, 0.75, 0.0)
    r = cli("pick", str(d), "--object", "0", "--goal", ",".join(map(str, goal)), "--out", str(tmp_path / "out"),
            "--json", timeout=200)
    assert r.returncode == 0, r.stderr
    printed = json_result(r, "pick")
    rep = json.loads((tmp_path / "out" / "report.json").read_text())
    assert printed["success"] and printed["report"] == json.loads(json.dumps(rep, allow_nan=False))
    assert rep["success"] and rep["lifted"] and rep["held"] and rep["placed"] and rep["stays_put"]
    assert rep["arm_contacts_with_other_things"] == []
    assert rep["mass_kg"] == pytest.approx(500 * 0.04 * 0.06 * 0.08, rel=1e-9)
    rows = read_trajectory_csv(tmp_path / "out" / "trajectory.csv")
    assert (tmp_path / "out" / "trajectory.csv").read_text().splitlines()[0] == TRAJECTORY_HEADER
    # the format: time rising by one period, joints within the limits, phases 1…5 in order
    assert np.all(np.diff(rows[:, 0]) > 0) and np.all(np.diff(rows[:, 0]) <= 0.01 + 1e-4)
    for j, (lo, hi) in enumerate(ARM.limits):
        assert np.all(rows[:, 1 + j] >= lo - 1e-6) and np.all(rows[:, 1 + j] <= hi + 1e-6)
    assert list(np.unique(rows[:, 8])) == [1, 2, 3, 4, 5] and np.all(np.diff(rows[:, 8]) >= 0)
    assert rows[0, 1:7] == pytest.approx(ARM.home, abs=1e-6)
    # the jaws close in phase 2 and are open again at the end
    assert rows[rows[:, 8] == 2, 7].min() == 0.0 and rows[-1, 7] > 0.04
    # where the TCP lets go (first open row of phase 5), by the core's FK: the box's centre
    # carried from (0, 0.9) to the goal, its bottom on the table
    rel = rows[(rows[:, 8] == 5) & (rows[:, 7] > 0)][0]
    grasp = rows[(rows[:, 8] == 2) & (rows[:, 7] == 0)][0]
    tcp = lambda q: (lambda F: F[:3, 3] + _lamina.tcp_depth() * F[:3, 2])(np.array(_lamina.arm_frames(list(q))[6]))  # noqa: E731
    moved = tcp(rel[1:7]) - tcp(grasp[1:7])
    assert np.allclose(moved, np.array(goal) - np.array([0.0, 0.9, 0.0]), atol=1e-3)
    # replayed by this test's own controller loop from the written files: the box ends at the goal
    xml = (tmp_path / "out" / "world.xml").read_text()
    p = _replay(xml, rows, "object0")
    assert math.dist(p[:2], goal[:2]) < 0.02 and abs(p[2] - 0.04) < 0.005
    # the other box was not disturbed
    q = _replay(xml, rows, "object1")
    assert math.dist(q, [0.2, 0.9, 0.075]) < 0.005


def test_pick_refuses_bad_input(tmp_path, cli):
    with pytest.raises(ValueError, match="does not exist"):
        pick([BOX], 1, (0, 0.7, 0))
    with pytest.raises(ValueError, match="three finite"):
        pick([BOX], 0, (0, float("nan"), 0))
    with pytest.raises(Exception, match="no grasp could be planned"):
        pick([BOX, OTHER], 0, (2.5, 0.0, 0.0))  # out of reach
    d = tmp_path / "scene"
    d.mkdir()
    out = tmp_path / "out"
    r = cli("pick", str(d), "--object", "0", "--goal", "0,0.7,0", "--out", str(out))
    assert r.returncode == 1 and "no closed/object_NN.ply" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    _lamina.write_mesh(str(d / "object_00.ply"), *BOX)
    r = cli("pick", str(d), "--object", "0", "--goal", "0,0.7", "--out", str(out))
    assert r.returncode == 1 and "--goal must be x,y,z" in r.stderr
    r = cli("pick", str(d), "--object", "3", "--goal", "0,0.7,0", "--out", str(out))
    assert r.returncode == 1 and "no object_03.ply" in r.stderr
    r = cli("pick", str(d), "--object", "0", "--goal", "0,0.7,0", "--out", str(out), "--physics", "truth")
    assert r.returncode == 1 and "truth/" in r.stderr
    assert not out.exists() or not any(out.iterdir())  # nothing partial


def test_trajectory_reader_names_the_bad_line(tmp_path):
    p = tmp_path / "t.csv"
    p.write_text("t,q1\n")
    with pytest.raises(ValueError, match=r"t.csv:1: expected the header"):
        read_trajectory_csv(p)
    p.write_text(TRAJECTORY_HEADER + "\n0,0,0,0,0,0,0,0.05,1\n0.01,0,0,0,0,0,0,0.05\n")
    with pytest.raises(ValueError, match=r"t.csv:3: expected 9 values"):
        read_trajectory_csv(p)
    p.write_text(TRAJECTORY_HEADER + "\n0,0,0,x,0,0,0,0.05,1\n")
    with pytest.raises(ValueError, match=r"t.csv:2:"):
        read_trajectory_csv(p)


def test_pick_scene_dir_writes_nothing_when_planning_fails(tmp_path):
    d = tmp_path / "scene"
    d.mkdir()
    for k, (v, f) in enumerate([BOX, OTHER]):
        _lamina.write_mesh(str(d / f"object_{k:02d}.ply"), v, f)
    out = tmp_path / "out"
    with pytest.raises(Exception, match="no grasp could be planned"):
        pick_scene_dir(d, 0, (2.5, 0.0, 0.0), out)
    assert not out.exists() or not any(out.iterdir())
