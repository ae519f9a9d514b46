"""What every ``lamina`` command shares: the consoles, the one-line error, the guard
that turns expected failures into it, the hand-eye option, the viewer and progress bar,
and the inputs several commands read."""

from __future__ import annotations

import functools
import json
import math
import os
import sys
from contextlib import contextmanager
from enum import Enum
from pathlib import Path
from typing import NoReturn, Optional

import numpy as np
import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

from .._errors import LaminaError
from .._lamina import HandEye
from ..cloud import write_precision
from ..log import Trajectory

out = Console()
err = Console(stderr=True)


# Exit statuses (docs/cli.md): every command, the same meanings.
EXIT_OK, EXIT_BAD_INPUT, EXIT_USAGE, EXIT_FAILED, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 4, 130


class Verbosity:
    """What the root options ``-q`` / ``-v`` asked for (set before any command runs)."""

    quiet = False
    verbose = False


def _fail(msg: str, status: int = EXIT_BAD_INPUT) -> NoReturn:
    # the message as it is: a file's text ("[[log]]", "[sor]") is not markup
    err.print(f"[bold red]lamina: error:[/] {escape(msg)}", highlight=False, soft_wrap=True)
    raise typer.Exit(status)


def _warn(msg: str) -> None:
    """A warning on stderr (not under -q)."""
    if not Verbosity.quiet:
        err.print(f"[yellow]warning:[/] {escape(msg)}", highlight=False, soft_wrap=True)


def _guard(fn):
    """One clear line and exit status 1 for every expected failure; a command's
    ``--precision`` applies to every cloud it writes; with ``--json`` (or ``-q``) the text
    output is silenced, and the command prints its JSON itself (:func:`_json_result`)."""

    @functools.wraps(fn)
    def wrapper(*a, **kw):
        was = out.quiet
        out.quiet = was or bool(kw.get("as_json")) or Verbosity.quiet
        try:
            prec = kw.get("precision")
            with write_precision(prec.value if isinstance(prec, Precision) else "float"):
                return fn(*a, **kw)
        except (typer.Exit, typer.Abort):
            raise
        except FileNotFoundError as e:
            _fail(str(e) if e.filename is None else f"{e.filename}: no such file")
        except (LaminaError, OSError, ValueError) as e:
            _fail(str(e))
        except KeyboardInterrupt:
            _fail("interrupted", EXIT_INTERRUPTED)
        finally:
            out.quiet = was

    return wrapper


JSON_HELP = "print the result as one JSON object on stdout instead of the text (its schema: `lamina schema COMMAND`)"


def _plain(x):
    """``x`` as JSON's types: paths as strings, numpy values and arrays as numbers and
    lists, records through ``to_dict``, non-finite floats as null."""
    import numpy as np

    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, (os.PathLike,)):
        return os.fspath(x)
    if hasattr(x, "to_dict"):
        return _plain(x.to_dict())
    return x


def _json_result(command: str, result: dict) -> None:
    """The command's result on stdout: one JSON object, ``command`` first (the schema of
    ``lamina schema COMMAND``)."""
    sys.stdout.write(json.dumps({"command": command, **_plain(result)}, allow_nan=False) + "\n")
    sys.stdout.flush()


def _hand_eye(path: Optional[Path]) -> HandEye:
    return HandEye.load(str(path)) if path is not None else HandEye()


class Precision(str, Enum):
    float = "float"
    double = "double"


PRECISION_HELP = ("width of the floats in the PLY/PCD clouds written: float (float32, what PCL reads) "
                  "or double (every bit)")


class Noise(str, Enum):
    lms400 = "lms400"
    off = "off"


class Method(str, Enum):
    graph = "graph"
    kdtree = "kdtree"
    thesis = "thesis"


class Neighbors(str, Enum):
    graph = "graph"
    kdtree = "kdtree"


RERUN_HELP = "log to the Rerun viewer (spawned with a display; else saved to an .rrd file)"


RERUN_FILE_HELP = "the .rrd file to save the recording to (default: lamina.rrd in the output directory)"


def _viewer(rerun: bool, rerun_file: Optional[Path], name: str, default: Path):
    """A Rerun viewer when --rerun (or --rerun-file) is given, else None."""
    if not rerun and rerun_file is None:
        return None
    from ..viewer import Viewer, has_display

    spawn = has_display() and rerun_file is None
    return Viewer(name, rerun_file or default, spawn=spawn)


def _done(v) -> None:
    if v is not None:
        v.close()
        if v.path is not None:
            out.print(f"Rerun recording saved to {v.path} (open it with `rerun {v.path}`)", highlight=False)


def _progress() -> Progress:
    """A progress bar on stderr when it is a terminal (none when piped, -q or --json)."""
    return Progress(
        TextColumn("[progress.description]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        console=err,
        transient=True,
        disable=not err.is_terminal or Verbosity.quiet or out.quiet,
    )


@contextmanager
def _bar(description: str):
    """A progress bar (as :func:`_progress`) → its ``progress(done, total)`` callback."""
    with _progress() as p:
        task = p.add_task(description, total=None)
        yield lambda done, total: p.update(task, completed=done, total=total)


@contextmanager
def _working(description: str):
    """A spinner with the elapsed time on stderr for one long call that reports no
    progress (a terminal only: none when piped, -q or --json)."""
    if err.is_terminal and not Verbosity.quiet and not out.quiet:
        with err.status(description):
            yield
    else:
        yield


def _simulate(scene_spec: str, path: Optional[Path], noise: Noise, seed: int, hand_eye: Optional[Path], passes: int, spacing: float, detail: float,
              calibration: Optional[int] = None, calibration_sweep: int = 30):
    from ..sim import load_scene, simulate

    scene = load_scene(scene_spec, detail)
    he = _hand_eye(hand_eye)
    traj = Trajectory.read(path) if path is not None else None
    if calibration is None and path is None and scene_spec == "builtin:calibration":
        calibration = 300
    if calibration:
        if path is not None:
            _fail("give --path or --calibration, not both")
        from ..calibration import calibration_trajectory

        # the poses are planned with the nominal (thesis) hand-eye, as a robot would
        traj = calibration_trajectory(scene, None, poses=calibration, sweep=calibration_sweep, seed=seed)
    with _progress() as prog:
        task = prog.add_task("scanning", total=None)

        def tick(done: int, total: int) -> None:
            prog.update(task, completed=done, total=total)

        return simulate(scene, traj, noise=noise == Noise.lms400, seed=seed, hand_eye=he, passes=passes, spacing=spacing, progress=tick)


def _log_scans(v, log, cloud, hand_eye, chunk: int = 64) -> None:
    """The flange path, the hand-eye, and the scans in chunks: the flange pose and the
    profile every 10 scans, the chunk's points (the growing cloud) on the scan timeline."""
    from .._lamina import Scanner

    v.hand_eye(hand_eye.matrix)
    v.flange_path(log.poses)
    scan = np.asarray(cloud.scan) if cloud.scan is not None else None
    starts = np.searchsorted(scan, np.arange(0, len(log) + chunk, chunk)) if scan is not None else None
    for k, s0 in enumerate(range(0, len(log), chunk)):
        pts = cloud.points[starts[k]:starts[k + 1]] if starts is not None else None
        v.scans(s0, log.ranges[s0:s0 + chunk], log.poses[s0:s0 + chunk], Scanner(), pts)


def _read_input(path: Path, hand_eye: Optional[Path], scanner: Optional[Path] = None):
    """A .carmen log projected, or a cloud file (:func:`lamina.log.read_cloud`)."""
    from ..log import read_cloud

    return read_cloud(path, hand_eye, scanner)
