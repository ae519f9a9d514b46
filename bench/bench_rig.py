"""The real-rig path under load and under bad timing (issue 14), against the emulated rig.

1. Load: an LMS4000 at 600 Hz × 841 readings (CoLa-B) with UR RTDE at 500 Hz, the
   emulator in its own process (`lamina emulate`), lamina's clients, raw capture and the
   online assembler (clock fits on a sliding window, a pose per ray, the cloud scan by
   scan) in this one for `--minutes` (default 10). Reports telegrams dropped by lamina
   (the telegram counter's gaps against what the emulator sent), CPU of this process
   (all of it: sockets, decoding, raw capture, fits, projection) as % of one core,
   arrival → points latency (p50, p99), and the peak memory each minute.
2. Timing: the T block swept at 0.5 and 1.0 m/s with the scanner's telegrams 0.5–3.5 ms
   and 2–5 ms late and the arm's 0.5–1 ms, 100 ppm scanner drift: per point, the error
   against the ray's true hit, with the clock fit and with naive host-time stamping; at
   1 m/s also with the minimum latencies given, and with an encoder on the scanner as the
   sync channel (two passes, 10 ticks/mm along x).

Writes bench/out/rig.json. `python bench/bench_rig.py --minutes 10` (about 11 minutes).
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import numpy as np  # noqa: E402
from common import machine  # noqa: E402
from lamina.log import Trajectory  # noqa: E402
from lamina.rig.devices import RtdeClient, ScannerClient  # noqa: E402
from lamina.rig.emulate import Clocks, EmulatedRig, Faults, fast_sweep, scanner_model  # noqa: E402
from lamina.rig.online import OnlineAssembler  # noqa: E402
from lamina.rig.raw import RawWriter  # noqa: E402
from lamina.rig.urls import parse_url  # noqa: E402
from lamina.sim import load_scene, simulate  # noqa: E402


def long_path(minutes: float, out: Path) -> Path:
    """Back-and-forth sweeps over the tabletop at 0.5 m/s, one scan per 1/600 s."""
    t = fast_sweep(load_scene("builtin:tabletop"), None, speed=0.5, rate_hz=600.0)
    p, s = t.poses_mm_deg, t.segments
    poses, segs = [p[0]], []
    total, fwd = 0.0, True
    one = Trajectory(p, s).duration
    while total < minutes * 60.0:
        order = range(1, len(p)) if fwd else range(len(p) - 2, -1, -1)
        segi = range(len(s)) if fwd else range(len(s) - 1, -1, -1)
        for i, k in zip(order, segi):
            poses.append(p[i])
            segs.append(s[k])
        total += one
        fwd = not fwd
    path = out / "long.path"
    Trajectory(np.array(poses), np.array(segs)).write(path)
    return path


def load_run(minutes: float) -> dict:
    tmp = Path(tempfile.mkdtemp(prefix="lamina-bench-rig-"))
    path = long_path(minutes, tmp)
    em = subprocess.Popen([sys.executable, "-m", "lamina.cli", "emulate", "--scene", "builtin:tabletop", "--path", str(path),
                           "--lms4000", ":0", "--rtde", ":0", "--no-noise", "--start-delay", "2", "--duration",
                           str(minutes * 60 + 6)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    info = json.loads(em.stdout.readline())
    raw = RawWriter(tmp / "capture.raw", {0: info["scanner"], 1: info["arm"]})
    asm = OnlineAssembler("lms4000")
    sc = ScannerClient(parse_url(info["scanner"]), raw, asm.add_scan)
    arm = RtdeClient(parse_url(info["arm"]), raw, asm.add_sample)
    arm.start()
    sc.start()
    t0 = time.monotonic()
    cpu0 = time.process_time()
    mem = []
    end = t0 + minutes * 60 + 3
    while time.monotonic() < end:
        time.sleep(min(60.0, max(0.0, end - time.monotonic())))
        mem.append(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)
    cpu = time.process_time() - cpu0
    wall = time.monotonic() - t0
    sc.stop()
    arm.stop()
    sc.join(3)
    arm.join(3)
    raw.close()
    _, err = em.communicate(timeout=60)
    lat = np.array(asm.stats.latency_s)
    d = sc.decoder.stats
    res = {
        "minutes": minutes, "scans_decoded": d.telegrams, "telegrams_lost": d.lost, "telegrams_corrupt": d.corrupt,
        "scans_to_points": asm.stats.scans, "points": asm.stats.points, "no_arm_pose": asm.stats.dropped_no_pose,
        "process_cpu_percent_of_one_core": 100 * cpu / wall,
        "assembler_cpu_percent_of_one_core": 100 * asm.stats.cpu_s / wall,
        "decode_cpu_percent_of_one_core": 100 * d.cpu_s / wall,
        "decode_sync_cloud_cpu_percent_of_one_core": 100 * (d.cpu_s + asm.stats.cpu_s) / wall,
        "latency_ms": {"p50": float(np.percentile(lat, 50) * 1e3), "p99": float(np.percentile(lat, 99) * 1e3),
                       "max": float(lat.max() * 1e3)},
        "peak_rss_mb_each_minute": mem, "raw_mb": raw.bytes / 1e6, "emulator": err.strip().splitlines()[-1:],
        "reconnects": sc.link.reconnects + arm.link.reconnects,
        "drift_ppm_last_window": None if asm.fits[0] is None else asm.fits[0].drift * 1e6,
    }
    (tmp / "capture.raw").unlink(missing_ok=True)
    return res


def timing_case(speed: float, scan_latency: float, scan_jitter: float, arm_latency: float, arm_jitter: float,
                give_latency: bool = False, encoder: bool = False) -> dict:
    from lamina.rig.acquire import acquire, replay

    scene = load_scene("builtin:t")
    traj = fast_sweep(scene, None, speed=speed, rate_hz=600.0, passes=2 if encoder else 1)
    f = Faults(latency_s=scan_latency, jitter_s=scan_jitter, arm_latency_s=arm_latency, arm_jitter_s=arm_jitter)
    rig = EmulatedRig(scene, traj, "lms4000", faults=f, clocks=Clocks(scanner_drift=100e-6), noise=False, start_delay=0.6,
                      encoder=((1.0, 0.0, 0.0), 1e4) if encoder else None)
    rig.start()
    out = Path(tempfile.mkdtemp(prefix="lamina-bench-timing-"))
    try:
        q_s = f"?latency_ms={scan_latency * 1e3:g}" if give_latency else ("?encoder_sync=x,10" if encoder else "")
        q_a = f"?latency_ms={arm_latency * 1e3:g}" if give_latency else ""
        a, _ = acquire(f"lms4000://127.0.0.1:{rig.scanner_port}{q_s}", f"rtde://127.0.0.1:{rig.rtde_port}{q_a}", out,
                       duration=rig.duration + 0.3)
    finally:
        rig.stop()
    n = replay(out / "raw", naive=True)
    e = simulate(scene, traj, noise=False, scanner=scanner_model("lms4000"), moving_scans=True)
    truth = {(int(s), int(r)): p for s, r, p in zip(e.cloud.scan, e.cloud.ray, e.cloud.points)}

    def errs(c):
        return np.array([np.linalg.norm(p - truth[(int(s), int(r))]) for s, r, p in zip(c.scan, c.ray, c.points)
                         if (int(s), int(r)) in truth])

    out_d = {"speed_m_s": speed, "scanner_latency_ms": [scan_latency * 1e3, (scan_latency + scan_jitter) * 1e3],
             "arm_latency_ms": [arm_latency * 1e3, (arm_latency + arm_jitter) * 1e3],
             "minimum_latencies_given": give_latency, "encoder_sync": encoder}
    for name, c in (("clock_fit", a.cloud), ("naive", n.cloud)):
        d = errs(c)
        out_d[name] = {"median_mm": float(np.median(d) * 1e3), "p99_mm": float(np.percentile(d, 99) * 1e3),
                       "within_1mm": float((d < 1e-3).mean())}
    out_d["drift_ppm_fitted"] = a.summary["clock_fit"]["scanner"]["drift_ppm"]
    if encoder:
        out_d["encoder_offset_ms"] = a.summary["encoder_sync"]["offset_ms"]
    return out_d


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--skip-load", action="store_true")
    args = ap.parse_args()
    out = HERE / "out"
    old = json.loads((out / "rig.json").read_text()) if (out / "rig.json").exists() else {}
    res = {"machine": machine()}
    res["timing"] = [timing_case(0.5, 0.0005, 0.003, 0.0005, 0.0005), timing_case(1.0, 0.002, 0.003, 0.0005, 0.0005),
                     timing_case(1.0, 0.002, 0.003, 0.0005, 0.0005, give_latency=True),
                     timing_case(1.0, 0.002, 0.003, 0.0005, 0.0005, encoder=True)]
    for t in res["timing"]:
        print(f"{t['speed_m_s']} m/s, scanner {t['scanner_latency_ms']} ms, arm {t['arm_latency_ms']} ms"
              f"{' (minimum latencies given)' if t['minimum_latencies_given'] else ''}"
              f"{' (encoder sync, two passes)' if t['encoder_sync'] else ''}: "
              f"fit median {t['clock_fit']['median_mm']:.3f} p99 {t['clock_fit']['p99_mm']:.3f} mm "
              f"({100 * t['clock_fit']['within_1mm']:.2f} % ≤ 1 mm); naive median {t['naive']['median_mm']:.3f} "
              f"p99 {t['naive']['p99_mm']:.3f} mm ({100 * t['naive']['within_1mm']:.2f} % ≤ 1 mm)", flush=True)
    if not args.skip_load:
        r = res["load"] = load_run(args.minutes)
        print(f"load {args.minutes:g} min: {r['scans_decoded']} scans decoded, {r['telegrams_lost']} lost, "
              f"{r['telegrams_corrupt']} corrupt; CPU {r['process_cpu_percent_of_one_core']:.1f} % of a core "
              f"(decode {r['decode_cpu_percent_of_one_core']:.1f} % + sync and cloud {r['assembler_cpu_percent_of_one_core']:.1f} %); latency p50 {r['latency_ms']['p50']:.2f} "
              f"p99 {r['latency_ms']['p99']:.2f} ms; peak RSS per minute {r['peak_rss_mb_each_minute']} MB", flush=True)
    if args.skip_load and "load" in old:
        res["load"] = old["load"]   # keep the last load run
    out.mkdir(exist_ok=True)
    (out / "rig.json").write_text(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
