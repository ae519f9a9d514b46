"""``lamina gripper``: the PG 70 over its serial protocol."""

from __future__ import annotations

from typing import Optional

import typer

from ._app import app
from ._common import JSON_HELP, _guard, _json_result, out


@app.command()
@_guard
def gripper(
    device: str = typer.Argument(..., help="pg70:///dev/ttyUSB0[?id=12&baud=9600]"),
    reference: bool = typer.Option(False, "--reference", help="reference run first"),
    move: Optional[float] = typer.Option(None, "--move", help="move the jaws to this opening (mm, 0–69)"),
    stop: bool = typer.Option(False, "--stop", help="stop"),
    ack: bool = typer.Option(False, "--ack", help="acknowledge an error"),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """Talk to a Schunk PG 70 over RS-232 (Schunk Motion Protocol) and print its state."""
    from ..rig.gripper import PG70
    from ..rig.urls import parse_url

    with PG70.open(parse_url(device)) as g:
        if ack:
            g.acknowledge()
        if reference:
            g.reference()
        if stop:
            g.stop()
        if move is not None:
            g.move_to(move)
        s = g.state()
    out.print(f"PG 70: position {s['position_mm']:.2f} mm, velocity {s['velocity']:.1f} mm/s, current {s['current']:.2f} A, "
              f"state 0x{s['state']:02X}, error {s['error']}", highlight=False)
    if as_json:
        _json_result("gripper", {"state": s})
