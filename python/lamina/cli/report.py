"""``lamina report``: a self-contained HTML report of a run folder."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ._app import app
from ._common import JSON_HELP, _guard, _json_result, out


@app.command()
@_guard
def report(
    run_dir: Path = typer.Argument(..., help="a lamina output directory (what `lamina demo`, `simulate`, `segment`, `reconstruct`, `pick` or `live --out` wrote)"),
    out_file: Optional[Path] = typer.Option(None, "--out", help="HTML file to write (default: RUN_DIR/report.html)"),
    bench: Optional[Path] = typer.Option(None, "--bench", help="bench/out directory: adds the kNN benchmark's plots"),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """A self-contained HTML report (no network at view time): renders of the cloud, objects and meshes from three viewpoints, plots (stage timings, error histograms against the truth, the kNN benchmark), and the tables of summary.json, the evaluation and the picks."""
    from ..report import write_report

    p = write_report(run_dir, out_file, bench)
    out.print(f"wrote {p} ({p.stat().st_size / 1e6:.1f} MB)", highlight=False)
    if as_json:
        _json_result("report", {"out": p, "bytes": p.stat().st_size})
