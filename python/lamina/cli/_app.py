"""The ``lamina`` Typer application that every command module adds itself to."""

from __future__ import annotations

import typer

app = typer.Typer(
    name="lamina",
    help="3D objects from a 2D laser scanner on a robot arm: simulate, transform, …",
    no_args_is_help=True,
    add_completion=True,   # --install-completion / --show-completion (bash, zsh, fish, PowerShell)
    pretty_exceptions_enable=False,
    epilog="Exit status: 0 done, 1 bad input (one line names the file, line and problem), 2 usage, "
           "3 ran but failed (a pick that drops its object), 4 internal error, 130 interrupted. "
           "--json results: `lamina schema COMMAND`; docs/cli.md.",
)


def _print_version(value: bool) -> None:
    if value:
        from .. import __version__

        typer.echo(f"lamina {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_print_version, is_eager=True,
                                 help="print lamina's version and exit"),
    quiet: bool = typer.Option(False, "-q", "--quiet", help="print nothing but errors (and --json results)"),
    verbose: bool = typer.Option(False, "-v", "--verbose", help="more detail; an internal error prints its traceback"),
) -> None:
    """3D objects from a 2D laser scanner on a robot arm: simulate, transform, segment,
    reconstruct, grasp and pick; acquire from real or emulated devices."""
    from ._common import Verbosity

    Verbosity.quiet, Verbosity.verbose = quiet, verbose
