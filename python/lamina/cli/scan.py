"""``lamina scan``: active scanning — each sweep planned from what the map has not seen (or
today's fixed pattern, or random valid sweeps), run on the simulated rig or, with
``--scanner``/``--arm``, on a real (or emulated) one → a run folder."""

from __future__ import annotations

import shutil
import tempfile
import time
from pathlib import Path
from typing import Optional

import typer

from ._app import app
from ._common import JSON_HELP, PRECISION_HELP, Noise, Precision, _fail, _guard, _hand_eye, _json_result, out


@app.command()
@_guard
def scan(
    scene: str = typer.Option("builtin:tabletop", help="builtin:tabletop | builtin:NAME (doll, jug, horse, table, t) | scene.toml"),
    strategy: str = typer.Option("nbv", help="nbv (most unseen surface per arm second) | fixed (today's passes) | random (valid sweeps drawn uniformly)"),
    sweeps: int = typer.Option(6, min=1, help="sweeps at most (the first is the thesis sweep for every strategy)"),
    objective: str = typer.Option("rate", help="nbv's choice: rate (most unseen surface per arm second) | gain (most unseen surface: fewest sweeps)"),
    until_coverage: Optional[float] = typer.Option(None, "--until-coverage", help="stop once every object's visible surface is covered this much (0–1; measured against the scene's truth)"),
    nods: bool = typer.Option(True, "--nods/--lines-only", help="candidates that turn the laser in place (a tilting or panning scan) as well as straight lines"),
    voxel: float = typer.Option(0.005, help="map cell size, metres"),
    noise: Noise = typer.Option(Noise.lms400, help="LMS400 noise model, or off for exact geometry"),
    seed: int = typer.Option(0, help="noise seed (and the random strategy's draws)"),
    detail: float = typer.Option(1.0, help="tessellation of built-in objects"),
    out_dir: Path = typer.Option(..., "--out", help="output directory"),
    scanner: Optional[str] = typer.Option(None, "--scanner", help="with --arm, scan on a rig: lms4000://HOST[:PORT] | lms400://HOST[:PORT] (as lamina acquire)"),
    arm: Optional[str] = typer.Option(None, "--arm", help="the UR lamina drives: rtde://HOST[:PORT]?script_port=PORT (each sweep sent as URScript, its poses read over RTDE)"),
    hand_eye: Optional[Path] = typer.Option(None, "--hand-eye", help="on a rig: its laser→flange transform (TOML), for planning and the clouds"),
    truth: bool = typer.Option(False, "--truth", help="on a rig: measure coverage against --scene's objects (the rig is an emulator scanning that scene)"),
    first_speed: Optional[float] = typer.Option(None, "--first-speed", min=0.001, help="the first sweep (the scene's thesis sweep) at this tool speed, m/s, laser on throughout (default: the thesis sweep's own speeds)"),
    connect_timeout: float = typer.Option(10.0, "--connect-timeout", min=0.1, help="on a rig: seconds to wait for each device"),
    precision: Precision = typer.Option(Precision.float, "--precision", help=PRECISION_HELP),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """Scan a scene sweep by sweep, planning each from the occupancy map: writes scan.carmen (all sweeps),
    sweep.path, cloud.ply, the truth, sweeps/sweep_NN.{carmen,path}, map.ply and summary.json into --out
    (on a rig also rig/sweep_NN/: each sweep's raw capture and acquisition); segment, reconstruct and pick
    run on it as on `lamina simulate`'s output."""
    from ..active import active_scan, rig_executor
    from ..sim import load_scene

    t0 = time.perf_counter()
    if bool(scanner) != bool(arm):
        _fail("a rig needs both --scanner and --arm")
    if not scanner and (truth or hand_eye is not None):
        _fail("--truth and --hand-eye are for a rig (--scanner, --arm); the simulated rig knows both")
    sc = load_scene(scene, detail)
    he = _hand_eye(hand_eye) if scanner else None
    from ..rig.emulate import fast_sweep, scanner_model
    from ..rig.urls import parse_url

    model = scanner_model(parse_url(scanner).scheme) if scanner else None   # the rig's (None: the simulated LMS400)
    first = None
    if first_speed is not None:
        first = fast_sweep(sc, he, speed=first_speed, rate_hz=model.rate_hz if model else 190.0)

    def show(s) -> None:
        cov = "" if s.coverage is None else "  coverage " + " ".join(f"{c:.3f}" for c in s.coverage)
        pred = "" if s.predicted_gain is None else f" (predicted {s.predicted_gain:.0f})"
        out.print(f"sweep {s.index} ({s.kind}): {len(s.log)} scans, {s.arm_seconds:.1f} s of arm time, "
                  f"{s.measured_cells} new cells, gain {s.measured_gain:.0f}{pred}{cov}", highlight=False)

    rig_dir = None
    execute = None
    if scanner:
        if out_dir.exists():
            _fail(f"{out_dir}: already exists (a rig's run is not overwritten)")
        out_dir.parent.mkdir(parents=True, exist_ok=True)
        rig_dir = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.rig-", dir=out_dir.parent))
        assert arm is not None
        execute = rig_executor(scanner, arm, rig_dir, hand_eye=he, connect_timeout=connect_timeout)
    try:
        r = active_scan(sc, strategy=strategy, sweeps=sweeps, until_coverage=until_coverage, seed=seed, voxel=voxel,
                        noise=noise == Noise.lms400, objective=objective, progress=show, first=first,
                        execute=execute, hand_eye=he, scanner=model, measure=truth or not scanner, nods=nods)
        files = r.write(out_dir)
    except BaseException:
        if rig_dir is not None:
            shutil.rmtree(rig_dir, ignore_errors=True)
        raise
    if rig_dir is not None:
        rig_dir.rename(out_dir / "rig")
        files["rig"] = out_dir / "rig"
    names = [n for n, _, _ in r.scene.objects()]
    if r.steps and r.steps[-1].coverage is not None:
        out.print("coverage: " + ", ".join(f"{n} {c:.3f}" for n, c in zip(names, r.steps[-1].coverage)), highlight=False)
    arm_s = sum(s.arm_seconds for s in r.steps)
    out.print(f"{len(r.steps)} sweeps, {len(r.log)} scans, {len(r.cloud)} points, {arm_s:.1f} s of arm time "
              f"in {time.perf_counter() - t0:.2f} s", highlight=False)
    for k, p in files.items():
        out.print(f"  {k:8s} {p}", highlight=False)
    if as_json:
        _json_result("scan", {"sweeps": [{"index": s.index, "kind": s.kind, "scans": len(s.log), "arm_seconds": s.arm_seconds}
                                         for s in r.steps],
                              "scans": len(r.log), "points": len(r.cloud), "arm_seconds": arm_s,
                              "seconds": time.perf_counter() - t0,
                              "coverage": (dict(zip(names, r.steps[-1].coverage))
                                           if r.steps and r.steps[-1].coverage is not None else None),
                              "files": files})
