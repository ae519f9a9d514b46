"""``lamina export``: a run folder → a ROS 2 bag (MCAP) for RViz, Foxglove and MoveIt."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ._app import app
from ._common import JSON_HELP, _guard, _json_result, out


@app.command()
@_guard
def export(
    run: Path = typer.Argument(..., help="a run folder (what `lamina demo` fills; any of its parts); for LAS also a cloud file"),
    out_dir: Path = typer.Option(..., "--out", help="the ROS 2 bag directory to create (MCAP storage; must not exist), or a .las / .laz file (the cloud)"),
    gripper: Optional[Path] = typer.Option(None, "--gripper", help="gripper TOML the grasps were planned with (its TCP depth; default: the PG 70)"),
    hand_eye: Optional[Path] = typer.Option(None, "--hand-eye", help="flange → laser (TOML; default: what the segmentation recorded, else the thesis's)"),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """Export a run as a ROS 2 bag: tf (base_link, flange, laser, tcp), the cloud (PointCloud2), each object's mesh and the table (Marker), the grasps (moveit_msgs/Grasp) and the picks (JointTrajectory). docs/formats.md lists the topics. With --out FILE.las (or .laz): the cloud as LAS 1.4."""
    from ..ros2 import export_run

    if out_dir.suffix.lower() in (".las", ".laz"):
        from ..cloud import Cloud, write_las

        src = run / "cloud.ply" if run.is_dir() else run
        cloud = Cloud.read(src)
        write_las(cloud, out_dir)
        out.print(f"LAS {out_dir}: {len(cloud)} points of {src}", highlight=False)
        if as_json:
            _json_result("export", {"path": out_dir, "format": "las", "points": len(cloud), "topics": {}})
        return

    r = export_run(run, out_dir, gripper=gripper, hand_eye=hand_eye)
    out.print(f"ROS 2 bag (MCAP) {r['path']}:", highlight=False)
    for topic, (typ, n) in r["topics"].items():
        out.print(f"  {topic:22s} {typ:38s} {n}", highlight=False)
    if as_json:
        _json_result("export", {"path": r["path"], "format": "ros2-mcap", "points": None,
                                "topics": {t: {"type": typ, "messages": n} for t, (typ, n) in r["topics"].items()}})
