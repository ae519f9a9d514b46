"""What every ``lamina`` command shares: the consoles, the one-line error, the guard
that turns expected failures into it, the hand-eye option."""

from __future__ import annotations

import functools
from pathlib import Path
from typing import NoReturn, Optional

import typer
from rich.console import Console

from ._errors import LaminaError
from ._lamina import HandEye

out = Console()
err = Console(stderr=True)


def _fail(msg: str) -> NoReturn:
    err.print(f"[bold red]lamina: error:[/] {msg}", highlight=False, soft_wrap=True)
    raise typer.Exit(1)


def _guard(fn):
    """One clear line and exit status 1 for every expected failure."""

    @functools.wraps(fn)
    def wrapper(*a, **kw):
        try:
            return fn(*a, **kw)
        except (typer.Exit, typer.Abort):
            raise
        except FileNotFoundError as e:
            _fail(str(e) if e.filename is None else f"{e.filename}: no such file")
        except (LaminaError, OSError, ValueError) as e:
            _fail(str(e))
        except KeyboardInterrupt:
            _fail("interrupted")

    return wrapper


def _hand_eye(path: Optional[Path]) -> HandEye:
    return HandEye.load(str(path)) if path is not None else HandEye()
