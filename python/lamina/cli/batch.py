"""``lamina batch``: the chain over many logs, on a process pool or on Ray."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ._app import app
from ._common import EXIT_FAILED, JSON_HELP, _bar, _fail, _guard, _json_result, out


@app.command()
@_guard
def batch(
    inputs: list[Path] = typer.Argument(..., help="a manifest (.toml: [[log]] entries with path or glob, hand_eye, scanner, config, set, table_z, label) or .carmen logs"),
    out_dir: Path = typer.Option(..., "--out", help="output directory: OUT/<name>/ per log (the layout of one run), OUT/batch.json"),
    stages: Optional[str] = typer.Option(None, "--stages", help="comma-separated: segment,reconstruct,close,classify,grasps (default: all; classify only with --db); what a stage reads runs too"),
    config: Optional[Path] = typer.Option(None, "--config", help="pipeline TOML for logs given on the command line (a manifest names its own)"),
    hand_eye: Optional[Path] = typer.Option(None, "--hand-eye", help="laser→tool transform for logs given on the command line"),
    scanner: Optional[Path] = typer.Option(None, "--scanner", help="scanner model for logs given on the command line (default: the one beside each log)"),
    set_: list[str] = typer.Option([], "--set", help="pipeline override STAGE.PARAM=VALUE for logs given on the command line (repeatable)"),
    db: Optional[Path] = typer.Option(None, "--db", help="class database for the classify stage (`lamina classify --build-db`)"),
    gripper: Optional[Path] = typer.Option(None, "--gripper", help="gripper TOML for the grasps (default: Schunk PG 70)"),
    engine: str = typer.Option("local", "--engine", help="local (a process pool) or ray (a local Ray cluster, or the one at --address)"),
    workers: int = typer.Option(1, "--workers", min=1, help="parallel tasks (local: processes; ray: the local cluster's CPUs)"),
    threads: int = typer.Option(1, "--threads", min=1, help="rayon threads per task"),
    address: Optional[str] = typer.Option(None, "--address", help="with --engine ray: auto (the cluster `ray start` runs here) or HOST:PORT"),
    retry_failed: bool = typer.Option(False, "--retry-failed", help="run again the logs that failed last time with the same inputs (by default they are reported failed again without running)"),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """Run the chain over many logs: one task per log for the cloud stages, one per object for meshing, closing, classes and grasps. Resumable: a stage whose inputs, parameters and outputs are unchanged is skipped. Exit status 3 when a log failed (the others are written)."""
    from ..batch import read_manifest, run_batch, specs_for_logs

    if len(inputs) == 1 and inputs[0].suffix.lower() == ".toml":
        if config is not None or hand_eye is not None or scanner is not None or set_:
            _fail("--config, --hand-eye, --scanner and --set are for logs given on the command line; "
                  "a manifest names its own")
        specs = read_manifest(inputs[0])
    else:
        bad = [p for p in inputs if p.suffix.lower() != ".carmen"]
        if bad:
            _fail(f"{bad[0]}: give one manifest (.toml) or .carmen logs")
        specs = specs_for_logs(inputs, hand_eye, scanner, config, set_)
    want = [s.strip() for s in stages.split(",") if s.strip()] if stages else None

    def ready(dashboard: str | None) -> None:
        more = f"; dashboard {dashboard}" if dashboard else ""
        out.print(f"{len(specs)} logs on {engine} ({workers} worker{'s' if workers != 1 else ''}){more}",
                  highlight=False)

    with _bar("tasks") as tick:
        res = run_batch(specs, out_dir, want, engine=engine, workers=workers, threads=threads, address=address,
                        database=db, gripper=gripper, retry_failed=retry_failed, progress=tick,
                        on_ready=ready)
    if not as_json:
        _print(res)
    else:
        _json_result("batch", {"out": res.out, "engine": res.engine, "workers": res.workers, "seconds": res.seconds,
                               "tasks": res.tasks, "dashboard": res.dashboard,
                               "logs": [{k: g[k] for k in ("name", "log", "status", "error", "stages_run",
                                                           "stages_skipped", "seconds")} for g in res.logs]})
    if res.failed:
        raise typer.Exit(EXIT_FAILED)


def _print(res) -> None:
    from rich.markup import escape
    from rich.table import Table

    t = Table(title=f"{len(res.logs)} logs, {res.tasks} tasks, {res.seconds:.1f} s", title_justify="left")
    for c in ("log", "status", "ran", "skipped", "seconds", "error"):
        t.add_column(c, justify="right" if c == "seconds" else "left")
    for g in res.logs:
        t.add_row(escape(g["name"]), g["status"], ",".join(g["stages_run"]) or "—", ",".join(g["stages_skipped"]) or "—",
                  f"{sum(g['seconds'].values()):.1f}", escape(g["error"] or ""))
    out.print(t)
    out.print(f"wrote {res.out}/<log>/ and {res.out}/batch.json", highlight=False)
