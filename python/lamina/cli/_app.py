"""The ``lamina`` Typer application that every command module adds itself to."""

from __future__ import annotations

import typer

app = typer.Typer(
    name="lamina",
    help="3D objects from a 2D laser scanner on a robot arm: simulate, transform, …",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
