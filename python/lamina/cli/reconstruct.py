"""``lamina reconstruct``: a mesh per scan or per segmented object."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ._app import app
from ._common import (
    JSON_HELP,
    RERUN_FILE_HELP,
    RERUN_HELP,
    _done,
    _fail,
    _guard,
    _json_result,
    _read_input,
    _viewer,
    _working,
    out,
)


@app.command()
@_guard
def reconstruct(
    input: Path = typer.Argument(..., help="scan log (.carmen), cloud with its scan grid (.ply from transform/simulate), or a `lamina segment` directory"),
    out_path: Path = typer.Option(..., "--out", help="mesh file (.ply/.obj/.stl), or a directory for a segment directory's objects"),
    method: str = typer.Option("quadedge", "--method", help="mesher: quadedge (the robust viewpoint triangulation, the best on bench_mesh), scangrid, proximity (independent set + graph Voronoi + planar embedding), watertight (closed: signed distance from the rays)"),
    from_log: Optional[Path] = typer.Option(None, "--from", help="the log a segment directory came from (its objects' raw readings; default: the input its summary.json records)"),
    hand_eye: Optional[Path] = typer.Option(None, "--hand-eye", help="laser→tool transform for .carmen input"),
    scanner: Optional[Path] = typer.Option(None, "--scanner", help="scanner model (TOML) of a .carmen input or --from log; default: what the segmentation recorded, or the model beside the log, else the thesis's LMS400"),
    max_edge: Optional[float] = typer.Option(None, "--max-edge", help="longest triangle edge, m (default: 3 × the median grid spacing)"),
    mls: float = typer.Option(0.015, "--mls", help="first project the points by MLS over this radius, m (0: mesh the readings as they are)"),
    rerun: bool = typer.Option(False, "--rerun", help=RERUN_HELP),
    rerun_file: Optional[Path] = typer.Option(None, "--rerun-file", help=RERUN_FILE_HELP),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """Mesh a scan (or every object of a segmentation): neighbouring readings become triangles (the viewpoint triangulation by default), with depth-jump and grazing-view tests; or close each object (--method watertight)."""
    from ..reconstruct import METHODS, reconstruct_dir
    from ..reconstruct import reconstruct as run

    if method not in METHODS:
        _fail(f"--method {method}: not one of {', '.join(METHODS)}")
    if method in ("watertight", "proximity") and max_edge is not None:
        _fail("--max-edge applies to --method scangrid and quadedge")
    kw = {} if max_edge is None else {"max_edge": max_edge}
    if input.is_dir():
        if from_log is None:
            from ..workspace import Workspace

            ws = Workspace(input)
            recorded, recorded_he = ws.segment_input()
            if recorded is not None and recorded.suffix.lower() == ".carmen":
                from_log, hand_eye = recorded, hand_eye if hand_eye is not None else recorded_he
                scanner = scanner if scanner is not None else ws.segment_scanner()
                out.print(f"readings from {from_log} (the segmentation's input)", highlight=False)
        raw = None if from_log is None else _read_input(from_log, hand_eye, scanner)
        with _working("meshing"):
            meshes = reconstruct_dir(input, out_path, raw, method, mls, **kw)
        for name, m in meshes.items():
            out.print(f"{name}: {len(m.faces)} triangles, {len(m.vertices)} vertices", highlight=False)
        out.print(f"wrote {len(meshes)} meshes to {out_path}", highlight=False)
        if as_json:
            _json_result("reconstruct", {"method": method, "out": out_path, "from": from_log,
                                         "meshes": [{"file": name, "triangles": len(m.faces), "vertices": len(m.vertices)}
                                                    for name, m in meshes.items()]})
        v = _viewer(rerun, rerun_file, "reconstruct", out_path / "lamina.rrd")
        if v is not None:
            v.meshes([(m.vertices, m.faces) for m in meshes.values()])
            _done(v)
        return
    if out_path.suffix.lower() not in (".ply", ".obj", ".stl"):
        _fail(f"{out_path}: output must end in .ply, .obj or .stl")
    with _working("meshing"):
        m = run(_read_input(input, hand_eye, scanner), method, mls, **kw)
    m.write(out_path)
    v = _viewer(rerun, rerun_file, "reconstruct", out_path.with_suffix(".rrd"))
    if v is not None:
        v.meshes([(m.vertices, m.faces)])
        _done(v)
    i = m.info
    more = f", max edge {1000 * i['max_edge']:.1f} mm" if "max_edge" in i else ""
    out.print(f"{method}: {len(m.faces)} triangles, {len(m.vertices)} vertices{more} → {out_path}", highlight=False)
    if as_json:
        _json_result("reconstruct", {"method": method, "out": out_path, "from": None,
                                     "meshes": [{"file": out_path.name, "triangles": len(m.faces), "vertices": len(m.vertices)}]})
