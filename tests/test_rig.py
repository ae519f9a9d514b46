"""The real-rig path against the emulated rig: SICK scanners (LMS4000 over CoLa-B and
CoLa-A, LMS400), UR RTDE, KUKA RSI and pose lines, clocks, faults, the raw capture and
the CLI. The expected values come from the simulator itself (`simulate(...,
moving_scans=True)`: the same scene, path and rays), independently of the transport,
the decoders and the clock fits under test."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time

import lamina
import numpy as np
import pytest
from conftest import json_result
from lamina import _lamina
from lamina.rig.acquire import acquire, replay
from lamina.rig.devices import DeviceError
from lamina.rig.emulate import Clocks, EmulatedRig, Faults, fast_sweep, scanner_model
from lamina.rig.urls import parse_url
from lamina.sim import load_scene, simulate

# the emulated devices run in real time: these tests run on their own, not beside others
# (`make test` runs them after the parallel pass: pytest -m realtime)
pytestmark = [pytest.mark.timeout(120), pytest.mark.realtime]


def quantized(ranges, kind):
    """The simulator's ranges as the device's telegram carries them."""
    if kind == "lms4000":   # DIST1 in 1/10 mm, valid from 16
        q = np.round(ranges * 1e4)
        return np.where((q >= 16) & (q <= 65535), q * 0.1 / 1000.0, np.nan)
    q = np.round(ranges * 1e3)   # LMS400: mm, 0 = no echo
    return np.where((q >= 1) & (q <= 65535), q / 1000.0, np.nan)


def same_nan(a, b):
    return np.array_equal(np.nan_to_num(a, nan=-1.0), np.nan_to_num(b, nan=-1.0))


def run(tmp_path, scene="builtin:jug", kind="lms4000", cola="b", arm="rtde", faults=None, clocks=None, speed=0.5,
        url_extra="", duration=None, noise=False, name="run", passes=1, encoder=None):
    sc = load_scene(scene)
    rate = 600.0 if kind == "lms4000" else 190.0
    traj = fast_sweep(sc, None, speed=speed, rate_hz=rate, passes=passes)
    rsi_target = None
    if arm == "rsi":
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        s.close()
        rsi_target = ("127.0.0.1", port)
    rig = EmulatedRig(sc, traj, kind, faults=faults, clocks=clocks, noise=noise, start_delay=0.6,
                      rtde_port=0 if arm == "rtde" else None, poses_port=0 if arm == "poses" else None,
                      rsi_target=rsi_target, encoder=encoder)
    arm_url = {"rtde": f"rtde://127.0.0.1:{rig.rtde_port}", "poses": f"poses://127.0.0.1:{rig.poses_port}",
               "rsi": f"rsi://127.0.0.1:{rsi_target[1] if rsi_target else 0}"}[arm]
    query = "&".join(q for q in ((f"cola={cola}" if kind == "lms4000" else ""), url_extra) if q)
    scanner_url = f"{kind}://127.0.0.1:{rig.scanner_port}" + (f"?{query}" if query else "")
    rig.start()
    out = tmp_path / name
    try:
        a, files = acquire(scanner_url, arm_url, out, duration=duration or rig.duration + 0.2)
    finally:
        rig.stop()
    return rig, a, out, sc, traj


def expected(sc, traj, kind, noise=False):
    """The simulator's run of the same scene and path, its cloud projected per ray from
    the readings as the device's telegram carries them."""
    e = simulate(sc, traj, noise=noise, scanner=scanner_model(kind), moving_scans=True)
    q = np.ascontiguousarray(quantized(e.log.ranges, kind))
    e.cloud = lamina.Cloud._from_core(_lamina.transform_rays(q, np.ascontiguousarray(e.log.poses), e.last_poses,
                                                             scanner=scanner_model(kind)))
    return e


def corner_free(rig, traj, margin=0.006):
    """Scans whose rays are not within `margin` s of a path corner or its end (where
    500 Hz arm samples cut the corners of the rig model's piecewise-linear motion)."""
    starts = np.concatenate([[0], np.cumsum(traj.segments[:, 1])[:-1]]).astype(int)
    corners = np.concatenate([rig.stamps[starts], [rig.duration]])   # and the stop at the end
    return np.array([np.min(np.abs(corners - s)) > margin for s in rig.stamps])


def pointwise(c, e):
    """Distances between the points of two clouds with the same (scan, ray)."""
    ke = e.scan.astype(np.int64) * 100_000 + e.ray
    ka = c.scan.astype(np.int64) * 100_000 + c.ray
    order = np.argsort(ke)
    idx = np.searchsorted(ke[order], ka)
    idx = np.minimum(idx, len(ke) - 1)
    ok = ke[order][idx] == ka
    return np.linalg.norm(c.points[ok] - e.points[order][idx[ok]], axis=1), ok


def with_urls(raw_dir, dest, scanner, arm):
    """A copy of a raw capture whose header names other device URLs (options)."""
    raw = (raw_dir / "capture.raw").read_bytes()
    first, _, rest = raw.split(b"\n", 2)
    dest.write_bytes(first + b"\n" + json.dumps({"streams": {"0": scanner, "1": arm}}).encode() + b"\n" + rest)
    return dest


def test_device_urls():
    u = parse_url("lms4000://10.0.0.5?cola=a&password=1234ABCD&level=4")
    assert (u.scheme, u.host, u.port, u.option("cola")) == ("lms4000", "10.0.0.5", 2111, "a")
    assert "1234ABCD" not in str(u) and "***" in str(u)
    assert parse_url("rtde://robot").port == 30004
    r = parse_url("rsi://:49152")
    assert (r.host, r.port) == ("127.0.0.1", 49152)   # listeners bind to localhost by default
    for bad in ("lms4000:/x", "foo://x", "rsi://", "lms4000://h:99999", "lms4000://h?cola=c", "poses://h"):
        with pytest.raises(ValueError):
            parse_url(bad)


def test_acquisition_without_jitter_equals_the_simulator(tmp_path):
    rig, a, out, sc, traj = run(tmp_path, clocks=Clocks())
    e = expected(sc, traj, "lms4000")
    # the same scans, the same readings (at the telegram's 0.1 mm)
    assert a.log.ranges.shape == e.log.ranges.shape == (rig.n_scans, 841)
    assert same_nan(a.log.ranges, quantized(e.log.ranges, "lms4000"))
    assert a.summary["telegrams_lost"] == 0 and a.summary["telegrams_corrupt"] == 0
    # the clock fit sees the scanner's 100 ppm drift through its wrap-around (offset
    # 4294 s: the u32 µs clock wraps 0.2 s into the run); over a 1.7 s run the envelope's
    # ~30 µs scatter resolves the rate to tens of ppm only (bench_rig.py: 10 min runs)
    fit = a.summary["clock_fit"]["scanner"]
    assert abs(fit["drift_ppm"] - (1 / (1 + 100e-6) - 1) * 1e6) < 100
    # the whole chain with the emulator's true clocks: poses exact up to the device
    # clock's 1 µs resolution (0.25 µm at 0.5 m/s), away from the path's corners
    o = replay(out / "raw", clocks=rig.true_clocks())
    keep = corner_free(rig, traj)
    for got, want in ((o.log.poses, e.log.poses), (o.last_poses, e.last_poses)):
        err = np.linalg.norm(got[keep, :3] - want[keep, :3], axis=1)
        assert err.max() < 1e-6, err.max()
        assert np.abs(np.angle(np.exp(1j * (got[keep, 3:] - want[keep, 3:])))).max() < 1e-6
    d, ok = pointwise(o.cloud, e.cloud)
    assert ok.all() and len(d) == len(e.cloud)
    good = keep[o.cloud.scan]
    assert d[good].max() < 2e-6
    # with the fitted clocks: what the lower envelope recovers over real sockets
    err = np.linalg.norm(a.log.poses[:, :3] - e.log.poses[:, :3], axis=1)
    assert np.median(err) < 1e-4 and np.percentile(err, 99) < 5e-4, (np.median(err), np.percentile(err, 99))
    # the raw capture replays into the very same results
    r = replay(out / "raw")
    assert np.array_equal(r.cloud.points, a.cloud.points) and np.array_equal(r.log.poses, a.log.poses)
    # files: the log reads back; the cloud carries intensity
    lg = lamina.ScanLog.read(out / "scan.carmen")
    assert lg.ranges.shape == a.log.ranges.shape
    c = lamina.Cloud.read(out / "cloud.ply")
    assert c.intensity is not None and len(c) == len(a.cloud)
    s = json.loads((out / "summary.json").read_text())
    assert s["scans"] == rig.n_scans and "clock_fit" in s


def test_jitter_and_drift_need_the_clock_fit(tmp_path):
    # the scanner's big telegrams: 0.5 ms minimum latency and 3 ms jitter; the arm's
    # small packets on their own link: 0.5 ms and 0.5 ms
    f = Faults(latency_s=0.0005, jitter_s=0.003, arm_latency_s=0.0005, arm_jitter_s=0.0005)
    rig, a, out, sc, traj = run(tmp_path, scene="builtin:t", faults=f, clocks=Clocks(scanner_drift=100e-6))
    e = expected(sc, traj, "lms4000")
    d, ok = pointwise(a.cloud, e.cloud)
    assert ok.mean() > 0.999
    assert (d < 1e-3).mean() >= 0.99, np.percentile(d, 99)
    n = replay(out / "raw", naive=True)
    dn, _ = pointwise(n.cloud, e.cloud)
    # stamping with the host receive time: the scan arrives later than the arm's samples
    # (here 0.3–0.5 mm at 0.5 m/s; bench_rig.py shows the larger cases)
    assert np.median(dn) > 0.2e-3 and np.median(dn) > 5 * np.median(d), (np.median(dn), np.median(d))
    # and against the true surface
    v, t = sc.ground_truth()
    ds = _lamina.point_mesh_distance(np.ascontiguousarray(a.cloud.points), v, t)
    assert (ds < 1e-3).mean() >= 0.99


def test_known_minimum_latencies_are_taken_out(tmp_path):
    # the scanner's telegrams take at least 2 ms, the arm's samples 0.5 ms: the fit cannot
    # see the 1.5 ms difference (1.5 mm of tool travel at 1 m/s; on the points 0.6–0.7 mm,
    # as the sweep's rotation towards the object takes part of it back); given in the URLs,
    # it is taken out
    f = Faults(latency_s=0.002, arm_latency_s=0.0005)
    rig, a, out, sc, traj = run(tmp_path, faults=f, speed=1.0)
    e = expected(sc, traj, "lms4000")
    blind, _ = pointwise(a.cloud, e.cloud)
    s = a.summary
    def add(u, q):
        return u + ("&" if "?" in u else "?") + q

    fixed = with_urls(out / "raw", tmp_path / "given.raw", add(s["scanner"], "latency_ms=2"),
                      add(s["arm"], "latency_ms=0.5"))
    g = replay(fixed)
    given, _ = pointwise(g.cloud, e.cloud)
    assert g.summary["latency_given_ms"] == {"scanner": 2.0, "arm": 0.5}
    assert np.median(blind) > 0.4e-3 and np.median(given) < 0.1e-3, (np.median(blind), np.median(given))
    with pytest.raises(ValueError, match="latency_ms"):
        from lamina.rig.acquire import _latency
        _latency("rtde://h?latency_ms=abc")


def test_lms4000_output_range_is_set_and_restored(tmp_path):
    # ?range=70,110: lamina reads the device's LMPoutputRange, writes 70°…110°, and writes
    # the device's own back when it stops; the scans carry rays 181…660 of the 841
    # (55° + k·0.0833°, k = ⌈15/0.0833⌉ … ⌊55/0.0833⌋)
    rig, a, out, sc, traj = run(tmp_path, url_extra="range=70,110")
    e = expected(sc, traj, "lms4000")
    k0, k1 = 181, 660
    assert a.log.ranges.shape == (rig.n_scans, k1 - k0 + 1)
    assert same_nan(a.log.ranges, quantized(e.log.ranges, "lms4000")[:, k0:k1 + 1])
    assert abs(a.scanner.start_deg - (55 + k0 * 0.0833)) < 1e-9
    # the points are those rays' points (ray index shifted by k0)
    sub = lamina.Cloud(points=e.cloud.points, scan=e.cloud.scan, ray=e.cloud.ray.astype(np.int64) - k0)
    d, ok = pointwise(a.cloud, sub)
    assert ok.all() and np.median(d) < 1e-4, np.median(d)
    assert rig._range == (0, 840), rig._range          # restored on the way out
    # a range the device cannot do is its refusal, said plainly
    rig2 = EmulatedRig(sc, traj, "lms4000", start_delay=0.3).start()
    try:
        with pytest.raises(DeviceError, match="LMPoutputRange.*SOPAS error 4"):
            acquire(f"lms4000://127.0.0.1:{rig2.scanner_port}?range=50,110", f"rtde://127.0.0.1:{rig2.rtde_port}",
                    tmp_path / "bad", duration=1.0)
    finally:
        rig2.stop()
    # no results from a refused run (its raw capture, the login exchange, stays for a look)
    assert not any((tmp_path / "bad" / f).exists() for f in ("scan.carmen", "cloud.ply", "summary.json"))


def test_the_scanner_streams_through_laser_off_moves_and_the_output_gates_it(tmp_path):
    # two passes with a laser-off move between them: the emulated scanner streams all the
    # time, as a real one; the controller's digital output 0 follows the path's laser flag
    # and ?laser=do0 keeps the scans it was on for — the simulator's scans of the path
    sc = load_scene("builtin:jug")
    traj = fast_sweep(sc, None, passes=2, keep_laser=True)
    assert (traj.segments[:, 0] == 0).sum() == 1
    rig = EmulatedRig(sc, traj, "lms4000", noise=False, start_delay=0.6).start()
    try:
        a, _ = acquire(f"lms4000://127.0.0.1:{rig.scanner_port}", f"rtde://127.0.0.1:{rig.rtde_port}?laser=do0",
                       tmp_path / "gated", duration=rig.duration + 0.3)
    finally:
        rig.stop()
    e = expected(sc, traj, "lms4000")
    off = sum(not rig.laser_on(float(t)) for t in rig.stamps)
    assert off > 100 and rig.n_scans == len(e.log.ranges) + off      # it scanned through the move
    assert abs(a.summary["scans_laser_off"] - off) <= 2, (a.summary["scans_laser_off"], off)
    assert a.summary["scans_without_arm_pose"] <= 2     # counted apart from the laser-off ones
    want = {r.tobytes() for r in np.nan_to_num(quantized(e.log.ranges, "lms4000"), nan=-1.0)}
    got = [r.tobytes() in want for r in np.nan_to_num(a.log.ranges, nan=-1.0)]
    # the switch is seen between two 2 ms arm samples: a scan at either end may go either way
    assert len(got) - sum(got) <= 2 and sum(got) >= len(want) - 2, (len(got), sum(got), len(want))
    with pytest.raises(ValueError, match="laser=do0"):
        parse_url("rtde://h?laser=dx")
    with pytest.raises(ValueError, match="rtde"):
        parse_url("poses://h:1?laser=do0")


def test_an_encoder_on_the_scanner_is_the_sync_channel(tmp_path):
    # the case the clock fits cannot see (scanner telegrams ≥ 2 ms late, arm packets
    # ≥ 0.5 ms, nobody says so): an encoder wired to the scanner counts the flange's
    # travel along x (10 ticks/mm), latched in the scanner's own time; matching it to the
    # arm's travel finds the 1.5 ms. Two passes: the move back between them reverses x.
    f = Faults(latency_s=0.002, arm_latency_s=0.0005)
    rig, a, out, sc, traj = run(tmp_path, faults=f, speed=1.0, passes=2, encoder=((1.0, 0.0, 0.0), 1e4),
                                url_extra="encoder_sync=x,10")
    e = expected(sc, traj, "lms4000")
    d, ok = pointwise(a.cloud, e.cloud)
    sync = a.summary["encoder_sync"]
    assert sync["used"] and abs(sync["offset_ms"] + 1.5) < 0.1, sync
    s = a.summary
    blind = replay(with_urls(out / "raw", tmp_path / "blind.raw", s["scanner"].replace("&encoder_sync=x,10", ""),
                             s["arm"]))
    db, _ = pointwise(blind.cloud, e.cloud)
    assert ok.mean() > 0.999 and np.median(d) < 0.1e-3 and np.median(db) > 0.4e-3, (np.median(d), np.median(db))
    # one straight pass at constant speed (the recording starts and ends with the motion):
    # the travel cannot tell a time offset from the encoder's unknown zero — said, not guessed
    rig, a, out, sc, traj = run(tmp_path, faults=f, speed=1.0, encoder=((1.0, 0.0, 0.0), 1e4),
                                url_extra="encoder_sync=x,10", name="straight")
    assert not a.summary["encoder_sync"]["used"] and "identifiable" in a.summary["encoder_sync"]["why"]
    for bad in ("lms4000://h?encoder_sync=w,10", "lms4000://h?encoder_sync=x,0", "lms400://h?encoder_sync=x,10"):
        with pytest.raises(ValueError, match="encoder_sync"):
            parse_url(bad)


def test_lamina_drives_a_ur_over_its_script_port(tmp_path):
    sc = load_scene("builtin:jug")
    traj = fast_sweep(sc, None, speed=0.5, rate_hz=600.0)
    with EmulatedRig(sc, traj, "lms4000", noise=False, urscript_port=0) as rig:
        arm = f"rtde://127.0.0.1:{rig.rtde_port}?script_port={rig.urscript_port}"
        # the arm waits for the program: nothing is scanned before lamina sends it
        time.sleep(0.5)
        assert rig.stats.scans_sent == 0 and rig.stats.scans_unsent == 0
        a, _ = acquire(f"lms4000://127.0.0.1:{rig.scanner_port}", arm, tmp_path / "d", drive=traj)
        assert rig.program_errors == [] and rig.program.count("movel(") == len(traj.segments)
    assert a.summary["scans"] == rig.n_scans
    d, ok = pointwise(a.cloud, expected(sc, traj, "lms4000").cloud)
    assert ok.all() and np.median(d) < 2e-4
    # another path is refused by the emulated controller (and lamina then times out, it never hangs)
    other = fast_sweep(sc, None, speed=0.25, rate_hz=600.0)
    with EmulatedRig(sc, traj, "lms4000", noise=False, urscript_port=0) as rig:
        arm = f"rtde://127.0.0.1:{rig.rtde_port}?script_port={rig.urscript_port}"
        with pytest.raises(TimeoutError, match="no scan within"):
            acquire(f"lms4000://127.0.0.1:{rig.scanner_port}", arm, tmp_path / "e", drive=other, connect_timeout=2.0)
        assert rig.program_errors and "speeds" in rig.program_errors[0]
    with pytest.raises(ValueError, match="UR"):
        acquire("lms4000://127.0.0.1:1", "poses://127.0.0.1:2", tmp_path / "f", drive=traj)


def test_a_disconnect_is_a_reported_gap_without_duplicates(tmp_path):
    f = Faults(disconnect_at=0.5, disconnect_for=0.4)
    rig, a, out, sc, traj = run(tmp_path, faults=f)
    s = a.summary
    assert s["scanner_reconnects"] >= 1 and len(s["scanner_gaps_s"]) >= 1
    lost_at, back_at = s["scanner_gaps_s"][0]
    assert 0.3 <= back_at - lost_at < 3.0
    # scans after the gap came in; none twice, none out of order
    t = a.t_first
    assert np.all(np.diff(t) > 0)
    assert s["scans"] < rig.n_scans and s["scans"] > rig.n_scans / 3
    # the scans missed during the outage are counted by the telegram counter
    assert s["telegrams_lost"] == rig.stats.scans_unsent >= 1
    e = expected(sc, traj, "lms4000")
    d, ok = pointwise(a.cloud, e.cloud)
    assert ok.all() and np.median(d) < 2e-4


def test_corrupt_and_dropped_telegrams_are_counted(tmp_path):
    f = Faults(corrupt=0.03, drop=0.03, seed=7)
    rig, a, out, sc, traj = run(tmp_path, faults=f)
    s = a.summary
    assert rig.stats.scans_corrupted >= 3 and rig.stats.scans_dropped >= 3
    assert s["telegrams_corrupt"] == rig.stats.scans_corrupted
    assert s["telegrams_lost"] == rig.stats.scans_corrupted + rig.stats.scans_dropped
    assert s["scans_received"] == rig.stats.scans_sent - rig.stats.scans_corrupted


@pytest.mark.parametrize("kind,cola", [("lms4000", "a"), ("lms400", "b")])
def test_other_dialects_and_the_lms400(tmp_path, kind, cola):
    rig, a, out, sc, traj = run(tmp_path, kind=kind, cola=cola)
    e = expected(sc, traj, kind)
    assert same_nan(a.log.ranges, quantized(e.log.ranges, kind))
    d, ok = pointwise(a.cloud, e.cloud)
    assert ok.all() and np.median(d) < 2e-4


@pytest.mark.parametrize("arm", ["rsi", "poses"])
def test_kuka_rsi_and_pose_lines(tmp_path, arm):
    rig, a, out, sc, traj = run(tmp_path, arm=arm)
    e = expected(sc, traj, "lms4000")
    d, ok = pointwise(a.cloud, e.cloud)
    # RSI poses are 0.1 mm / 1e-4° in the XML; pose lines are full precision
    assert ok.mean() > 0.99 and np.median(d) < 5e-4, np.median(d)
    if arm == "rsi":   # every packet lamina saw was answered with its IPOC, nearly all within the 4 ms cycle
        st = rig.stats
        assert st.rsi_answered >= 0.95 * (st.rsi_sent - 250 * 1.2) > 0
        assert st.rsi_late <= 0.02 * st.rsi_answered


def test_device_refusals_and_silence(tmp_path):
    with pytest.raises(DeviceError, match="login refused"):
        run(tmp_path, url_extra="password=00000000", duration=1.0, name="pw")
    with pytest.raises(DeviceError, match="SOPAS error 1, wrong user level"):
        run(tmp_path, faults=Faults(error="level"), duration=1.0, name="lvl")
    # a device that accepts the connection and never answers: a timeout, not a hang
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(4)
    port = srv.getsockname()[1]
    t = time.monotonic()
    with pytest.raises(TimeoutError, match="no connection"):
        acquire(f"lms4000://127.0.0.1:{port}", f"lms4000://127.0.0.1:{port}".replace("lms4000", "poses"),
                tmp_path / "silent", duration=1.0, connect_timeout=4.0)
    assert time.monotonic() - t < 15
    srv.close()


def test_raw_capture_survives_a_cut(tmp_path):
    rig, a, out, sc, traj = run(tmp_path, duration=1.0)
    raw = out / "raw" / "capture.raw"
    data = raw.read_bytes()
    cut = tmp_path / "cut.raw"
    cut.write_bytes(data[: int(len(data) * 0.7) + 3])   # mid-record
    r = replay(cut)
    assert 0 < r.summary["scans"] < a.summary["scans"]
    k = r.summary["scans"]
    assert np.array_equal(r.log.ranges, a.log.ranges[:k], equal_nan=True)
    with pytest.raises(ValueError, match="not a lamina raw capture"):
        replay(out / "scan.carmen")


def test_pg70_over_the_protocol_on_a_pty():
    from lamina.rig.gripper import PG70

    sc = load_scene("builtin:jug")
    rig = EmulatedRig(sc, fast_sweep(sc, None), "lms4000", pg70=True, rtde_port=None).start()
    try:
        with PG70.open(parse_url(f"pg70://{rig.pg70_path}")) as g:
            g.reference()
            g.move_to(30.0)
            t = time.monotonic()
            while time.monotonic() - t < 3:
                s = g.state()
                if abs(s["position_mm"] - 30.0) < 1e-3:
                    break
                time.sleep(0.05)
            assert abs(s["position_mm"] - 30.0) < 1e-3
            assert (time.monotonic() - t) > 30.0 / 83.0 * 0.8   # ≤ 83 mm/s
            with pytest.raises(ValueError):
                g.move_to(80.0)
        # the command line: `lamina gripper … --json` prints the state, as its schema says
        r = subprocess.run([sys.executable, "-m", "lamina.cli", "gripper", f"pg70://{rig.pg70_path}", "--json"],
                           capture_output=True, text=True, timeout=60)
        st = json_result(r, "gripper")["state"]
        assert abs(st["position_mm"] - 30.0) < 1e-3
    finally:
        rig.stop()


def test_pick_gripper_column_played_to_the_pg70():
    from lamina.rig.gripper import PG70, play_gripper

    sc = load_scene("builtin:jug")
    rig = EmulatedRig(sc, fast_sweep(sc, None), "lms4000", pg70=True, rtde_port=None).start()
    # a pick's gripper column: open 60 mm, close on a 40 mm object, open again
    rows = [[t, 0, 0, 0, 0, 0, 0, w, 1] for t, w in [(0.0, 0.06), (0.05, 0.06), (0.1, 0.04), (0.15, 0.0401), (0.3, 0.065)]]
    try:
        with PG70.open(parse_url(f"pg70://{rig.pg70_path}")) as g:
            sent = play_gripper(rows, g, speed=1.0)
            assert [mm for _, mm in sent] == [60.0, 40.0, 65.0]   # the 0.1 mm change is not sent
            t = time.monotonic()
            while abs(g.state()["position_mm"] - 65.0) > 1e-3 and time.monotonic() - t < 2.0:
                time.sleep(0.05)
            assert abs(g.state()["position_mm"] - 65.0) < 1e-3
    finally:
        rig.stop()


def test_path_export_programs(tmp_path):
    from lamina.rig.programs import export_program

    traj = fast_sweep(load_scene("builtin:jug"), None)
    ur = export_program(traj, "ur")
    assert ur.count("movel(") == len(traj.segments)
    p = traj.poses_mm_deg
    first = [float(v) for v in ur.split("movel(p[")[1].split("]")[0].split(",")]
    z = _lamina.ur_pose_zyz(np.asarray([first]))[0]
    want = np.concatenate([p[1, :3] / 1000, np.radians(p[1, 3:])])
    assert np.allclose(z[:3], want[:3], atol=1e-6)
    assert np.allclose(_lamina.zyz_to_matrix(*z[3:]), _lamina.zyz_to_matrix(*want[3:]), atol=1e-5)
    pdl = export_program(traj, "comau")
    assert pdl.count("MOVE LINEAR TO") == len(traj.segments) and f"{p[0, 0]:.3f}" in pdl
    krl = export_program(traj, "kuka")
    assert krl.count("LIN {") == len(traj.segments)


def test_cli_emulate_then_acquire(tmp_path):
    env = dict(os.environ)
    em = subprocess.Popen([sys.executable, "-m", "lamina.cli", "emulate", "--scene", "builtin:jug", "--lms4000", ":0",
                           "--rtde", ":0", "--no-noise", "--speed", "1.0", "--start-delay", "1.0", "--duration", "8"],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        info = json.loads(em.stdout.readline())
        r = subprocess.run([sys.executable, "-m", "lamina.cli", "acquire", "--scanner", info["scanner"] + "?password=F4724744",
                            "--arm", info["arm"], "--duration", "1.5", "--out", str(tmp_path / "a"), "--json"],
                           capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, r.stderr
        # the password (its SOPAS hash, as text or as CoLa-B's u32) reaches neither the
        # console nor a file: not even the raw capture, which records the login as sent only
        assert "F4724744" not in r.stdout + r.stderr and "f4724744" not in (r.stdout + r.stderr).lower()
        assert not [f for f in (tmp_path / "a").rglob("*")
                    if f.is_file() and (b"F4724744" in f.read_bytes().upper() or b"\xf4\x72\x47\x44" in f.read_bytes())]
        s = json.loads((tmp_path / "a" / "summary.json").read_text())
        assert s["scans"] > 100 and s["points"] > 1000
        printed = json_result(r, "acquire")  # --json: summary.json, validated against its schema
        assert printed == {"command": "acquire", **json.loads(json.dumps(s, allow_nan=False))}
        r2 = subprocess.run([sys.executable, "-m", "lamina.cli", "acquire", "--replay", str(tmp_path / "a" / "raw"),
                             "--out", str(tmp_path / "b")], capture_output=True, text=True, timeout=60)
        assert r2.returncode == 0, r2.stderr
        assert json.loads((tmp_path / "b" / "summary.json").read_text())["scans"] == s["scans"]
    finally:
        em.terminate()
        em.wait(timeout=10)
    # an emulated UR that runs whatever it is sent: `lamina acquire --drive` twice, the second
    # path from where the first left the arm
    em = subprocess.Popen([sys.executable, "-m", "lamina.cli", "emulate", "--scene", "builtin:jug", "--lms400", ":0",
                           "--rtde", ":0", "--urscript", ":0", "--follow", "--no-noise", "--duration", "30"],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        info = json.loads(em.stdout.readline())
        assert info["follow"] is True and info["scans"] == 0
        traj = fast_sweep(load_scene("builtin:jug"), None, speed=0.5, rate_hz=190.0)
        traj.write(tmp_path / "a.path")
        up = np.asarray(traj.poses_mm_deg)[::-1].copy()
        up[:, 2] += 30.0
        lamina.Trajectory(up, np.asarray(traj.segments)[::-1].copy()).write(tmp_path / "b.path")
        arm = f"{info['arm']}?script_port={info['urscript_port']}"
        for name in ("a", "b"):
            r = subprocess.run([sys.executable, "-m", "lamina.cli", "acquire", "--scanner", info["scanner"], "--arm", arm,
                                "--path", str(tmp_path / f"{name}.path"), "--drive", "--out", str(tmp_path / f"d{name}")],
                               capture_output=True, text=True, timeout=60)
            assert r.returncode == 0, r.stderr
            s = json.loads((tmp_path / f"d{name}" / "summary.json").read_text())
            # the path's 1.5 s at 190 Hz, the stands before and after (b: and the joint
            # move up to its start), no telegram lost; the scans reach both ends of the path
            assert 285 <= s["scans"] <= 700 and s["telegrams_lost"] == 0, s["scans"]
            at = np.asarray(lamina.ScanLog.read(tmp_path / f"d{name}" / "scan.carmen").poses)[:, :3] * 1e3
            p = np.asarray(lamina.Trajectory.read(tmp_path / f"{name}.path").poses_mm_deg)
            assert max(np.linalg.norm(at - e, axis=1).min() for e in p[[0, -1], :3]) < 3.0
    finally:
        em.terminate()
        em.wait(timeout=10)
    bad = subprocess.run([sys.executable, "-m", "lamina.cli", "acquire", "--scanner", "foo://x", "--arm", "rtde://x",
                          "--out", str(tmp_path / "c")], capture_output=True, text=True, timeout=30)
    assert bad.returncode == 1 and "unknown device 'foo'" in bad.stderr
    assert not (tmp_path / "c" / "summary.json").exists()


def test_live_mode_from_the_emulated_rig():
    from lamina.live import open_source, run_live

    sc = load_scene("builtin:jug")
    traj = fast_sweep(sc, None, speed=0.5, rate_hz=600.0)
    with EmulatedRig(sc, traj, "lms4000", noise=False, start_delay=0.6, faults=Faults(jitter_s=0.002)) as rig:
        src = open_source(f"lms4000://127.0.0.1:{rig.scanner_port}", arm=f"rtde://127.0.0.1:{rig.rtde_port}",
                          duration=rig.duration + 0.5)
        assert src.scanner.rays == 841
        r = run_live(src, paced=False)
    assert r.scans >= 0.97 * rig.n_scans
    c = r.session.cloud()
    v, t = sc.ground_truth()
    d = _lamina.point_mesh_distance(np.ascontiguousarray(c.points), v, t)
    assert (d < 1e-3).mean() >= 0.99
    assert len(r.final.faces) > 1000   # the live mesh of the moving scans


def test_urscript_programs_as_the_emulated_ur_reads_them():
    from lamina.rig.emulate import urscript_moves
    from lamina.rig.programs import export_program

    sc = load_scene("builtin:jug")
    traj = fast_sweep(sc, None, speed=0.5, rate_hz=190.0, passes=2, keep_laser=True)
    moves = urscript_moves(export_program(traj, "ur"))
    p = np.asarray(traj.poses_mm_deg)
    seg = np.asarray(traj.segments)
    # a movej to the first pose, then one movel per segment at its speed, the laser output
    # as the segment's flag; the poses to the program's 6 decimals (1 µm, 1 µrad)
    assert [m[0] for m in moves] == ["movej"] + ["movel"] * len(seg) + ["end"]
    got = np.array([np.concatenate([m[1][:3] * 1e3, np.degrees(m[1][3:])]) for m in moves[:-1]])
    assert np.abs(got[:, :3] - p[:, :3]).max() < 2e-3
    def rot(r):
        return np.asarray(_lamina.zyz_to_matrix(*np.radians(r)))

    assert max(np.abs(rot(x) - rot(y)).max() for x, y in zip(got[:, 3:], p[:, 3:])) < 1e-5
    assert np.allclose([m[2] for m in moves[1:-1]], seg[:, 2] / 100.0 * 2.0, atol=1e-4)
    assert [m[3] for m in moves[1:-1]] == list(seg[:, 0] > 0) and not moves[0][3]
    # written by hand, as UR's script manual has it: no def, defaults, t=0 and r=0, comments
    hand = """# two moves
set_standard_digital_out(0, True)
textmsg("start")
movel(p[0.5, 0.2, 0.6, 0, 3.14159, 0], a=1.2, v=0.25, t=0, r=0)
set_standard_digital_out(3, True)   # another output: not the laser's
movel(p[0.5, -0.2, 0.6, 0, 3.14159, 0])
set_standard_digital_out(0, False)
"""
    m = urscript_moves(hand)
    assert [x[0] for x in m] == ["movel", "movel", "end"]
    assert [x[2] for x in m[:2]] == [0.25, 0.25] and [x[3] for x in m] == [True, True, False]
    assert np.allclose(m[1][1][:3], [0.5, -0.2, 0.6])
    # a rotation vector (0, π, 0) is a half turn about y: ZYZ β = π
    assert abs(abs(m[0][1][4]) - 3.14159) < 1e-6
    # the examples UR's Script Manual prints (Module motion, movel and movej): "movel(pose,
    # a=1.2, v=0.25, t=0, r=0)" with "pose = p[0.2,0.3,0.5,0,0,3.14] → position in base frame
    # of x = 200 mm, y = 300 mm, z = 500 mm, rx = 0, ry = 0, rz = 180 deg"
    (kind, pose, v, _on), _end = urscript_moves("movel(p[0.2,0.3,0.5,0,0,3.14], a=1.2, v=0.25, t=0, r=0)")
    assert kind == "movel" and v == 0.25 and np.allclose(pose[:3], [0.2, 0.3, 0.5])
    c, s_ = np.cos(3.14), np.sin(3.14)   # a rotation of 3.14 rad about z
    assert np.allclose(_lamina.zyz_to_matrix(*pose[3:]), [[c, -s_, 0], [s_, c, 0], [0, 0, 1]], atol=1e-9)
    # … and "movej([0,1.57,-1.57,3.14,-1.57,1.57], a=1.4, v=1.05, t=0, r=0)", a joint-space
    # target the emulator does not run
    with pytest.raises(lamina.InvalidInputError, match="line 1"):
        urscript_moves("movej([0,1.57,-1.57,3.14,-1.57,1.57], a=1.4, v=1.05, t=0, r=0)")
    # what it cannot run is refused, naming the line
    for bad, where in (("movel(p[0.5, 0.2, 0.6, 0, 0, 0], a=1.2, v=0.25, r=0.05)", "line 1"),
                       ("set_standard_digital_out(0, True)\nmovec(p[0,0,0,0,0,0], p[1,0,0,0,0,0])", "line 2"),
                       ("movej([0, -1.57, 1.57, 0, 0, 0])", "line 1"),
                       ("movel(p[0.5, 0.2, 0.6, 0, 0], v=0.1)", "line 1"),
                       ("while True:\n  movel(p[0.5, 0.2, 0.6, 0, 0, 0])\nend", "line 1"),
                       ("textmsg(1)", "no movel")):
        with pytest.raises(lamina.InvalidInputError, match=where):
            urscript_moves(bad)


def _send_program(port: int, text: str) -> None:
    with socket.create_connection(("127.0.0.1", port), timeout=3.0) as s:
        s.sendall(text.encode())


def test_the_emulated_ur_runs_every_program_it_is_sent_from_where_it_stands(tmp_path):
    # one emulator, several programs (a UR with a TCP configured: targets and reported
    # poses are the TCP's): each motion starts where the last ended, the scans follow the
    # arm, and a program sent during a motion replaces it there
    from lamina.log import Trajectory
    from lamina.rig.acquire import _flange_to_tcp
    from lamina.rig.programs import export_program

    sc = load_scene("builtin:jug")
    a = fast_sweep(sc, None, speed=0.5, rate_hz=190.0)
    pa = np.asarray(a.poses_mm_deg)
    pb = pa[::-1].copy()
    pb[:, 2] += 40.0                      # back again, 4 cm higher
    b = Trajectory(pb, np.asarray(a.segments)[::-1].copy())
    tcp = (0.0, 0.0, 0.1, 0.0, 0.0, 0.0)
    with EmulatedRig(sc, a, "lms400", noise=False, urscript_port=0, follow=True, rtde_tcp=tcp) as rig:
        arm = f"rtde://127.0.0.1:{rig.rtde_port}?script_port={rig.urscript_port}&tcp=0,0,0.1,0,0,0"
        scanner = f"lms400://127.0.0.1:{rig.scanner_port}"
        time.sleep(0.3)
        assert rig.stats.scans_unsent > 30   # standing, the scanner streams (to no one yet)
        where = pa[0]
        v, f = sc.ground_truth()
        for k, path in enumerate((a, b)):
            got, _ = acquire(scanner, arm, tmp_path / f"s{k}", drive=path, connect_timeout=5.0)
            assert rig.program_errors == [] and rig.motions == k + 1
            t = np.asarray(rig.trajectory.poses_mm_deg)
            # the motion: from where the arm stood, a joint move to the path's start, the path
            assert np.abs(t[0, :3] - where[:3]).max() < 0.01
            p = np.asarray(path.poses_mm_deg)
            assert np.abs(t[1:, :3] - p[:, :3]).max() < 0.01
            # the recording: every telegram, the stand before and after, the whole path
            # between; every reading on the scene's surface (its rays posed from the arm's
            # reports through the TCP both ways)
            assert got.summary["telegrams_lost"] == 0 and got.summary["scans"] > rig.n_scans
            at = np.asarray(got.log.poses)[:, :3] * 1e3
            for end in (p[0, :3], p[-1, :3], where[:3]):
                assert np.linalg.norm(at - end, axis=1).min() < 3.0
            d = _lamina.point_mesh_distance(np.ascontiguousarray(got.cloud.points), v, f)
            # (no noise; the LMS400 sends whole mm: ±0.5 mm along the ray, 0.25 mm median;
            # the arm's 500 Hz samples cut the path's corners, as corner_free says)
            assert (d < 1e-3).mean() > 0.99 and np.median(d) < 0.35e-3, (np.median(d), (d < 1e-3).mean())
            where = p[-1]
        assert np.ptp(t[:2, 2]) > 30.0     # b's joint move went up 4 cm
        # a program during a motion: the new one starts where the arm is then (the
        # targets the TCP's, as lamina sends them to this robot)
        _send_program(rig.urscript_port, export_program(_flange_to_tcp(a, list(tcp)), "ur"))
        time.sleep(0.5 + 0.1)
        _send_program(rig.urscript_port, export_program(_flange_to_tcp(b, list(tcp)), "ur"))
        deadline = time.monotonic() + 5.0
        while rig.motions < 4 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert rig.motions == 4 and rig.program_errors == []
        start = np.asarray(rig.trajectory.poses_mm_deg)[0]
        lo, hi = pa[:, :3].min(axis=0) - 0.01, pa[:, :3].max(axis=0) + 0.01
        assert np.all(start[:3] >= lo) and np.all(start[:3] <= hi)       # on a's path …
        assert min(np.linalg.norm(start[:3] - pa[[0, -1], :3], axis=1)) > 20.0   # … between its ends
