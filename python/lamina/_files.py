"""File writes for the Python front, all or nothing, with the modes any tool would give.

- ``write_text_atomic``: a temporary file beside the target, then a rename — a reader
  never sees half a file, and a failure leaves nothing behind;
- ``staged``: a stage folder for a command's several outputs, moved into place when all
  are written (and removed, with whatever it holds, when something fails).

Files and folders get the process's umask (0644 / 0755 under the usual 022), as ``touch``
and ``mkdir`` would make them — not the 0600 / 0700 of Python's temporary files.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path

_UMASK = os.umask(0o022)   # read once, at import (single-threaded then), and put back
os.umask(_UMASK)
FILE_MODE = 0o666 & ~_UMASK
DIR_MODE = 0o777 & ~_UMASK


def write_text_atomic(path: str | os.PathLike, text: str) -> None:
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, FILE_MODE)
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


@contextmanager
def staged(out: str | os.PathLike, into: Mapping[str, str | os.PathLike] | None = None,
           beside: bool = False) -> Iterator[Path]:
    """A stage folder inside ``out`` (created if needed), or beside it (``beside``: ``out``
    is made only when everything is written). When the block ends without an error,
    every entry of the stage is moved to ``out`` under its name (a folder replacing one
    of the same name), or where ``into`` maps its name (only those); the stage is
    removed either way."""
    out = Path(out)
    home = out.parent if beside else out
    home.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=".lamina-", dir=home))
    try:
        os.chmod(stage, DIR_MODE)
        yield stage
        out.mkdir(exist_ok=True)
        moves = ([(stage / k, Path(v)) for k, v in into.items()] if into is not None
                 else [(p, out / p.name) for p in sorted(stage.iterdir())])
        for src, dest in moves:
            if src.is_dir() and dest.is_dir():
                shutil.rmtree(dest)
            os.replace(src, dest)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
