"""The rig commands of the ``lamina`` command line: ``acquire``, ``emulate``,
``path export`` and ``gripper`` (``register(app)`` adds them to ``lamina.cli.app``)."""

from __future__ import annotations

import json
import signal
import threading
import time
from pathlib import Path
from typing import Optional

import typer

from ._cliutil import _fail, _guard, _hand_eye, err, out


def _addr(text: str, what: str) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    if not sep or not port.isdigit():
        _fail(f"{what} must be [HOST]:PORT, got '{text}'")
    return host or "127.0.0.1", int(port)


def acquire(
    scanner: Optional[str] = typer.Option(None, "--scanner", help="lms4000://HOST[:PORT][?cola=a] or lms400://HOST[:PORT] (?password=HASH&level=3&remission=0)"),
    arm: Optional[str] = typer.Option(None, "--arm", help="rtde://HOST[:PORT][?tcp=x,y,z,rx,ry,rz] | rsi://[HOST]:PORT | poses://HOST:PORT | poses+udp://[HOST]:PORT"),
    out_dir: Path = typer.Option(..., "--out", help="output directory: scan.carmen, timing.csv, cloud.ply, summary.json, raw/"),
    duration: Optional[float] = typer.Option(None, "--duration", min=0.0, help="record this many seconds from the first scan (default: the --path's duration + 1 s, else until Ctrl-C)"),
    path: Optional[Path] = typer.Option(None, "--path", help="the .path the arm runs (sets the recording's length; docs/hardware.md)"),
    hand_eye: Optional[Path] = typer.Option(None, "--hand-eye", help="laser→flange transform (TOML)"),
    replay: Optional[Path] = typer.Option(None, "--replay", help="no devices: decode a raw capture (DIR/raw) again into --out"),
    naive: bool = typer.Option(False, "--naive", help="with --replay: stamp scans with their host receive time (no clock fit, one pose per scan), for comparison"),
    drive: bool = typer.Option(False, "--drive", help="with --path and a UR (rtde://): send the path as URScript to the robot's script port (?script_port=30002) and record it"),
    as_json: bool = typer.Option(False, "--json", help="print summary.json instead of the table"),
) -> None:
    """Record a SICK scanner and an arm: clocks fitted onto the host's, a pose per ray, then the log and the cloud in the base frame (docs/hardware.md)."""
    from .rig.acquire import acquire as run_acquire
    from .rig.acquire import replay as run_replay
    from .rig.acquire import write_outputs

    he = _hand_eye(hand_eye)
    if replay is not None:
        a = run_replay(replay, he, naive=naive)
        write_outputs(a, out_dir)
    else:
        if not scanner or not arm:
            _fail("give --scanner and --arm (or --replay DIR/raw)")
        traj = None
        if path is not None:
            from .log import Trajectory

            traj = Trajectory.read(path)
            if duration is None:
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
            out.print(f"acquire: {scanner} + {arm}" + (f", {duration:g} s" if duration else ", until Ctrl-C"), highlight=False)
            a, _ = run_acquire(scanner, arm, out_dir, duration=duration, hand_eye=he, stop=stop, on_status=status,
                               drive=traj if drive else None)
        finally:
            signal.signal(signal.SIGINT, old)
    s = a.summary
    if as_json:
        out.print_json(json.dumps(s, default=float))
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


def emulate(
    scene: str = typer.Option("builtin:tabletop", "--scene", help="builtin:NAME or scene.toml"),
    path: Optional[Path] = typer.Option(None, "--path", help="the .path the emulated arm runs (default: the scene's sweep at --speed)"),
    speed: float = typer.Option(0.5, "--speed", min=0.001, help="without --path: tool speed of the sweep (m/s)"),
    passes: int = typer.Option(1, "--passes", min=1, max=20, help="without --path: passes of the sweep (laser off on the moves between them)"),
    lms4000: Optional[str] = typer.Option(None, "--lms4000", help="serve an LMS4000 on [HOST]:PORT (port 0: any free one)"),
    lms400: Optional[str] = typer.Option(None, "--lms400", help="serve an LMS400 on [HOST]:PORT"),
    rtde: Optional[str] = typer.Option(None, "--rtde", help="serve UR RTDE on [HOST]:PORT"),
    rsi: Optional[str] = typer.Option(None, "--rsi", help="send KUKA RSI <Rob> packets to HOST:PORT (lamina acquire --arm rsi://:PORT listens there)"),
    poses: Optional[str] = typer.Option(None, "--poses", help="serve pose lines on [HOST]:PORT"),
    pg70: bool = typer.Option(False, "--pg70", help="a PG 70 gripper on a pseudo-terminal (its path is printed)"),
    noise: bool = typer.Option(True, "--noise/--no-noise", help="the scanner's noise model"),
    seed: int = typer.Option(0, "--seed"),
    jitter_ms: float = typer.Option(0.0, "--jitter-ms", min=0.0, help="transport jitter: each telegram/packet delayed by up to this much more"),
    latency_ms: float = typer.Option(0.0, "--latency-ms", min=0.0, help="minimum transport latency"),
    drop: float = typer.Option(0.0, "--drop", min=0.0, max=1.0, help="probability a scan telegram is dropped"),
    corrupt: float = typer.Option(0.0, "--corrupt", min=0.0, max=1.0, help="probability a scan telegram is corrupted"),
    disconnect_at: Optional[float] = typer.Option(None, "--disconnect-at", help="cut the scanner's client this many s after the motion starts"),
    error: Optional[str] = typer.Option(None, "--error", help="device error: password (refuse logins) | level (configuration needs the service level)"),
    start_delay: float = typer.Option(2.0, "--start-delay", min=0.0, help="s before the arm starts moving"),
    urscript: Optional[str] = typer.Option(None, "--urscript", help="listen for a URScript program on [HOST]:PORT (UR's script port): the arm then waits for it and moves when it is the path"),
    duration: Optional[float] = typer.Option(None, "--duration", help="exit after this many s (default: until the path has run + 2 s; 0: until Ctrl-C)"),
    laser_do: int = typer.Option(0, "--laser-do", min=0, max=17, help="the controller's digital output that follows the path's laser flag (RTDE actual_digital_output_bits)"),
    encoder: Optional[str] = typer.Option(None, "--encoder", help="an encoder on the scanner counting the flange's travel: AXIS,TICKS_PER_MM (AXIS x|y|z or three numbers), e.g. x,10"),
) -> None:
    """Serve the simulator over the devices' own protocols in real time: a SICK scanner, a UR/KUKA arm or pose lines, a PG 70 (binds to 127.0.0.1 unless a host is given)."""
    from .rig.emulate import EmulatedRig, Faults, fast_sweep
    from .sim import load_scene

    if bool(lms4000) == bool(lms400):
        _fail("give one scanner: --lms4000 [HOST]:PORT or --lms400 [HOST]:PORT")
    if error not in (None, "password", "level"):
        _fail("--error must be password or level")
    sc = load_scene(scene)
    kind = "lms4000" if lms4000 else "lms400"
    host, port = _addr(lms4000 or lms400, f"--{kind}")
    if path is not None:
        from .log import Trajectory

        traj = Trajectory.read(path)
    else:
        traj = fast_sweep(sc, None, speed=speed, rate_hz=600.0 if kind == "lms4000" else 190.0, passes=passes,
                          keep_laser=True)
    f = Faults(latency_s=latency_ms / 1e3, jitter_s=jitter_ms / 1e3, drop=drop, corrupt=corrupt,
               disconnect_at=disconnect_at, error=error)
    def _encoder(text):
        from .rig.urls import parse_encoder_sync
        try:
            return parse_encoder_sync(text)
        except ValueError as e:
            raise typer.BadParameter(str(e).replace("encoder_sync=", "--encoder ")) from None

    rtde_addr = _addr(rtde, "--rtde") if rtde else None
    poses_addr = _addr(poses, "--poses") if poses else None
    rig = EmulatedRig(sc, traj, kind, host=host, scanner_port=port, rtde_port=rtde_addr[1] if rtde_addr else None,
                      rsi_target=_addr(rsi, "--rsi") if rsi else None, poses_port=poses_addr[1] if poses_addr else None,
                      pg70=pg70, faults=f, noise=noise, seed=seed, start_delay=start_delay,
                      urscript_port=_addr(urscript, "--urscript")[1] if urscript else None, laser_do=laser_do,
                      encoder=_encoder(encoder))
    rig.start()
    info = {"scanner": f"{kind}://{host}:{rig.scanner_port}", "scans": rig.n_scans, "path_s": rig.duration,
            "start_delay_s": start_delay}
    if rig.rtde_port:
        info["arm"] = f"rtde://{host}:{rig.rtde_port}"
    if rig.poses_port:
        info["poses"] = f"poses://{host}:{rig.poses_port}"
    if rsi:
        info["rsi_target"] = rsi
    if rig.pg70_path:
        info["pg70"] = f"pg70://{rig.pg70_path}"
    if rig.urscript_port:
        info["urscript_port"] = rig.urscript_port
    print(json.dumps(info), flush=True)
    until = None if duration == 0 else time.monotonic() + (duration if duration is not None else start_delay + rig.duration + 2.0)
    stop = threading.Event()
    old = signal.signal(signal.SIGINT, lambda *_: stop.set())
    try:
        while not stop.is_set() and (until is None or time.monotonic() < until):
            stop.wait(0.1)
    finally:
        signal.signal(signal.SIGINT, old)
        rig.stop()
    s = rig.stats
    err.print(f"emulate: {s.scans_sent} scans sent, {s.scans_dropped} dropped, {s.scans_corrupted} corrupted, "
              f"{s.scans_unsent} with no client; {s.rtde_packages} RTDE packages; sender at most {s.late_ms_max:.1f} ms late",
              highlight=False)


def path_export(
    path: Path = typer.Argument(..., help="the .path (mm, degrees ZYZ; e k s lines)"),
    robot: str = typer.Option(..., "--robot", help="ur (URScript) | comau (PDL) | kuka (KRL)"),
    out_file: Path = typer.Option(..., "--out", help="the program to write"),
    laser_output: int = typer.Option(0, "--laser-output", min=0, help="digital output that marks 'laser on' segments"),
) -> None:
    """Export a .path as a robot program: linear moves at the path's speeds, a digital output high on laser-on segments."""
    from .log import Trajectory
    from .rig.programs import export_program

    if robot not in ("ur", "comau", "kuka"):
        _fail("--robot must be ur, comau or kuka")
    text = export_program(Trajectory.read(path), robot, laser_output)
    from ._files import write_text_atomic

    write_text_atomic(out_file, text)
    out.print(f"{robot} program with {text.count(chr(10))} lines written to {out_file}", highlight=False)


def gripper(
    device: str = typer.Argument(..., help="pg70:///dev/ttyUSB0[?id=12&baud=9600]"),
    reference: bool = typer.Option(False, "--reference", help="reference run first"),
    move: Optional[float] = typer.Option(None, "--move", help="move the jaws to this opening (mm, 0–69)"),
    stop: bool = typer.Option(False, "--stop", help="stop"),
    ack: bool = typer.Option(False, "--ack", help="acknowledge an error"),
) -> None:
    """Talk to a Schunk PG 70 over RS-232 (Schunk Motion Protocol) and print its state."""
    from .rig.gripper import PG70
    from .rig.urls import parse_url

    with PG70.open(parse_url(device)) as g:
        if ack:
            g.acknowledge()
        if reference:
            g.reference()
        if stop:
            g.stop()
        if move is not None:
            g.move_to(move)
        s = g.state()
    out.print(f"PG 70: position {s['position_mm']:.2f} mm, velocity {s['velocity']:.1f} mm/s, current {s['current']:.2f} A, "
              f"state 0x{s['state']:02X}, error {s['error']}", highlight=False)


def register(app: typer.Typer) -> None:
    for fn in (acquire, emulate, gripper):
        app.command()(_guard(fn))
    path_app = typer.Typer(help="Trajectories: export a .path as a robot program.", no_args_is_help=True)
    path_app.command("export")(_guard(path_export))
    app.add_typer(path_app, name="path")


def demo_acquire(out_dir: Path) -> None:
    """The demo's first step: two seconds of the jug from an emulated LMS4000 and UR arm
    over CoLa-B and RTDE, with 3 ms transport jitter and a 100 ppm scanner clock; every
    acquired point against the simulator's own ray."""
    import numpy as np

    from .rig.acquire import acquire as run_acquire
    from .rig.emulate import EmulatedRig, Faults, fast_sweep, scanner_model
    from .sim import load_scene, simulate

    scene = load_scene("builtin:jug")
    traj = fast_sweep(scene, None, speed=0.5, rate_hz=600.0)
    f = Faults(latency_s=0.0005, jitter_s=0.003, arm_jitter_s=0.0005)
    with EmulatedRig(scene, traj, "lms4000", faults=f, noise=False, start_delay=0.5) as rig:
        a, files = run_acquire(f"lms4000://127.0.0.1:{rig.scanner_port}", f"rtde://127.0.0.1:{rig.rtde_port}",
                               out_dir / "acquire", duration=rig.duration + 0.2)
    s, fs = a.summary, a.summary["clock_fit"]["scanner"]
    truth = simulate(scene, traj, noise=False, scanner=scanner_model("lms4000"), moving_scans=True).cloud
    key = {(int(k), int(r)): i for i, (k, r) in enumerate(zip(truth.scan, truth.ray))}
    idx = np.array([key.get((int(k), int(r)), -1) for k, r in zip(a.cloud.scan, a.cloud.ray)])
    err_mm = np.linalg.norm(a.cloud.points[idx >= 0] - truth.points[idx[idx >= 0]], axis=1) * 1e3
    out.print(f"[bold]acquired[/] from an emulated LMS4000 (CoLa-B) + UR (RTDE), 3 ms jitter: {s['scans']} scans, "
              f"{s['points']} points; scanner clock {fs['drift_ppm']:+.0f} ppm, latency {fs['latency_above_envelope_ms']['median']:.1f} ms "
              f"above the envelope; per-ray poses: {np.median(err_mm):.3f} mm median from the true hits; "
              f"written to {out_dir / 'acquire'}", highlight=False)
