"""``lamina schema``: the JSON Schema of a command's ``--json`` result."""

from __future__ import annotations

import json
from typing import Optional

import typer

from ._app import app
from ._common import _fail, _guard


@app.command()
@_guard
def schema(
    command: Optional[str] = typer.Argument(None, help="a command (e.g. segment, 'path export'); none: list them"),
) -> None:
    """Print the JSON Schema (draft 2020-12) of `lamina COMMAND --json`, or list the commands that have one."""
    from .schemas import RESULTS
    from .schemas import schema as get

    if command is None:
        typer.echo("\n".join(RESULTS))
        return
    if command not in RESULTS:
        _fail(f"no --json result for '{command}' (commands: {', '.join(RESULTS)})")
    typer.echo(json.dumps(get(command), indent=1))
