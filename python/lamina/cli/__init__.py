"""The ``lamina`` command line: one module per command, each only parsing options and
printing what the library returns (``lamina.pipeline`` runs the demo's chain).

Every command that turns ranges into points takes ``--hand-eye FILE``. Errors print
one line (``lamina: error: …``) and exit with status 1; nothing partial is written.
"""

from __future__ import annotations

import sys

# ruff: noqa: I001, F401  (the commands register themselves on import, in the order of --help)
from ._app import app
from . import simulate, transform, segment, knn, reconstruct, calibrate, live, report, bag, pick, grasps
from . import classify, parts, evaluate, demo, acquire, emulate, gripper, path, scan, export, robot

__all__ = ["app", "main"]


def main() -> None:
    try:
        app()
    except SystemExit:
        raise
    except Exception as e:  # a bug: still one line, non-zero exit
        print(f"lamina: internal error: {type(e).__name__}: {e}", file=sys.stderr)
        sys.exit(1)
