"""``lamina eval``: a mesh against the truth."""

from __future__ import annotations

from pathlib import Path

import typer

from ._app import app
from ._common import JSON_HELP, _guard, _json_result, out


@app.command("eval")
@_guard
def eval_(
    mesh: Path = typer.Argument(..., help="mesh to evaluate (.ply, .obj, .stl)"),
    truth: Path = typer.Option(..., "--truth", help="ground truth: a mesh, or a dense point sample (.ply/.pcd/.obj points)"),
    samples: int = typer.Option(100_000, "--samples", help="area-weighted samples on each mesh"),
    seed: int = typer.Option(0, "--seed", help="sampling seed"),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """Compare a mesh with the truth: accuracy, completeness, Chamfer-L1, Hausdorff, F@1/2/5 mm, normal consistency, and topology (manifold, boundary loops, components, watertight, oriented, self-intersections, genus)."""

    from rich.table import Table

    from ..evaluation import DISTANCES, evaluate

    r = evaluate(mesh, truth, samples=samples, seed=seed)
    if as_json:
        _json_result("eval", r)
        return
    t = Table(title=f"{mesh} vs {truth} ({r['truth']}, diagonal {r['diagonal']:.4f} m)", title_justify="left")
    t.add_column("metric")
    t.add_column("value", justify="right")
    t.add_column("/ diagonal", justify="right")
    for k in DISTANCES:
        t.add_row(k, f"{1000 * r[k]:.3f} mm", f"{r['relative'][k]:.2e}")
    for f in r["fscore"]:
        t.add_row(f"F@{1000 * f['tau']:g}mm", f"{f['f']:.4f}", f"P {f['precision']:.3f} R {f['recall']:.3f}")
    nc = r["normal_consistency"]
    t.add_row("normal consistency", "—" if nc is None else f"{nc:.4f}", "")
    for k, v in r["topology"].items():
        t.add_row(k.replace("_", " "), str(v), "")
    out.print(t)
