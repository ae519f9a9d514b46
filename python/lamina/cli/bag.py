"""``lamina import``: a ROS bag → a .carmen log, the hand-eye, the scanner model, a cloud."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ._app import app
from ._common import JSON_HELP, PRECISION_HELP, Precision, _guard, _json_result, err, out


@app.command("import")
@_guard
def import_(
    bag: Path = typer.Argument(..., help="a ROS 1 .bag file or a ROS 2 bag directory (sqlite3 or MCAP)"),
    scan_topic: str = typer.Option(..., "--scan-topic", help="the scans' topic: sensor_msgs/LaserScan, or sensor_msgs/PointCloud2 (one planar scan per message, in the laser's frame)"),
    base_frame: str = typer.Option(..., "--base-frame", help="the robot's base frame in the bag's tf"),
    laser_frame: Optional[str] = typer.Option(None, "--laser-frame", help="the laser's frame (default: the scans' frame_id; checked against it)"),
    flange_frame: Optional[str] = typer.Option(None, "--flange-frame", help="the flange (tool) frame the hand-eye is relative to (default: the laser frame's tf parent)"),
    out_file: Path = typer.Option(..., "--out", help="scan.carmen to write; STEM.hand_eye.toml, STEM.scanner.toml and STEM.ply go beside it"),
    precision: Precision = typer.Option(Precision.float, "--precision", help=PRECISION_HELP),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """Import a ROS bag: LaserScan or PointCloud2 scans + tf/tf2 → scan.carmen (flange pose per scan), the hand-eye and scanner model, and a motion-compensated cloud (per-ray poses interpolated between the first and last ray)."""
    from ..bag import import_bag

    r = import_bag(bag, scan_topic, base_frame, laser_frame, flange_frame, out_file)
    sc = r["scanner"]
    out.print(f"ROS {r['bag_version']} bag: {r['scans']} scans of {r['rays']} rays on {scan_topic} ({r['msgtype'].split('/')[-1]}) "
              f"(θ {sc.start_deg:.2f}…{sc.end_deg:.2f}° step {sc.step_deg:.3f}°), {r['points']} points; "
              f"flange '{r['flange_frame']}', laser '{r['laser_frame']}' in '{r['base_frame']}'", highlight=False)
    if not r["per_ray_time"]:
        err.print("[yellow]warning:[/] the PointCloud2 scans carry no per-point time field (t, time, time_offset, "
                  "timestamp): every ray is placed at its scan's stamp (no motion compensation)", highlight=False)
    for k, p in r["files"].items():
        out.print(f"  {k:9s} {p}", highlight=False)
    if as_json:
        _json_result("import", {**r, "scanner": {k: getattr(sc, k) for k in ("start_deg", "end_deg", "step_deg", "range_min",
                                                                             "range_max", "rate_hz")}})
