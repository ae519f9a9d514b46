"""`lamina import` and lamina.bag: real ROS 1 and ROS 2 bags written with rosbags — a
flange moving up and sideways (tf at 200 Hz), a static flange → laser transform, and
LaserScans of the plane z = 0 whose every ray was taken at its own time — read back:
the ranges in lamina's ray order, the flange poses, the hand-eye, and a motion-
compensated cloud that lies on the plane (which one pose per scan does not)."""

import math

import numpy as np
import pytest

rosbags = pytest.importorskip("rosbags")
import lamina  # noqa: E402
from lamina.bag import Tf, TfBuffer, read_bag, read_scanner  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

N = 71  # −35° … +35° in 1° steps
DT_RAY = 0.001  # 70 ms per sweep: the arm moves 2 cm meanwhile
V = np.array([0.05, 0.0, 0.3])  # flange velocity (m/s)
P0 = np.array([0.3, 0.5, 0.9])


def rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


R_FLANGE = rx(math.pi)                     # the flange looks down
R_FL = R_FLANGE.T @ ry(math.pi / 2)        # laser x down, laser y along base y
T_FL = np.array([0.012, -0.1, 0.1])


def quat(r):
    """(x, y, z, w) of a rotation matrix (Shepperd)."""
    w = math.sqrt(max(0.0, 1 + r[0, 0] + r[1, 1] + r[2, 2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + r[0, 0] - r[1, 1] - r[2, 2])) / 2, r[2, 1] - r[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1 - r[0, 0] + r[1, 1] - r[2, 2])) / 2, r[0, 2] - r[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1 - r[0, 0] - r[1, 1] + r[2, 2])) / 2, r[1, 0] - r[0, 1])
    return x, y, z, w


def flange_at(t):
    return P0 + V * t


def laser_at(t):
    return flange_at(t) + R_FLANGE @ T_FL, R_FLANGE @ R_FL


def scan_ranges(t0):
    """ROS-ordered ranges of the plane z = 0, ray j taken at t0 + j·DT_RAY."""
    out = []
    for j in range(N):
        o, r = laser_at(t0 + j * DT_RAY)
        phi = math.radians(-35 + j)
        d = r @ np.array([math.cos(phi), math.sin(phi), 0.0])
        out.append(-o[2] / d[2])
    return np.array(out, dtype=np.float32)


def cloud_msg(T, header, ranges, reverse=False, with_time=True):
    """The scan as SICK's ROS 2 driver publishes an LMS4000's: a PointCloud2 in the laser's
    frame, float32 x y z intensity and each point's time after the stamp (t, float32 s)."""
    phi = np.radians(-35 + np.arange(N))
    r = ranges.astype(np.float64)
    cols = [r * np.cos(phi), r * np.sin(phi), np.zeros(N), 10.0 + np.arange(N)]
    names = ["x", "y", "z", "intensity"]
    if with_time:
        cols.append(np.arange(N) * DT_RAY)
        names.append("t")
    a = np.column_stack(cols).astype("<f4")
    if reverse:
        a = a[::-1]
    F = T["sensor_msgs/msg/PointField"]
    fields = [F(name=nm, offset=4 * i, datatype=7, count=1) for i, nm in enumerate(names)]
    return T["sensor_msgs/msg/PointCloud2"](header=header, height=1, width=N, fields=fields, is_bigendian=False,
                                            point_step=4 * len(names), row_step=4 * len(names) * N,
                                            data=np.ascontiguousarray(a).view(np.uint8).reshape(-1), is_dense=True)


def write_bag(path, version, cloud=False, reverse=False, with_time=True):
    ts = get_typestore(Stores.ROS1_NOETIC if version == 1 else Stores.ROS2_HUMBLE)
    if "tf2_msgs/msg/TFMessage" not in ts.types:  # rosbags' Noetic store leaves tf2_msgs out
        from rosbags.typesys import get_types_from_msg

        ts.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage"))
    T = ts.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]

    def header(t, frame):
        st = Time(sec=int(t), nanosec=int(round((t - int(t)) * 1e9)))
        return Header(seq=0, stamp=st, frame_id=frame) if version == 1 else Header(stamp=st, frame_id=frame)

    def tfs(t, parent, child, p, r):
        x, y, z, w = quat(r)
        tr = T["geometry_msgs/msg/Transform"](translation=T["geometry_msgs/msg/Vector3"](x=p[0], y=p[1], z=p[2]),
                                              rotation=T["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w))
        return T["tf2_msgs/msg/TFMessage"](transforms=[T["geometry_msgs/msg/TransformStamped"](
            header=header(t, parent), child_frame_id=child, transform=tr)])

    ser = ts.serialize_ros1 if version == 1 else ts.serialize_cdr
    if version == 1:
        from rosbags.rosbag1 import Writer
        w = Writer(path)
    else:
        from rosbags.rosbag2 import Writer
        w = Writer(path, version=9)
    tfm = "tf2_msgs/msg/TFMessage"
    ls = "sensor_msgs/msg/PointCloud2" if cloud else "sensor_msgs/msg/LaserScan"
    with w:
        c_tf = w.add_connection("/tf", tfm, typestore=ts)
        c_st = w.add_connection("/tf_static", tfm, typestore=ts)
        c_scan = w.add_connection("/scan", ls, typestore=ts)
        w.write(c_st, 1, ser(tfs(0.0, "tool0", "laser", T_FL, R_FL), tfm))
        for k in range(201):
            t = k * 0.005
            w.write(c_tf, int(t * 1e9) + 2, ser(tfs(t, "base_link", "tool0", flange_at(t), R_FLANGE), tfm))
        for k in range(9):
            t0 = 0.05 + 0.1 * k
            if cloud:
                w.write(c_scan, int(t0 * 1e9) + 3, ser(cloud_msg(T, header(t0, "laser"), scan_ranges(t0), reverse, with_time), ls))
                continue
            msg = T[ls](header=header(t0, "laser"), angle_min=math.radians(-35), angle_max=math.radians(35),
                        angle_increment=math.radians(1), time_increment=DT_RAY, scan_time=0.1, range_min=0.1,
                        range_max=5.0, ranges=scan_ranges(t0), intensities=np.zeros(0, dtype=np.float32))
            w.write(c_scan, int(t0 * 1e9) + 3, ser(msg, ls))


@pytest.mark.parametrize("version", [1, 2])
def test_import_bag_both_formats(tmp_path, version, cli):
    bag = tmp_path / ("run.bag" if version == 1 else "run")
    write_bag(bag, version)
    out = tmp_path / "o" / "scan.carmen"
    r = cli("import", str(bag), "--scan-topic", "/scan", "--base-frame", "base_link", "--laser-frame", "laser",
            "--out", str(out))
    assert r.returncode == 0, r.stderr
    log = lamina.ScanLog.read(out)
    assert log.ranges.shape == (9, N)
    # lamina's ray k is ROS's ray N−1−k: θ = 90° − φ
    t0s = 0.05 + 0.1 * np.arange(9)
    for i, t0 in enumerate(t0s):
        assert np.allclose(log.ranges[i], scan_ranges(t0)[::-1].astype(float), atol=1e-6)
        t_mid = t0 + DT_RAY * (N - 1) / 2
        assert np.allclose(log.poses[i, :3], flange_at(t_mid), atol=1e-5)  # .carmen writes mm-free metres, 6 decimals
        r_log = lamina.zyz_to_matrix(*log.poses[i, 3:])
        assert np.allclose(r_log, R_FLANGE, atol=1e-5)
    sc = read_scanner(tmp_path / "o" / "scan.scanner.toml")
    assert (sc.start_deg, sc.end_deg, sc.rays) == pytest.approx((55.0, 125.0, N))
    he = lamina.HandEye.load(tmp_path / "o" / "scan.hand_eye.toml").matrix
    assert np.allclose(he[:3, :3], R_FL, atol=1e-9) and np.allclose(he[:3, 3], T_FL, atol=1e-9)
    # the motion-compensated cloud lies on the plane; its viewpoints are the laser at each ray's time
    c = lamina.Cloud.read(tmp_path / "o" / "scan.ply")
    assert len(c) == 9 * N
    assert np.abs(c.points[:, 2]).max() < 2e-6
    for _p, v, s, k in zip(c.points[::37], c.viewpoints[::37], c.scan[::37], c.ray[::37]):
        t = t0s[s] + DT_RAY * (N - 1 - k)
        assert np.allclose(v, laser_at(t)[0], atol=1e-6)
    # one pose per scan (the .carmen through lamina's own transform) leaves the plane by ≈ v_z · 35 ms
    plain = log.to_cloud(sc, lamina.HandEye(he))
    assert np.abs(plain.points[:, 2]).max() > 0.008


@pytest.mark.parametrize("version,reverse", [(2, False), (2, True), (1, False)])
def test_pointcloud2_scans_import_into_the_laserscan_cloud(tmp_path, version, reverse, cli):
    """The same scans as PointCloud2 (per-point time, intensity; in ray order or reversed)
    give the LaserScan import's log and motion-compensated cloud, to float32 precision."""
    ext = ".bag" if version == 1 else ""
    write_bag(tmp_path / f"ls{ext}", version)
    write_bag(tmp_path / f"pc{ext}", version, cloud=True, reverse=reverse)
    for name in ("ls", "pc"):
        r = cli("import", str(tmp_path / f"{name}{ext}"), "--scan-topic", "/scan", "--base-frame", "base_link",
                "--out", str(tmp_path / name / "scan.carmen"))
        assert r.returncode == 0, r.stderr
        assert "warning" not in r.stderr
    assert "(PointCloud2)" in r.stdout
    a, b = (lamina.ScanLog.read(tmp_path / n / "scan.carmen") for n in ("ls", "pc"))
    np.testing.assert_allclose(b.ranges, a.ranges, rtol=0, atol=1e-6)
    np.testing.assert_allclose(b.poses, a.poses, rtol=0, atol=2e-6)
    sa, sb = (read_scanner(tmp_path / n / "scan.scanner.toml") for n in ("ls", "pc"))
    assert sb.rays == sa.rays == N
    assert (sb.start_deg, sb.end_deg, sb.step_deg) == pytest.approx((sa.start_deg, sa.end_deg, sa.step_deg), abs=1e-5)
    ca, cb = (lamina.Cloud.read(tmp_path / n / "scan.ply") for n in ("ls", "pc"))
    assert len(cb) == len(ca) == 9 * N
    np.testing.assert_allclose(cb.points, ca.points, rtol=0, atol=2e-6)
    np.testing.assert_allclose(cb.viewpoints, ca.viewpoints, rtol=0, atol=2e-6)
    assert np.abs(cb.points[:, 2]).max() < 3e-6  # compensated: on the plane
    # the intensity follows its ray: ROS's ray j had 10 + j, lamina's ray k is ROS's N−1−k
    np.testing.assert_array_equal(cb.intensity, 10.0 + (N - 1 - cb.ray))


def test_pointcloud2_without_time_and_bad_clouds(tmp_path, cli):
    write_bag(tmp_path / "pc", 2, cloud=True, with_time=False)
    r = cli("import", str(tmp_path / "pc"), "--scan-topic", "/scan", "--base-frame", "base_link",
            "--out", str(tmp_path / "o" / "scan.carmen"))
    assert r.returncode == 0, r.stderr
    assert "no per-point time" in r.stderr
    c = lamina.Cloud.read(tmp_path / "o" / "scan.ply")
    assert np.abs(c.points[:, 2]).max() > 0.008  # one pose per scan: off the plane, as the .carmen's cloud
    # a cloud out of the laser's plane is not a 2D scanner's
    from lamina.bag import _cloud_scans
    from rosbags.typesys import Stores, get_typestore

    T = get_typestore(Stores.ROS2_HUMBLE).types
    h = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id="laser")
    m = cloud_msg(T, h, scan_ranges(0.1))
    tilted = np.frombuffer(bytes(m.data), dtype="<f4").reshape(N, 5).copy()
    tilted[:, 2] = 0.1 * tilted[:, 0]
    m2 = T["sensor_msgs/msg/PointCloud2"](header=h, height=1, width=N, fields=m.fields, is_bigendian=False,
                                          point_step=m.point_step, row_step=m.row_step,
                                          data=tilted.view(np.uint8).reshape(-1), is_dense=True)
    with pytest.raises(lamina.InvalidInputError, match="leave the laser's plane"):
        _cloud_scans("b", "/scan", [m2], TfBuffer(), 2)
    short = T["sensor_msgs/msg/PointCloud2"](header=h, height=1, width=N - 1, fields=m.fields, is_bigendian=False,
                                             point_step=m.point_step, row_step=m.row_step * (N - 1) // N,
                                             data=np.asarray(m.data)[: m.point_step * (N - 1)], is_dense=True)
    with pytest.raises(lamina.InvalidInputError, match="scan 1 on '/scan' has 70 points, scan 0 71"):
        _cloud_scans("b", "/scan", [m, short], TfBuffer(), 2)
    scattered = tilted.copy()
    scattered[:, 2] = 0
    scattered[::2, :2] = scattered[::2, 1::-1]  # swap x and y of every other point: no fan
    m3 = T["sensor_msgs/msg/PointCloud2"](header=h, height=1, width=N, fields=m.fields, is_bigendian=False,
                                          point_step=m.point_step, row_step=m.row_step,
                                          data=scattered.view(np.uint8).reshape(-1), is_dense=True)
    with pytest.raises(lamina.InvalidInputError, match="not one fan of equally spaced rays"):
        _cloud_scans("b", "/scan", [m3], TfBuffer(), 2)


def test_tf_buffer_composes_and_refuses_to_extrapolate():
    b = TfBuffer()
    ident = np.array([0.0, 0.0, 0.0, 1.0])
    b.add("world", "base", 0.0, Tf(np.array([1.0, 0.0, 0.0]), ident), static=True)
    q90 = np.array([0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4)])  # 90° about z
    b.add("base", "arm", 0.0, Tf(np.zeros(3), ident), static=False)
    b.add("base", "arm", 1.0, Tf(np.array([0.0, 2.0, 0.0]), q90), static=False)
    b.add("world", "cam", 0.0, Tf(np.array([0.0, 0.0, 3.0]), ident), static=True)
    m = b.lookup("world", "arm", 0.5).matrix()
    assert np.allclose(m[:3, 3], [1.0, 1.0, 0.0])  # halfway
    c = math.cos(math.pi / 4)
    assert np.allclose(m[:3, :3], [[c, -c, 0], [c, c, 0], [0, 0, 1]], atol=1e-12)  # slerp: 45°
    # across the tree: cam ← arm = (world ← cam)⁻¹ (world ← arm)
    m2 = b.lookup("cam", "arm", 1.0).matrix()
    assert np.allclose(m2[:3, 3], [1.0, 2.0, -3.0])
    with pytest.raises(ValueError, match="does not cover"):
        b.lookup("world", "arm", 1.5)
    with pytest.raises(ValueError, match="not in the bag's tf"):
        b.lookup("world", "nowhere", 0.5)
    with pytest.raises(ValueError, match="two parents"):
        b.add("cam", "arm", 0.0, Tf(np.zeros(3), ident), static=True)


def test_import_bad_input(tmp_path, cli):
    bag = tmp_path / "run"
    write_bag(bag, 2)
    out = tmp_path / "o" / "scan.carmen"
    base = ["import", str(bag), "--base-frame", "base_link", "--out", str(out)]
    r = cli(*base, "--scan-topic", "/nope")
    assert r.returncode == 1 and "no topic '/nope'" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    r = cli(*base, "--scan-topic", "/tf")
    assert r.returncode == 1 and "not sensor_msgs/LaserScan" in r.stderr
    r = cli("import", str(bag), "--scan-topic", "/scan", "--base-frame", "map", "--out", str(out))
    assert r.returncode == 1 and "frame 'map' is not in the bag's tf" in r.stderr
    r = cli(*base, "--scan-topic", "/scan", "--laser-frame", "camera")
    assert r.returncode == 1 and "not 'camera'" in r.stderr
    junk = tmp_path / "junk.bag"
    junk.write_bytes(b"#ROSBAG V2.0\n\x00\x01")
    r = cli("import", str(junk), "--scan-topic", "/scan", "--base-frame", "b", "--out", str(out))
    assert r.returncode == 1 and "junk.bag" in r.stderr
    r = cli("import", str(tmp_path / "missing.bag"), "--scan-topic", "/scan", "--base-frame", "b", "--out", str(out))
    assert r.returncode == 1
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_read_bag_reports_the_geometry(tmp_path):
    bag = tmp_path / "run.bag"
    write_bag(bag, 1)
    b = read_bag(bag, "/scan")
    assert b.bag_version == 1 and b.frame == "laser" and b.ranges.shape == (9, N)
    assert b.scanner.step_deg == pytest.approx(1.0) and b.scanner.rate_hz == pytest.approx(10.0)


def test_segment_takes_the_scanner_model_beside_an_imported_log(tmp_path, cli):
    """`lamina import` leaves STEM.scanner.toml beside the log (71 rays here, not the
    LMS400's 141): segment projects with it unasked and records it for the next stages."""
    import json

    from lamina.workspace import Workspace

    write_bag(tmp_path / "b", 2)
    r = cli("import", str(tmp_path / "b"), "--scan-topic", "/scan", "--base-frame", "base_link",
            "--out", str(tmp_path / "o" / "scan.carmen"))
    assert r.returncode == 0, r.stderr
    r = cli("segment", str(tmp_path / "o" / "scan.carmen"), "--out", str(tmp_path / "seg"), "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["scanner"] == str((tmp_path / "o" / "scan.scanner.toml").resolve()) and d["points"] == 9 * N
    assert Workspace(tmp_path / "seg").segment_scanner() == tmp_path / "o" / "scan.scanner.toml"
    # the same log with the LMS400's model is refused, naming both counts
    (tmp_path / "o" / "scan.scanner.toml").rename(tmp_path / "elsewhere.toml")
    r = cli("segment", str(tmp_path / "o" / "scan.carmen"), "--out", str(tmp_path / "seg2"))
    assert r.returncode == 1 and "71" in r.stderr and "141" in r.stderr, r.stderr
    r = cli("segment", str(tmp_path / "o" / "scan.carmen"), "--scanner", str(tmp_path / "elsewhere.toml"),
            "--out", str(tmp_path / "seg3"))
    assert r.returncode == 0, r.stderr
