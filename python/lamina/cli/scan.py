"""``lamina scan``: active scanning on the simulated rig — each sweep planned from what the
map has not seen (or today's fixed pattern, or random valid sweeps) → a run folder."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Optional

import typer

from ._app import app
from ._common import Noise, _guard, out


@app.command()
@_guard
def scan(
    scene: str = typer.Option("builtin:tabletop", help="builtin:tabletop | builtin:NAME (doll, jug, horse, table, t) | scene.toml"),
    strategy: str = typer.Option("nbv", help="nbv (most unseen surface per arm second) | fixed (today's passes) | random (valid sweeps drawn uniformly)"),
    sweeps: int = typer.Option(6, min=1, help="sweeps at most (the first is the thesis sweep for every strategy)"),
    objective: str = typer.Option("rate", help="nbv's choice: rate (most unseen surface per arm second) | gain (most unseen surface: fewest sweeps)"),
    until_coverage: Optional[float] = typer.Option(None, "--until-coverage", help="stop once every object's visible surface is covered this much (0–1; measured against the scene's truth)"),
    voxel: float = typer.Option(0.005, help="map cell size, metres"),
    noise: Noise = typer.Option(Noise.lms400, help="LMS400 noise model, or off for exact geometry"),
    seed: int = typer.Option(0, help="noise seed (and the random strategy's draws)"),
    detail: float = typer.Option(1.0, help="tessellation of built-in objects"),
    out_dir: Path = typer.Option(..., "--out", help="output directory"),
) -> None:
    """Scan a scene sweep by sweep, planning each from the occupancy map: writes scan.carmen (all sweeps),
    sweep.path, cloud.ply, the truth, sweeps/sweep_NN.{carmen,path}, map.ply and summary.json into --out;
    segment, reconstruct and pick run on it as on `lamina simulate`'s output."""
    from ..active import active_scan
    from ..sim import load_scene

    t0 = time.perf_counter()

    def show(s) -> None:
        cov = "" if s.coverage is None else "  coverage " + " ".join(f"{c:.3f}" for c in s.coverage)
        pred = "" if s.predicted_gain is None else f"  predicted {s.predicted_cells} cells"
        out.print(f"sweep {s.index} ({s.kind}): {len(s.log)} scans, {s.arm_seconds:.1f} s of arm time, "
                  f"{s.measured_cells} new cells{pred}{cov}", highlight=False)

    r = active_scan(load_scene(scene, detail), strategy=strategy, sweeps=sweeps, until_coverage=until_coverage,
                    seed=seed, voxel=voxel, noise=noise == Noise.lms400, objective=objective, progress=show)
    files = r.write(out_dir)
    names = [n for n, _, _ in r.scene.objects()]
    if r.steps and r.steps[-1].coverage is not None:
        out.print("coverage: " + ", ".join(f"{n} {c:.3f}" for n, c in zip(names, r.steps[-1].coverage)), highlight=False)
    arm = sum(s.arm_seconds for s in r.steps)
    out.print(f"{len(r.steps)} sweeps, {len(r.log)} scans, {len(r.cloud)} points, {arm:.1f} s of arm time "
              f"in {time.perf_counter() - t0:.2f} s", highlight=False)
    for k, p in files.items():
        out.print(f"  {k:8s} {p}", highlight=False)
