"""``lamina segment``: the cleaning and segmentation pipeline, and its printout."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..log import scanner_beside
from ._app import app
from ._common import (
    JSON_HELP,
    PRECISION_HELP,
    RERUN_FILE_HELP,
    RERUN_HELP,
    Neighbors,
    Precision,
    _done,
    _fail,
    _guard,
    _json_result,
    _read_input,
    _viewer,
    _working,
    out,
)


def _print_segmentation(seg) -> None:
    from rich.table import Table

    t = Table(title="stages", title_justify="left")
    for c in ("stage", "points in", "points out", "seconds"):
        t.add_column(c, justify="right" if c != "stage" else "left")
    for s in seg.stages:
        t.add_row(s.name, str(s.points_in), str(s.points_out), f"{s.seconds:.3f}")
    out.print(t)
    for i, p in enumerate(seg.planes):
        a, b, c, d = p.coefficients
        out.print(f"plane {i}: {a:+.5f} x {b:+.5f} y {c:+.5f} z {d:+.5f} = 0, {p.inliers} inliers, rms {p.rms * 1000:.2f} mm", soft_wrap=True)
    summ = seg.summary()
    t = Table(title=f"{len(seg.clusters)} objects", title_justify="left")
    for c in ("file", "points", "centroid (m)", "size (m)"):
        t.add_column(c)
    for c in summ["clusters"]:
        ext = [hi - lo for lo, hi in zip(c["bbox_min"], c["bbox_max"])]
        t.add_row(c["file"], str(c["size"]), " ".join(f"{v:+.3f}" for v in c["centroid"]), " × ".join(f"{v:.3f}" for v in ext))
    out.print(t)


@app.command()
@_guard
def segment(
    input: Optional[Path] = typer.Argument(None, help="scan log (.carmen) or cloud (.ply, .pcd, .obj)"),
    out_dir: Optional[Path] = typer.Option(None, "--out", help="output directory"),
    config: Optional[Path] = typer.Option(None, "--config", help="pipeline TOML (default: lamina's thesis chain; see --print-config)"),
    set_: list[str] = typer.Option([], "--set", help="override one parameter: STAGE.PARAM=VALUE (repeatable)"),
    hand_eye: Optional[Path] = typer.Option(None, "--hand-eye", help="laser→tool transform for .carmen input"),
    scanner: Optional[Path] = typer.Option(None, "--scanner", help="scanner model (TOML) of a .carmen input; default: the STEM.scanner.toml or scanner.toml beside it, else the thesis's LMS400"),
    print_config: bool = typer.Option(False, "--print-config", help="print the effective configuration and exit"),
    neighbors: Optional[Neighbors] = typer.Option(None, "--neighbors", help="neighbour structure of the stages (same results): kdtree or graph; default: the configuration's"),
    rerun: bool = typer.Option(False, "--rerun", help=RERUN_HELP),
    rerun_file: Optional[Path] = typer.Option(None, "--rerun-file", help=RERUN_FILE_HELP),
    precision: Precision = typer.Option(Precision.float, "--precision", help=PRECISION_HELP),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """Clean and segment a cloud: crop, outliers, MLS, voxel grid, table plane, objects on it, clusters. Writes table.ply, object_NN.ply and summary.json."""
    from ..segmentation import default_config
    from ..segmentation import segment as run

    if print_config:
        print(default_config() if config is None else config.read_text(), end="")
        return
    if input is None or out_dir is None:
        _fail("segment needs an INPUT and --out DIR (or --print-config)")
    if input.suffix.lower() == ".carmen":
        scanner = scanner or scanner_beside(input)
    elif scanner is not None:
        _fail("--scanner applies to .carmen logs only")
    cloud = _read_input(input, hand_eye, scanner)
    if neighbors is not None:
        set_ = [f"neighbors.method={neighbors.value}", *set_]
    # absolute: `reconstruct` and the rest find the input again from the folder alone
    with _working(f"segmenting {len(cloud)} points"):
        seg = run(cloud, config, set_, input_name=str(input.resolve()))
    seg.hand_eye = "" if hand_eye is None else str(hand_eye.resolve())
    seg.scanner = "" if scanner is None else str(scanner.resolve())
    seg.write(out_dir)
    v = _viewer(rerun, rerun_file, "segment", out_dir / "lamina.rrd")
    if v is not None:
        v.cloud(seg.filtered.points, "world/filtered")
        if seg.planes:
            v.plane(seg.planes[0].coefficients, seg.filtered.points.mean(axis=0))
        v.objects([c.points for c in seg.clusters])
        _done(v)
    _print_segmentation(seg)
    out.print(f"wrote {out_dir}/table.ply, {len(seg.clusters)} object_NN.ply, summary.json", highlight=False)
    if as_json:
        _json_result("segment", {"out": out_dir, **seg.summary()})
