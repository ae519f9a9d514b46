"""``lamina robot``: lamina's arm with its gripper, TCP and laser as URDF (and MJCF)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..workspace import write_text_atomic
from ._app import app
from ._common import JSON_HELP, _guard, _hand_eye, _json_result, out


@app.command()
@_guard
def robot(
    urdf: Optional[Path] = typer.Option(None, "--urdf", help="write the URDF here (default: print it)"),
    mjcf: Optional[Path] = typer.Option(None, "--mjcf", help="also write the MuJoCo model (MJCF, the arm on an empty floor) here"),
    gripper: Optional[Path] = typer.Option(None, "--gripper", help="gripper TOML (default: the PG 70)"),
    hand_eye: Optional[Path] = typer.Option(None, "--hand-eye", help="flange → laser (TOML; default: the thesis calibration)"),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """The robot description for RViz and MoveIt: joints j1…j6, the gripper's finger1_joint (finger2 mimics it), frames base_link, flange, tcp and laser — the names `lamina export` writes."""
    from ..pick import _actuators, arm_mjcf
    from ..robot import arm_urdf

    text = arm_urdf(gripper, _hand_eye(hand_eye))
    if urdf is None:
        if not as_json:
            typer.echo(text, nl=False)
    else:
        write_text_atomic(urdf, text)
        out.print(f"URDF {urdf}", highlight=False)
    if mjcf is not None:
        g = gripper.read_text() if gripper else None
        write_text_atomic(mjcf, '<mujoco model="lamina_arm"><option gravity="0 0 -9.81"/><worldbody>'
                                '<geom type="plane" size="2 2 0.1"/>' + arm_mjcf(g) + "</worldbody><actuator>"
                          + _actuators(100.0) + "</actuator></mujoco>\n")
        out.print(f"MJCF {mjcf}", highlight=False)
    if as_json:
        from ..robot import JOINTS

        _json_result("robot", {"urdf": urdf, "mjcf": mjcf, "joints": JOINTS, "text": text if urdf is None else None})
