"""ROS bags in (``lamina import``): sensor_msgs/LaserScan or sensor_msgs/PointCloud2 scans
(what SICK's ROS 2 driver publishes for the LMS4000: one planar cloud per scan in the
laser's frame, with intensity and, where given, each point's time) and tf2
(tf2_msgs/TFMessage on /tf and /tf_static) from ROS 1 (.bag) and ROS 2 (a directory,
sqlite3 or MCAP) bags, read with the pure-Python ``rosbags`` library. docs/formats.md
("ROS bags") has the conventions.

For every scan: the flange pose in the base frame at the scan's middle ray (the
``.carmen`` ODOM line), the laser's pose at every ray — interpolated between the poses at
the first and the last ray, as laser_geometry's transformLaserScanToPointCloud does, and
projected by the core's one path (``scan::transform_rays``) — for a motion-compensated cloud, and the LaserScan's rays mapped onto lamina's scanner model:
ROS measures the angle φ counter-clockwise about +z from +x, lamina's θ from +y toward +x
in the same plane, so θ = 90° − φ and lamina's ray k is ROS's ray N−1−k.
Must not: filter or segment (the cloud goes on to ``lamina segment``).
"""

from __future__ import annotations

import math
import os
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ._errors import InvalidInputError
from ._lamina import HandEye, Scanner, interpolate_pose, quaternion_to_matrix
from .cloud import Cloud
from .log import ScanLog
from .workspace import staged, write_text_atomic

__all__ = ["TfBuffer", "BagScans", "read_bag", "bag_log", "import_bag", "write_scanner", "read_scanner"]


class Tf:
    """A rigid transform: p_parent = R(q) · p_child + t, with q = (x, y, z, w) as ROS
    writes it. Held as a 4×4 matrix built by the core (``quaternion_to_matrix``);
    interpolated by the core too (``interpolate_pose``: lerp and shortest-arc slerp)."""

    __slots__ = ("_m",)

    def __init__(self, t, q):
        m = np.eye(4)
        m[:3, :3] = quaternion_to_matrix(tuple(float(v) for v in q))
        m[:3, 3] = np.asarray(t, dtype=np.float64)
        self._m = m

    @classmethod
    def _of(cls, m: np.ndarray) -> "Tf":
        tf = cls.__new__(cls)
        tf._m = m
        return tf

    def __mul__(self, o: "Tf") -> "Tf":
        return Tf._of(self._m @ o._m)

    def inverse(self) -> "Tf":
        r, t = self._m[:3, :3], self._m[:3, 3]
        m = np.eye(4)
        m[:3, :3], m[:3, 3] = r.T, -r.T @ t
        return Tf._of(m)

    def matrix(self) -> np.ndarray:
        return self._m.copy()

    @staticmethod
    def lerp(a: "Tf", b: "Tf", s: float) -> "Tf":
        return Tf._of(interpolate_pose(a._m, b._m, s))


class TfBuffer:
    """The tf tree of a bag: per (parent, child) edge a time series (or one static
    transform); ``lookup(target, source, t)`` gives target ← source at t, interpolating
    each dynamic edge between its samples (translation linear, rotation slerp) and
    refusing to extrapolate beyond ``tolerance`` seconds, as tf2 does."""

    def __init__(self, tolerance: float = 0.0):
        self.static: dict[tuple[str, str], Tf] = {}
        self.dynamic: dict[tuple[str, str], list[tuple[float, Tf]]] = defaultdict(list)
        self.parent: dict[str, str] = {}
        self.tolerance = tolerance
        self._times: dict[tuple[str, str], np.ndarray] = {}
        self._sorted = True

    def add(self, parent: str, child: str, stamp: float, tf: Tf, static: bool) -> None:
        parent, child = parent.lstrip("/"), child.lstrip("/")
        if self.parent.setdefault(child, parent) != parent:
            raise InvalidInputError(f"frame '{child}' has two parents ('{self.parent[child]}' and '{parent}')")
        if static:
            self.static[(parent, child)] = tf
        else:
            self.dynamic[(parent, child)].append((stamp, tf))
            self._sorted = False

    def _edge(self, parent: str, child: str, t: float) -> Tf:
        if (parent, child) in self.static:
            return self.static[(parent, child)]
        s = self.dynamic[(parent, child)]
        if not self._sorted:  # once after the last add: sorted samples and their times
            for v in self.dynamic.values():
                v.sort(key=lambda x: x[0])
            self._times = {k: np.array([x[0] for x in v]) for k, v in self.dynamic.items()}
            self._sorted = True
        times = self._times[(parent, child)]
        if t < times[0] - self.tolerance or t > times[-1] + self.tolerance:
            raise InvalidInputError(f"no transform {parent} → {child} at t = {t:.6f} s (known from {times[0]:.6f} to "
                             f"{times[-1]:.6f} s): the bag's tf does not cover this scan")
        i = int(np.searchsorted(times, t))
        if i <= 0:
            return s[0][1]
        if i >= len(s):
            return s[-1][1]
        (t0, a), (t1, b) = s[i - 1], s[i]
        return Tf.lerp(a, b, 0.0 if t1 == t0 else (t - t0) / (t1 - t0))

    def _chain(self, frame: str) -> list[str]:
        out = [frame]
        seen = {frame}
        while out[-1] in self.parent:
            p = self.parent[out[-1]]
            if p in seen:
                raise InvalidInputError(f"the tf tree has a cycle through '{p}'")
            seen.add(p)
            out.append(p)
        return out

    def frames(self) -> set[str]:
        return set(self.parent) | set(self.parent.values())

    def lookup(self, target: str, source: str, t: float) -> Tf:
        """target ← source at time t."""
        target, source = target.lstrip("/"), source.lstrip("/")
        for f in (target, source):
            if f not in self.frames():
                raise InvalidInputError(f"frame '{f}' is not in the bag's tf (frames: {', '.join(sorted(self.frames()))})")
        up_s, up_t = self._chain(source), self._chain(target)
        common = next((f for f in up_s if f in set(up_t)), None)
        if common is None:
            raise InvalidInputError(f"frames '{target}' and '{source}' are not connected in the bag's tf")
        ident = Tf._of(np.eye(4))

        def down(chain):  # common ancestor ← the chain's first frame

            tf = ident
            path = chain[:chain.index(common)]
            for child in reversed(path):
                tf = tf * self._edge(self.parent[child], child, t)
            return tf
        root_from_source = down(up_s)
        root_from_target = down(up_t)
        return root_from_target.inverse() * root_from_source

    def parent_of(self, frame: str) -> str | None:
        return self.parent.get(frame.lstrip("/"))


@dataclass
class BagScans:
    """What a bag holds for lamina: S scans of N rays in lamina's ray order."""

    ranges: np.ndarray          # S × N (m; invalid readings as the bag has them, NaN for inf)
    stamps: np.ndarray          # S (s): the time of ROS's first ray
    time_increment: np.ndarray  # S (s between rays)
    scanner: Scanner
    frame: str                  # the scans' frame_id
    tf: TfBuffer
    bag_version: int            # 1 or 2
    intensity: np.ndarray | None = None  # S × N in lamina's ray order, when the scans carry it
    msgtype: str = "sensor_msgs/msg/LaserScan"
    per_ray_time: bool = True   # False: a PointCloud2 without a time field (every ray at the stamp)


def _stamp(h) -> float:
    s = h.stamp
    return float(s.sec) + 1e-9 * float(s.nanosec)


def read_bag(path: str | os.PathLike, scan_topic: str) -> BagScans:
    """Reads the LaserScans of ``scan_topic`` and all of /tf and /tf_static."""
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.typesys import Stores, get_typestore

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(2, "no such file", str(path))
    store = get_typestore(Stores.ROS2_HUMBLE)
    try:
        reader = AnyReader([path], default_typestore=store)
        reader.open()
    except (AnyReaderError, Exception) as e:  # rosbags raises several kinds for damaged bags
        raise InvalidInputError(f"{path}: not a readable ROS 1 or ROS 2 bag ({e})") from None
    tf = TfBuffer()
    scans: list[Any] = []   # sensor_msgs/LaserScan messages (rosbags' generated types)
    try:
        topics = {c.topic: c.msgtype for c in reader.connections}
        if scan_topic not in topics:
            raise InvalidInputError(f"{path}: no topic '{scan_topic}' (topics: {', '.join(sorted(topics))})")
        msgtype = topics[scan_topic]
        if msgtype not in ("sensor_msgs/msg/LaserScan", "sensor_msgs/msg/PointCloud2"):
            raise InvalidInputError(f"{path}: '{scan_topic}' carries {msgtype}, not sensor_msgs/LaserScan or PointCloud2")
        conns = [c for c in reader.connections if c.topic in (scan_topic, "/tf", "/tf_static", "tf", "tf_static")]
        for conn, _, raw in reader.messages(connections=conns):
            msg: Any = reader.deserialize(raw, conn.msgtype)
            if conn.topic == scan_topic:
                scans.append(msg)
            elif conn.msgtype == "tf2_msgs/msg/TFMessage":
                static = conn.topic.lstrip("/") == "tf_static"
                for ts in msg.transforms:
                    tr, ro = ts.transform.translation, ts.transform.rotation
                    q = np.array([ro.x, ro.y, ro.z, ro.w], dtype=float)
                    qn = np.linalg.norm(q)
                    if not qn > 0:
                        raise InvalidInputError(f"{path}: a zero quaternion in {conn.topic} ({ts.header.frame_id} → {ts.child_frame_id})")
                    tf.add(ts.header.frame_id, ts.child_frame_id, _stamp(ts.header),
                           Tf(np.array([tr.x, tr.y, tr.z], dtype=float), q / qn), static)
        version = 2 if reader.is2 else 1
    finally:
        reader.close()
    if not scans:
        raise InvalidInputError(f"{path}: no messages on '{scan_topic}'")
    if msgtype == "sensor_msgs/msg/PointCloud2":
        return _cloud_scans(path, scan_topic, scans, tf, version)
    first: Any = scans[0]
    n = len(first.ranges)
    for k, s in enumerate(scans):
        if len(s.ranges) != n or not math.isclose(s.angle_min, first.angle_min, abs_tol=1e-9) \
                or not math.isclose(s.angle_increment, first.angle_increment, abs_tol=1e-12):
            raise InvalidInputError(f"{path}: scan {k} on '{scan_topic}' has another geometry (rays or angles) than scan 0")
    if not first.angle_increment > 0 or n < 2:
        raise InvalidInputError(f"{path}: LaserScan angle_increment must be > 0 with ≥ 2 rays")
    inc = math.degrees(first.angle_increment)
    amax = math.degrees(first.angle_min) + (n - 1) * inc
    rate = 1.0 / first.scan_time if first.scan_time > 0 else 190.0
    scanner = Scanner(start_deg=90.0 - amax, end_deg=90.0 - math.degrees(first.angle_min), step_deg=inc,
                      range_min=float(first.range_min), range_max=float(first.range_max), rate_hz=rate)
    ranges = np.array([np.asarray(s.ranges, dtype=np.float64)[::-1] for s in scans])
    ranges[~np.isfinite(ranges)] = np.nan
    inten = None
    if all(len(s.intensities) == n for s in scans):
        inten = np.array([np.asarray(s.intensities, dtype=np.float64)[::-1] for s in scans])
    return BagScans(ranges, np.array([_stamp(s.header) for s in scans]), np.array([float(s.time_increment) for s in scans]),
                    scanner, first.header.frame_id.lstrip("/"), tf, version, inten)


# a PointCloud2's per-point time, by the names drivers give it: seconds after the stamp
# when a float, nanoseconds after it when an integer
TIME_FIELDS = ("t", "time", "time_offset", "timestamp")


def _cloud_scans(path, topic: str, msgs: list, tf: TfBuffer, version: int) -> BagScans:
    """PointCloud2 scans as rays: every message one scan of the same N points in ray order
    (invalid rays as zero or NaN points), in the laser's plane z = 0. A ray's range is its
    point's distance from the origin; the rays' angles φ = atan2(y, x) (or the ``azimuth``
    field) are fitted by least squares as φ_k = φ₀ + k·Δ over every valid point of every
    scan — a scan whose points stray from that fan, or from the plane, is refused."""
    from .ros2 import decode_pointcloud2

    n = int(msgs[0].width) * int(msgs[0].height)
    frame = msgs[0].header.frame_id.lstrip("/")
    xs: list[np.ndarray] = []
    inten: list[np.ndarray | None] = []
    times: list[np.ndarray | None] = []
    for k, m in enumerate(msgs):
        if int(m.width) * int(m.height) != n:
            raise InvalidInputError(f"{path}: scan {k} on '{topic}' has {int(m.width) * int(m.height)} points, scan 0 "
                                    f"{n}: lamina needs every ray of every scan (invalid ones as zero or NaN points)")
        try:
            f = decode_pointcloud2(m)
        except InvalidInputError as e:
            raise InvalidInputError(f"{path}: scan {k} on '{topic}': {e}") from None
        if not {"x", "y"} <= set(f):
            raise InvalidInputError(f"{path}: the PointCloud2 on '{topic}' has no x and y fields ({', '.join(f)})")
        z = f.get("z", np.zeros(n))
        xs.append(np.column_stack([f["x"], f["y"], z, f["azimuth"] if "azimuth" in f else np.full(n, np.nan)]
                                  ).astype(np.float64))
        iv = f.get("intensity", f.get("i"))
        inten.append(None if iv is None else np.asarray(iv, dtype=np.float64))
        tk = next((f[t] for t in TIME_FIELDS if t in f), None)
        if tk is None:
            times.append(None)
        else:
            times.append(np.asarray(tk, dtype=np.float64) * (1e-9 if np.issubdtype(tk.dtype, np.integer) else 1.0))
    if n < 2:
        raise InvalidInputError(f"{path}: the PointCloud2 scans on '{topic}' have {n} point(s); a scan needs ≥ 2 rays")
    p = np.array(xs)  # S × N × 4
    r = np.linalg.norm(p[:, :, :3], axis=2)
    valid = np.isfinite(r) & (r > 0)
    if not valid.any():
        raise InvalidInputError(f"{path}: no valid point on '{topic}'")
    if (np.abs(p[:, :, 2][valid]) > 1e-3 * r[valid] + 1e-6).any():
        raise InvalidInputError(f"{path}: the points on '{topic}' leave the laser's plane z = 0 (not a 2D scanner's "
                                "scans, or not in the laser's frame)")
    phi = np.where(np.isnan(p[:, :, 3]), np.arctan2(p[:, :, 1], p[:, :, 0]), p[:, :, 3])
    k_all = np.broadcast_to(np.arange(n), r.shape)
    ks, ph = [], []
    for i in range(len(msgs)):  # unwrapped along each scan's valid rays
        v = valid[i]
        ks.append(k_all[i][v])
        ph.append(np.unwrap(phi[i][v]))
    kk, pp = np.concatenate(ks), np.concatenate(ph)
    if len(np.unique(kk)) < 2:
        raise InvalidInputError(f"{path}: fewer than two rays of '{topic}' are ever valid: their angles are unknown")
    step, a0 = np.polyfit(kk, pp, 1)
    resid = np.abs(pp - (a0 + step * kk)).max()
    if not abs(step) > 0 or resid > max(1e-3, 0.05 * abs(step)):
        raise InvalidInputError(f"{path}: the points of '{topic}' are not one fan of equally spaced rays (off by "
                                f"{math.degrees(resid):.3g}°)")
    order = np.arange(n) if step > 0 else np.arange(n)[::-1]  # ROS order: φ increasing
    amin = a0 + step * order[0]
    inc = abs(step)
    stamps, dts = [], []
    for m, t in zip(msgs, times):
        s0 = _stamp(m.header)
        if t is None:
            stamps.append(s0)
            dts.append(0.0)
        else:
            tt = t[order]
            stamps.append(s0 + tt[0])
            dts.append((tt[-1] - tt[0]) / (n - 1))
    lamina_order = order[::-1]  # lamina's ray k is ROS's ray N−1−k
    ranges = np.where(valid, r, np.where(np.isnan(r), np.nan, 0.0))[:, lamina_order]
    lo, hi = float(r[valid].min()), float(r[valid].max())
    st = np.array(stamps)
    period = float(np.median(np.diff(st))) if len(st) > 1 else 0.0
    scanner = Scanner(start_deg=90.0 - math.degrees(amin + (n - 1) * inc), end_deg=90.0 - math.degrees(amin),
                      step_deg=math.degrees(inc), range_min=lo * (1 - 1e-6), range_max=hi * (1 + 1e-6),
                      rate_hz=1.0 / period if period > 0 else 190.0)
    it = None
    if all(v is not None for v in inten):
        it = np.array([v[lamina_order] for v in inten if v is not None])
    return BagScans(ranges, st, np.array(dts), scanner, frame, tf, version, it,
                    "sensor_msgs/msg/PointCloud2", all(t is not None for t in times))


def write_scanner(path, s: Scanner) -> None:
    write_text_atomic(path, "# lamina scanner model (docs/formats.md): degrees, metres, hertz\n"
                      f"start_deg = {s.start_deg!r}\nend_deg = {s.end_deg!r}\nstep_deg = {s.step_deg!r}\n"
                      f"range_min = {s.range_min!r}\nrange_max = {s.range_max!r}\nrate_hz = {s.rate_hz!r}\n")


def read_scanner(path) -> Scanner:
    from . import _toml as tomllib

    try:
        d = tomllib.loads(Path(path).read_text())
    except tomllib.TOMLDecodeError as e:
        raise InvalidInputError(f"{path}: {e}") from None
    keys = {"start_deg", "end_deg", "step_deg", "range_min", "range_max", "rate_hz"}
    if bad := set(d) - keys:
        raise InvalidInputError(f"{path}: unknown key(s) {', '.join(sorted(bad))}")
    return Scanner(**{k: float(v) for k, v in d.items()})


def _pose_zyz(tf: Tf) -> list[float]:
    from ._lamina import matrix_to_zyz

    m = tf.matrix()
    return [*m[:3, 3].tolist(), *matrix_to_zyz(np.ascontiguousarray(m[:3, :3]))]


def _poses(b: BagScans, path, scan_topic, base_frame, laser_frame, flange_frame):
    """(laser frame, flange frame, S × 6 flange poses at each scan's middle ray, flange ← laser)."""
    laser = (laser_frame or b.frame).lstrip("/")
    if laser_frame and laser != b.frame:
        raise InvalidInputError(f"{path}: the scans on '{scan_topic}' are in frame '{b.frame}', not '{laser}'")
    flange = (flange_frame or b.tf.parent_of(laser) or "").lstrip("/")
    if not flange:
        raise InvalidInputError(f"{path}: frame '{laser}' has no parent in the bag's tf; name the flange with --flange-frame")
    n = b.ranges.shape[1]
    t_mid = b.stamps + b.time_increment * (n - 1) / 2
    flange_laser = b.tf.lookup(flange, laser, float(t_mid[0]))
    poses = np.array([_pose_zyz(b.tf.lookup(base_frame, flange, float(t))) for t in t_mid])
    return laser, flange, poses, flange_laser


def bag_log(path, scan_topic: str, base_frame: str, laser_frame: str | None = None, flange_frame: str | None = None):
    """A bag as a scan log: (ranges S × N in lamina's ray order, flange poses S × 6 at each
    scan's middle ray, stamps S, scanner, hand-eye flange ← laser) — what ``lamina live``
    replays (one pose per scan: no per-ray compensation)."""
    b = read_bag(path, scan_topic)
    _, _, poses, fl = _poses(b, path, scan_topic, base_frame, laser_frame, flange_frame)
    return b.ranges, poses, b.stamps + b.time_increment * (b.ranges.shape[1] - 1) / 2, b.scanner, HandEye(fl.matrix())


def import_bag(path, scan_topic: str, base_frame: str, laser_frame: str | None = None,
               flange_frame: str | None = None, out: str | os.PathLike = "scan.carmen") -> dict:
    """``lamina import``: writes ``out`` (.carmen: lamina-ordered ranges, the flange pose at
    each scan's middle ray), and beside it ``<stem>.hand_eye.toml`` (flange → laser from
    the bag's tf), ``<stem>.scanner.toml`` (the LaserScan's geometry) and ``<stem>.ply``
    (the cloud, every ray placed by the laser pose interpolated between its first and last
    ray). All or nothing."""
    b = read_bag(path, scan_topic)
    laser, flange, poses, flange_laser = _poses(b, path, scan_topic, base_frame, laser_frame, flange_frame)
    s, n = b.ranges.shape
    # the motion-compensated cloud by the core's per-ray path (scan::transform_rays): the
    # laser pose in the base frame at lamina's ray 0 (ROS's last ray, stamp + (N−1)·dt)
    # and at lamina's ray N−1 (ROS's first, the stamp), interpolated between them
    at_first_ray = [b.tf.lookup(base_frame, laser, float(b.stamps[i] + b.time_increment[i] * (n - 1)))
                    for i in range(s)]
    at_last_ray = [b.tf.lookup(base_frame, laser, float(b.stamps[i])) for i in range(s)]
    first = np.array([_pose_zyz(t) for t in at_first_ray], dtype=np.float64).reshape(s, 6)
    last = np.array([_pose_zyz(t) for t in at_last_ray], dtype=np.float64).reshape(s, 6)
    from . import _lamina

    cloud = Cloud._from_core(_lamina.transform_rays(np.ascontiguousarray(b.ranges), first, last,
                                                    scanner=b.scanner, hand_eye=HandEye(np.eye(4))))
    if b.intensity is not None and cloud.scan is not None and cloud.ray is not None:
        cloud.intensity = b.intensity[cloud.scan.astype(np.int64), cloud.ray.astype(np.int64)]
    out = Path(out)
    stem = out.with_suffix("")
    files = {"log": out, "hand_eye": Path(f"{stem}.hand_eye.toml"), "scanner": Path(f"{stem}.scanner.toml"),
             "cloud": Path(f"{stem}.ply")}
    into = {"log.carmen": files["log"], "he.toml": files["hand_eye"], "sc.toml": files["scanner"],
            "cloud.ply": files["cloud"]}
    with staged(out.parent, into=into) as stage:
        ScanLog(b.ranges, poses, b.stamps).write(stage / "log.carmen")
        HandEye(flange_laser.matrix()).save(stage / "he.toml")
        write_scanner(stage / "sc.toml", b.scanner)
        cloud.write(stage / "cloud.ply")
    return {"files": files, "scans": s, "rays": n, "points": len(cloud), "bag_version": b.bag_version,
            "laser_frame": laser, "flange_frame": flange, "base_frame": base_frame, "scanner": b.scanner,
            "msgtype": b.msgtype, "per_ray_time": b.per_ray_time}
