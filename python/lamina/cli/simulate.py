"""``lamina simulate``: the simulated arm and LMS400 → a run folder."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Optional

import typer

from ._app import app
from ._common import (
    JSON_HELP,
    PRECISION_HELP,
    RERUN_FILE_HELP,
    RERUN_HELP,
    Noise,
    Precision,
    _done,
    _guard,
    _json_result,
    _log_scans,
    _simulate,
    _viewer,
    err,
    out,
)


@app.command()
@_guard
def simulate(
    scene: str = typer.Option("builtin:tabletop", help="builtin:tabletop | builtin:calibration (a sphere on the table) | builtin:NAME (doll, jug, horse, table, t) | scene.toml"),
    path: Optional[Path] = typer.Option(None, "--path", help="trajectory to follow (.path); default: the thesis sweep for the scene"),
    noise: Noise = typer.Option(Noise.lms400, help="LMS400 noise model, or off for exact geometry"),
    seed: int = typer.Option(0, help="noise seed"),
    hand_eye: Optional[Path] = typer.Option(None, "--hand-eye", help="the rig's TRUE laser→tool transform (TOML); default: the thesis calibration"),
    passes: int = typer.Option(1, min=1, max=4, help="sweeps from 1–4 sides (generated trajectory only)"),
    spacing: float = typer.Option(0.002, help="scan spacing along the sweep, metres (generated trajectory only)"),
    detail: float = typer.Option(1.0, help="tessellation of built-in objects"),
    calibration: Optional[int] = typer.Option(None, "--calibration", min=0, help="N tool orientations spread around the scene's target, each with a sweep across it (hand-eye calibration data); default 300 for builtin:calibration, else off"),
    calibration_sweep: int = typer.Option(30, "--calibration-sweep", min=1, help="scans per calibration orientation"),
    out_dir: Path = typer.Option(..., "--out", help="output directory"),
    rerun: bool = typer.Option(False, "--rerun", help=RERUN_HELP),
    rerun_file: Optional[Path] = typer.Option(None, "--rerun-file", help=RERUN_FILE_HELP),
    precision: Precision = typer.Option(Precision.float, "--precision", help=PRECISION_HELP),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """Simulate the arm and the LMS400: writes scan.carmen, cloud.obj, cloud.ply, sweep.path and ground_truth.ply into --out."""
    t0 = time.perf_counter()
    res = _simulate(scene, path, noise, seed, hand_eye, passes, spacing, detail, calibration, calibration_sweep)
    files = res.write(out_dir)
    v = _viewer(rerun, rerun_file, "simulate", out_dir / "lamina.rrd")
    if v is not None:
        _log_scans(v, res.log, res.cloud, res.hand_eye)
        v.meshes([(tv, tf) for _, tv, tf in res.scene.objects()], root="world/truth")
        _done(v)
    for w in res.warnings:
        err.print(f"[yellow]warning:[/] {w}", highlight=False)
    out.print(f"simulated {len(res.log)} scans, {len(res.cloud)} points in {time.perf_counter() - t0:.2f} s")
    for k, p in files.items():
        out.print(f"  {k:13s} {p}", highlight=False)
    if as_json:
        _json_result("simulate", {"scans": len(res.log), "points": len(res.cloud), "seconds": time.perf_counter() - t0,
                                  "files": files, "warnings": list(res.warnings)})
