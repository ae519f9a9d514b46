"""``lamina acquire``: a real (or emulated) scanner and arm → a run folder."""

from __future__ import annotations

import signal
import threading
from pathlib import Path
from typing import Optional

import typer

from ._app import app
from ._common import JSON_HELP, PRECISION_HELP, Precision, _fail, _guard, _hand_eye, _json_result, err, out


@app.command()
@_guard
def acquire(
    scanner: Optional[str] = typer.Option(None, "--scanner", help="lms4000://HOST[:PORT][?cola=a] or lms400://HOST[:PORT] (?password=HASH&level=3&remission=0)"),
    arm: Optional[str] = typer.Option(None, "--arm", help="rtde://HOST[:PORT][?tcp=x,y,z,rx,ry,rz] | rsi://[HOST]:PORT | poses://HOST:PORT | poses+udp://[HOST]:PORT"),
    out_dir: Path = typer.Option(..., "--out", help="output directory: scan.carmen, timing.csv, cloud.ply, summary.json, raw/"),
    duration: Optional[float] = typer.Option(None, "--duration", min=0.0, help="record this many seconds from the first scan (default: with --drive until the arm has run the path, with --path its duration + 1 s, else until Ctrl-C)"),
    path: Optional[Path] = typer.Option(None, "--path", help="the .path the arm runs (sets the recording's length; docs/hardware.md)"),
    hand_eye: Optional[Path] = typer.Option(None, "--hand-eye", help="laser→flange transform (TOML)"),
    replay: Optional[Path] = typer.Option(None, "--replay", help="no devices: decode a raw capture (DIR/raw) again into --out"),
    naive: bool = typer.Option(False, "--naive", help="with --replay: stamp scans with their host receive time (no clock fit, one pose per scan), for comparison"),
    drive: bool = typer.Option(False, "--drive", help="with --path and a UR (rtde://): send the path as URScript to the robot's script port (?script_port=30002) and record it"),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
    precision: Precision = typer.Option(Precision.float, "--precision", help=PRECISION_HELP),
) -> None:
    """Record a SICK scanner and an arm: clocks fitted onto the host's, a pose per ray, then the log and the cloud in the base frame (docs/hardware.md)."""
    from ..rig.acquire import acquire as run_acquire
    from ..rig.acquire import replay as run_replay
    from ..rig.acquire import write_outputs

    he = _hand_eye(hand_eye)
    if replay is not None:
        a = run_replay(replay, he, naive=naive)
        write_outputs(a, out_dir)
    else:
        if not scanner or not arm:
            _fail("give --scanner and --arm (or --replay DIR/raw)")
        traj = None
        if path is not None:
            from ..log import Trajectory

            traj = Trajectory.read(path)
            if duration is None and not drive:
                duration = traj.duration + 1.0
        if drive and traj is None:
            _fail("--drive needs --path (the trajectory to run)")
        stop = threading.Event()
        old = signal.signal(signal.SIGINT, lambda *_: stop.set())
        last = [0.0]

        def status(rec, t):
            if err.is_terminal and t - last[0] > 1.0:
                last[0] = t
                err.print(f"  {t:6.1f} s: {len(rec.scans)} scans, {len(rec.samples)} arm samples", highlight=False)

        try:
            how = f", {duration:g} s" if duration else (", until the arm has run the path" if drive else ", until Ctrl-C")
            from ..rig.urls import parse_url

            # the URLs as parse_url prints them: a password masked
            out.print(f"acquire: {parse_url(scanner)} + {parse_url(arm)}" + how, highlight=False)
            a, _ = run_acquire(scanner, arm, out_dir, duration=duration, hand_eye=he, stop=stop, on_status=status,
                               drive=traj if drive else None)
        finally:
            signal.signal(signal.SIGINT, old)
    s = a.summary
    if as_json:
        _json_result("acquire", s)
        return
    fs, fa = s["clock_fit"]["scanner"], s["clock_fit"]["arm"]
    off = f", {s['scans_laser_off']} with the laser output off" if s.get("scans_laser_off") else ""
    out.print(f"{s['scans']} scans ({s['scans_received']} received, {s['scans_without_arm_pose']} without an arm pose{off}), "
              f"{s['points']} points, {s['arm_samples']} arm samples over {s['duration_s']:.1f} s", highlight=False)
    out.print(f"telegrams: {s.get('telegrams', 0)} decoded, {s.get('telegrams_corrupt', 0)} corrupt, {s.get('telegrams_lost', 0)} lost; "
              f"reconnects {s.get('scanner_reconnects', 0)} (scanner) {s.get('arm_reconnects', 0)} (arm)", highlight=False)
    out.print(f"clocks: scanner drift {fs['drift_ppm']:+.1f} ppm, latency median {fs['latency_above_envelope_ms']['median']:.2f} ms; "
              f"arm drift {fa['drift_ppm']:+.1f} ppm; timing uncertainty ≈ {max(fs['timing_uncertainty_ms'], fa['timing_uncertainty_ms']):.3f} ms",
              highlight=False)
    out.print(f"written to {out_dir}", highlight=False)
