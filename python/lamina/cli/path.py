"""``lamina path export``: a .path as a robot program."""

from __future__ import annotations

from pathlib import Path

import typer

from ..log import Trajectory
from ._app import app
from ._common import JSON_HELP, _fail, _guard, _json_result, out

path_app = typer.Typer(help="Trajectories: export a .path as a robot program.", no_args_is_help=True)
app.add_typer(path_app, name="path")


@path_app.command("export")
@_guard
def path_export(
    path: Path = typer.Argument(..., help="the .path (mm, degrees ZYZ; e k s lines)"),
    robot: str = typer.Option(..., "--robot", help="ur (URScript) | comau (PDL) | kuka (KRL)"),
    out_file: Path = typer.Option(..., "--out", help="the program to write"),
    laser_output: int = typer.Option(0, "--laser-output", min=0, help="digital output that marks 'laser on' segments"),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """Export a .path as a robot program: linear moves at the path's speeds, a digital output high on laser-on segments."""
    from ..rig.programs import export_program

    if robot not in ("ur", "comau", "kuka"):
        _fail("--robot must be ur, comau or kuka")
    text = export_program(Trajectory.read(path), robot, laser_output)
    from ..workspace import write_text_atomic

    write_text_atomic(out_file, text)
    out.print(f"{robot} program with {text.count(chr(10))} lines written to {out_file}", highlight=False)
    if as_json:
        _json_result("path export", {"robot": robot, "lines": text.count(chr(10)), "out": out_file})
