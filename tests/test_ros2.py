"""ROS 2 out (issue 18, item 4): a run exported as an MCAP bag reads back with rosbags —
every topic, type and count as written, the cloud equal to cloud.ply, the tf equal to
the log's poses and the hand-eye, each mesh's triangles, the grasps' flange poses, the
JointTrajectory equal to trajectory.csv. The bag is read with the definitions it
carries (moveit_msgs/Grasp is not in rosbags' stores): what another reader would see."""

from __future__ import annotations

import json
from pathlib import Path

import lamina
import numpy as np
import pytest
from lamina import _lamina
from lamina.cloud import Cloud
from lamina.log import ScanLog
from lamina.pick import write_trajectory_csv

pytest.importorskip("rosbags", reason="rosbags is in the ros extra")


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    from lamina.grasping import grasps_for_dir, write_json
    from lamina.reconstruct import reconstruct_dir

    d = tmp_path_factory.mktemp("run")
    res = lamina.simulate(lamina.load_scene("builtin:jug"), seed=0)
    res.write(d)
    lamina.segment(res.cloud).write(d / "segment")
    reconstruct_dir(d / "segment", d / "closed", res.cloud, method="watertight")
    write_json(grasps_for_dir(d / "closed", table_z=0.0, per_part=2), d / "grasps.json")
    # a pick's trajectory (the exporter converts the file; the physics is test_pick's)
    g = np.random.default_rng(0)
    n = 40
    rows = np.column_stack([np.arange(n) * 0.01, g.uniform(-1, 1, (n, 6)), np.linspace(0.06, 0.03, n),
                            np.repeat([1, 2, 3, 4], n // 4)])
    (d / "pick" / "object_01").mkdir(parents=True)
    write_trajectory_csv(d / "pick" / "object_01" / "trajectory.csv", rows)
    return d


def _read(bag: Path):
    from rosbags.highlevel import AnyReader

    out: dict[str, list] = {}
    types = {}
    with AnyReader([bag]) as r:
        for c in r.connections:
            types[c.topic] = c.msgtype
        for conn, t, raw in r.messages():
            out.setdefault(conn.topic, []).append((t, r.deserialize(raw, conn.msgtype)))
    return types, out


def _quat_matrix(q) -> np.ndarray:
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _tf_matrix(tr) -> np.ndarray:
    m = np.eye(4)
    r, t = tr.rotation, tr.translation
    m[:3, :3] = _quat_matrix((r.x, r.y, r.z, r.w))
    m[:3, 3] = (t.x, t.y, t.z)
    return m


def _zyz(a, b, c) -> np.ndarray:
    def rz(t):
        return np.array([[np.cos(t), -np.sin(t), 0], [np.sin(t), np.cos(t), 0], [0, 0, 1]])

    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    return rz(a) @ ry @ rz(c)


def test_exported_bag_reads_back_as_written(run: Path, tmp_path: Path, cli) -> None:
    bag = tmp_path / "run_bag"
    r = cli("export", str(run), "--out", str(bag), timeout=200)
    assert r.returncode == 0, r.stderr
    mcap = list(bag.glob("*.mcap"))
    assert len(mcap) == 1 and mcap[0].read_bytes()[:8] == b"\x89MCAP0\r\n"
    types, msgs = _read(bag)
    log = ScanLog.read(run / "scan.carmen")
    grasps = json.loads((run / "grasps.json").read_text())
    closed = sorted((run / "closed").glob("object_*.ply"))
    want = {"/tf": ("tf2_msgs/msg/TFMessage", len(log)), "/tf_static": ("tf2_msgs/msg/TFMessage", 1),
            "/lamina/cloud": ("sensor_msgs/msg/PointCloud2", 1),
            "/lamina/objects": ("visualization_msgs/msg/Marker", len(closed)),
            "/lamina/table": ("visualization_msgs/msg/Marker", 1), "/lamina/table_plane": ("shape_msgs/msg/Plane", 1),
            "/lamina/grasps": ("moveit_msgs/msg/Grasp", sum(len(o["grasps"]) for o in grasps["objects"])),
            "/lamina/pick": ("trajectory_msgs/msg/JointTrajectory", 1)}
    assert {k: (types[k], len(v)) for k, v in msgs.items()} == want
    # what the command printed is what is there
    for topic, (typ, n) in want.items():
        assert any(line.split() == [topic, typ, str(n)] for line in r.stdout.splitlines()), r.stdout

    # the cloud: cloud.ply's float32 points, x y z at offsets 0 4 8
    ply = Cloud.read(run / "cloud.ply")
    (_, pc), = msgs["/lamina/cloud"]
    assert (pc.width, pc.height, pc.header.frame_id) == (len(ply), 1, "base_link")
    assert [(f.name, f.offset, f.datatype) for f in pc.fields][:3] == [("x", 0, 7), ("y", 4, 7), ("z", 8, 7)]
    xyz = np.frombuffer(bytes(pc.data), dtype="<f4").reshape(len(ply), pc.point_step // 4)[:, :3]
    np.testing.assert_array_equal(xyz.astype(np.float64), ply.points)

    # tf: base_link → flange at every scan's time, the log's pose (ZYZ computed here)
    for (t, m), pose, stamp in zip(msgs["/tf"], log.poses, log.stamps):
        (tr,) = m.transforms
        assert (tr.header.frame_id, tr.child_frame_id) == ("base_link", "flange")
        assert t == round(stamp * 1e9)
        want_m = np.eye(4)
        want_m[:3, :3], want_m[:3, 3] = _zyz(*pose[3:]), pose[:3]
        np.testing.assert_allclose(_tf_matrix(tr.transform), want_m, atol=1e-12)
    (_, st), = msgs["/tf_static"]
    frames = {(x.header.frame_id, x.child_frame_id): _tf_matrix(x.transform) for x in st.transforms}
    np.testing.assert_allclose(frames[("flange", "laser")], lamina.HandEye().matrix, atol=1e-12)
    depth = float(_lamina.tcp_depth(None))
    assert 0.05 < depth < 0.3
    np.testing.assert_allclose(frames[("flange", "tcp")][:3, 3], [0, 0, depth], atol=1e-15)

    # meshes: TRIANGLE_LIST, three points per face, the mesh's own corners
    for (_, mk), path in zip(msgs["/lamina/objects"], closed):
        v, f = _lamina.read_mesh(str(path))
        assert mk.type == 11 and mk.id == int(path.stem.split("_")[1]) and len(mk.points) == 3 * len(f)
        p = np.array([[q.x, q.y, q.z] for q in mk.points])
        np.testing.assert_array_equal(p, v[f.reshape(-1)])

    # the table plane is the segmentation's
    summary = json.loads((run / "segment" / "summary.json").read_text())
    (_, plane), = msgs["/lamina/table_plane"]
    np.testing.assert_array_equal(plane.coef, summary["planes"][0]["coefficients"])

    # grasps: the flange pose is the TCP pose moved back by the TCP depth along its z
    flat = [(o, g) for o in grasps["objects"] for g in o["grasps"]]
    for (_, gm), (o, g) in zip(msgs["/lamina/grasps"], flat):
        tcp = np.array(g["matrix"])
        p = gm.grasp_pose.pose
        np.testing.assert_allclose([p.position.x, p.position.y, p.position.z], tcp[:3, 3] - depth * tcp[:3, 2], atol=1e-12)
        np.testing.assert_allclose(_quat_matrix((p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w)),
                                   tcp[:3, :3], atol=1e-12)
        assert gm.grasp_quality == g["score"] and gm.id.startswith(Path(o["file"]).stem + "/")
        d = gm.pre_grasp_approach.direction.vector
        np.testing.assert_allclose([d.x, d.y, d.z], g["approach"], atol=1e-12)
        assert gm.pre_grasp_posture.points[0].positions[0] == pytest.approx(g["opening"] / 2)
        assert gm.grasp_posture.points[0].positions[0] == pytest.approx(g["width"] / 2)

    # the pick: trajectory.csv row by row
    rows = np.loadtxt(run / "pick" / "object_01" / "trajectory.csv", delimiter=",", skiprows=1)
    (_, jt), = msgs["/lamina/pick"]
    assert jt.joint_names == ["j1", "j2", "j3", "j4", "j5", "j6", "finger1_joint"]
    q = np.array([p.positions for p in jt.points])
    ts = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in jt.points])
    np.testing.assert_array_equal(q[:, :6], rows[:, 1:7])
    np.testing.assert_allclose(q[:, 6] * 2, rows[:, 7], rtol=0, atol=1e-15)
    np.testing.assert_allclose(ts, rows[:, 0], rtol=0, atol=1e-9)


def test_export_refuses_an_existing_target_and_a_missing_run(run: Path, tmp_path: Path, cli) -> None:
    (tmp_path / "there").mkdir()
    r = cli("export", str(run), "--out", str(tmp_path / "there"))
    assert r.returncode == 1 and "exists" in r.stderr
    r = cli("export", str(tmp_path / "nothing"), "--out", str(tmp_path / "b"))
    assert r.returncode == 1 and "nothing: no such" in r.stderr and not (tmp_path / "b").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["there"]  # nothing left behind
