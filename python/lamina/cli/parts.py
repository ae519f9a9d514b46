"""``lamina parts``: a mesh split into parts by its Reeb graph."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .._lamina import read_mesh as lamina_read_mesh
from ._app import app
from ._common import JSON_HELP, RERUN_FILE_HELP, RERUN_HELP, _done, _guard, _json_result, _viewer, _working, out


@app.command()
@_guard
def parts(
    mesh: Path = typer.Argument(..., help="a closed mesh (.ply/.obj/.stl)"),
    out_dir: Path = typer.Option(..., "--out", help="output directory"),
    levels: int = typer.Option(16, "--levels", min=2, max=1000, help="bands of the geodesic integral μ"),
    min_area: float = typer.Option(0.03, "--min-area", help="parts below this fraction of the area are merged"),
    rerun: bool = typer.Option(False, "--rerun", help=RERUN_HELP),
    rerun_file: Optional[Path] = typer.Option(None, "--rerun-file", help=RERUN_FILE_HELP),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """Split a mesh into parts by the Reeb graph of its geodesic integral μ (Hilaga et al.): writes labelled.ply (a part per face), part_NN.ply and reeb.json. Parts are the arcs of the Reeb graph simplified by persistence, cut at necks (docs/parts.md; bench/bench_parts.py measures how well they match objects built of primitives)."""
    from ..parts import part_areas, segment_parts, write_parts

    if not mesh.exists():
        raise FileNotFoundError(2, "no such file", str(mesh))
    v, f = lamina_read_mesh(str(mesh))
    with _working("parts"):
        r = segment_parts(v, f, levels=levels, min_area=min_area)
    files = write_parts(v, f, r, out_dir)
    vw = _viewer(rerun, rerun_file, "parts", out_dir / "lamina.rrd")
    if vw is not None:
        vw.parts(v, f, r.face_part)
        _done(vw)
    areas = ", ".join(f"{1e4 * a:.1f}" for a in part_areas(v, f, r.face_part, r.parts))
    out.print(f"{mesh}: {r.parts} parts ({areas} cm²), Reeb graph of {len(r.nodes)} nodes and {len(r.arcs)} arcs; "
              f"wrote {files['labelled']}, {len(files['parts'])} part_NN.ply, {files['graph']}", highlight=False)
    if as_json:
        _json_result("parts", {"mesh": mesh, "parts": r.parts, "areas_m2": part_areas(v, f, r.face_part, r.parts),
                               "nodes": len(r.nodes), "arcs": len(r.arcs), "files": files})
