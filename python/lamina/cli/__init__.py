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
from . import classify, parts, evaluate, demo, batch, acquire, emulate, gripper, path, scan, export, robot, schema

__all__ = ["app", "main"]


def main() -> None:
    from ._common import EXIT_INTERNAL, EXIT_INTERRUPTED, Verbosity

    try:
        app()
    except SystemExit:
        raise
    except KeyboardInterrupt:
        print("lamina: interrupted", file=sys.stderr)
        sys.exit(EXIT_INTERRUPTED)
    except Exception as e:  # a bug: still one line (the traceback under -v), its own status
        if Verbosity.verbose:
            import traceback

            traceback.print_exc()
        print(f"lamina: internal error: {type(e).__name__}: {e} (please report it)", file=sys.stderr)
        sys.exit(EXIT_INTERNAL)
