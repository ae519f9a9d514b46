"""``lamina calibrate``: the hand-eye from scans of a sphere or a plane."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..log import ScanLog
from ._app import app
from ._common import JSON_HELP, _fail, _guard, _hand_eye, _json_result, out


def _target(spec: str) -> tuple[str, Optional[float]]:
    if spec == "plane":
        return "plane", None
    if spec.startswith("sphere:"):
        try:
            r = float(spec.split(":", 1)[1])
        except ValueError:
            _fail(f"--target {spec}: the radius must be a number of metres, e.g. sphere:0.075")
        if not 0.0 < r < 1.0:
            _fail(f"--target {spec}: the radius must be in (0, 1) metres")
        return "sphere", r
    _fail(f"--target {spec}: give sphere:RADIUS (metres) or plane")


@app.command()
@_guard
def calibrate(
    log: Path = typer.Argument(..., help="scan log (.carmen) of the target seen from many tool poses"),
    target: str = typer.Option(..., "--target", help="sphere:RADIUS (metres, e.g. sphere:0.075) or plane (the table)"),
    initial: Optional[Path] = typer.Option(None, "--initial", help="initial hand-eye TOML; default: the thesis calibration"),
    range_offset: bool = typer.Option(False, "--range-offset", help="also estimate a range offset of the scanner"),
    huber: float = typer.Option(0.01, "--huber", help="robust loss threshold, metres"),
    band: float = typer.Option(0.05, "--band", help="band around the target that the initial guess's error fits in, metres"),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
    out_file: Path = typer.Option(..., "--out", help="hand-eye TOML to write (read by every --hand-eye)"),
) -> None:
    """Calibrate the laser → tool transform from scans of a sphere of known radius or of the table plane: robust Levenberg–Marquardt, with standard deviations and an observability report of the poses."""
    import math

    from rich.table import Table

    from ..calibration import calibrate as run_calibration

    kind, radius = _target(target)
    res = run_calibration(ScanLog.read(log), kind, radius, _hand_eye(initial), range_offset=range_offset,
                          huber=huber, initial_band=band)
    res.write(out_file)
    r = res.report
    if as_json:
        _json_result("calibrate", {"out": out_file, **r.to_dict()})
        return
    m = res.hand_eye.matrix
    from .._lamina import matrix_to_zyz

    zyz = [math.degrees(a) for a in matrix_to_zyz(m[:3, :3])]
    t = Table(title=f"hand-eye: {kind}, {r.scans} scans, {r.points} points", title_justify="left")
    t.add_column("parameter")
    t.add_column("estimate", justify="right")
    t.add_column("σ", justify="right")

    def sd(x, f):
        return "unobservable" if x is None else f(x)

    for k, ax in enumerate("xyz"):
        t.add_row(f"t{ax} (mm)", f"{1e3 * m[k, 3]:.3f}", sd(r.std_translation[k], lambda v: f"{1e3 * v:.3f}"))
    for k, name in enumerate(("α", "β", "γ")):
        t.add_row(f"{name} ZYZ (°)", f"{zyz[k]:.4f}", "")
    for k, ax in enumerate("xyz"):
        t.add_row(f"rotation about tool {ax} (°)", "", sd(r.std_rotation[k], lambda v: f"{math.degrees(v):.4f}"))
    if range_offset:
        t.add_row("range offset (mm)", f"{1e3 * res.hand_eye.range_offset:.3f}",
                  sd(r.std_range_offset, lambda v: f"{1e3 * v:.3f}"))
    t.add_row("residual RMS (mm)", f"{1e3 * r.rms:.3f}", f"was {1e3 * r.initial_rms:.2f}")
    t.add_row("condition number", f"{r.condition:.1f}", "")
    out.print(t)
    for d in r.directions:
        if d.kind != "observable":
            s = "" if d.std is None else f" (σ {1e3 * d.std:.2f} mm)"
            out.print(f"[yellow]{d.kind}:[/] {d.description}{s} — {d.advice}", highlight=False, soft_wrap=True)
    out.print(f"wrote {out_file}", highlight=False)
