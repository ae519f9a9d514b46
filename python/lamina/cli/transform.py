"""``lamina transform``: a .carmen log → a cloud in the robot base frame."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..log import ScanLog
from ._app import app
from ._common import JSON_HELP, PRECISION_HELP, Precision, _fail, _guard, _hand_eye, _json_result, out


@app.command()
@_guard
def transform(
    log: Path = typer.Argument(..., help="scan log (.carmen)"),
    hand_eye: Optional[Path] = typer.Option(None, "--hand-eye", help="laser→tool transform (TOML); default: the thesis calibration"),
    scanner: Optional[Path] = typer.Option(None, "--scanner", help="scanner model (TOML, as `lamina import` writes it); default: the thesis's LMS400 set-up"),
    out_file: Path = typer.Option(..., "--out", help="cloud.ply | cloud.obj | cloud.pcd"),
    precision: Precision = typer.Option(Precision.float, "--precision", help=PRECISION_HELP),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """Turn a .carmen log into a cloud in the robot base frame (valid readings, scan by scan, ray by ray)."""
    if out_file.suffix.lower() not in (".ply", ".obj", ".pcd"):
        _fail(f"{out_file}: output must end in .ply, .obj or .pcd")
    he = _hand_eye(hand_eye)
    sc = None
    if scanner is not None:
        from ..bag import read_scanner

        sc = read_scanner(scanner)
    lg = ScanLog.read(log)
    if sc is not None and lg.ranges.shape[1] != sc.rays:
        _fail(f"{log}: {lg.ranges.shape[1]} readings per scan, but {scanner} describes {sc.rays} rays")
    cloud = lg.to_cloud(sc, he)
    cloud.write(out_file)
    out.print(f"{len(lg)} scans → {len(cloud)} points → {out_file}", highlight=False)
    if as_json:
        _json_result("transform", {"scans": len(lg), "points": len(cloud), "out": out_file})
