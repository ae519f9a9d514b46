"""``lamina knn``: the k nearest neighbours of every point."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ._app import app
from ._common import JSON_HELP, Method, _fail, _guard, _json_result, _read_input, out


@app.command()
@_guard
def knn(
    input: Path = typer.Argument(..., help="scan log (.carmen) or cloud (.ply, .pcd, .obj)"),
    k: int = typer.Option(10, "--k", help="neighbours per point"),
    method: Method = typer.Option(Method.graph, "--method", help="graph (lamina's exact proximity graph), kdtree (exact), thesis (the thesis's graph, approximate)"),
    threads: int = typer.Option(0, "--threads", help="query threads (0 = all cores)"),
    hand_eye: Optional[Path] = typer.Option(None, "--hand-eye", help="laser→tool transform for .carmen input"),
    out_file: Path = typer.Option(..., "--out", help="output .npz"),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """k nearest other points of every point (in `lamina transform`'s order) → nn.npz with indices, distances (m, ascending), seconds_build, seconds_query."""
    from ..neighbors import knn as run

    if out_file.suffix.lower() != ".npz":
        _fail(f"{out_file}: output must end in .npz")
    cloud = _read_input(input, hand_eye)
    res = run(cloud, k, method.value, threads)
    res.write(out_file)
    n = len(cloud)
    out.print(f"{method.value}: {n} points, k = {k}: build {res.seconds_build:.3f} s, "
              f"query {res.seconds_query:.3f} s ({1e6 * res.seconds_query / max(n, 1):.2f} µs per point) → {out_file}", highlight=False)
    if as_json:
        _json_result("knn", {"method": method.value, "points": n, "k": k, "seconds_build": res.seconds_build,
                             "seconds_query": res.seconds_query, "out": out_file})
