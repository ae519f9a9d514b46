"""The on-disk layout of a run, and how the Python front writes it.

A run folder (what ``lamina demo`` fills; ``simulate``, ``segment``, ``reconstruct``,
``grasps``, ``pick`` and ``report`` each read or write their part of it)::

    scan.carmen  cloud.ply  cloud.obj  sweep.path  ground_truth.ply   the acquisition
    truth/NN_name.ply                                                 each scene object (simulation)
    segment/     table.ply  object_NN.ply  summary.json  config.toml  ``lamina segment``
    meshes/      object_NN.ply                                        one mesh per object
    closed/      object_NN.ply                                        watertight closings
    parts/object_NN/  labelled.ply  part_NN.ply  reeb.json            each closing's parts
    grasps.json  classes.json                                         grasps, class database
    classified.json  stages.json                                      ``lamina batch``: classes, stage keys
    pick/object_NN/  trajectory.csv  report.json  world.xml           one pick per object
    report.html                                                       ``lamina report``

:class:`Workspace` names these paths (nothing else spells them) and finds what a stage
left there; an object's number comes from its file name, parsed here and only here.

Writers, all or nothing, with the modes any tool would give:

- :func:`write_text_atomic`: a temporary file beside the target, then a rename — a reader
  never sees half a file, and a failure leaves nothing behind;
- :func:`staged`: a stage folder for a command's several outputs, moved into place when
  all are written (and removed, with whatever it holds, when something fails).

Files and folders get the process's umask (0644 / 0755 under the usual 022), as ``touch``
and ``mkdir`` would make them — not the 0600 / 0700 of Python's temporary files.

This module knows where things are, not what they mean: the segmentation's summary and
configuration are interpreted by :mod:`lamina.segmentation`.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from ._errors import InvalidInputError

__all__ = ["Workspace", "ObjectFile", "object_file_name", "object_files", "write_text_atomic", "staged",
           "FILE_MODE", "DIR_MODE"]

_UMASK = os.umask(0o022)   # read once, at import (single-threaded then), and put back
os.umask(_UMASK)
FILE_MODE = 0o666 & ~_UMASK
DIR_MODE = 0o777 & ~_UMASK

_OBJECT = re.compile(r"object_(\d+)\.ply")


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


def object_file_name(number: int) -> str:
    """``object_NN.ply``: how every stage names object ``number``'s file."""
    return f"object_{number:02d}.ply"


@dataclass(frozen=True)
class ObjectFile:
    """An ``object_NN.ply`` in a stage folder: its number NN and its path."""

    number: int
    path: Path

    @property
    def name(self) -> str:
        return self.path.name


def object_files(folder: str | os.PathLike) -> list[ObjectFile]:
    """The ``object_NN.ply`` files of ``folder``, by number (other files are not objects).
    Two files with one number (``object_1.ply``, ``object_01.ply``) are an error."""
    found: dict[int, Path] = {}
    for p in Path(folder).glob("object_*.ply"):
        m = _OBJECT.fullmatch(p.name)
        if m is None:
            continue
        n = int(m.group(1))
        if n in found:
            raise InvalidInputError(f"{folder}: {found[n].name} and {p.name} are both object {n}")
        found[n] = p
    return [ObjectFile(n, found[n]) for n in sorted(found)]


@dataclass(frozen=True)
class Workspace:
    """The paths of one run folder (see the module's layout)."""

    root: Path

    def __init__(self, root: str | os.PathLike) -> None:
        object.__setattr__(self, "root", Path(root))

    # the acquisition
    @property
    def log(self) -> Path:
        return self.root / "scan.carmen"

    @property
    def cloud_ply(self) -> Path:
        return self.root / "cloud.ply"

    @property
    def cloud_obj(self) -> Path:
        return self.root / "cloud.obj"

    @property
    def path(self) -> Path:
        return self.root / "sweep.path"

    @property
    def ground_truth(self) -> Path:
        return self.root / "ground_truth.ply"

    @property
    def truth(self) -> Path:
        return self.root / "truth"

    def truth_file(self, index: int, name: str) -> Path:
        """``truth/NN_name.ply``: scene object ``index``."""
        return self.truth / f"{index:02d}_{name}.ply"

    def truth_files(self) -> list[Path]:
        return sorted(self.truth.glob("*.ply"))

    # the stages
    @property
    def segment(self) -> Path:
        return self.root / "segment"

    @property
    def meshes(self) -> Path:
        return self.root / "meshes"

    @property
    def closed(self) -> Path:
        return self.root / "closed"

    @property
    def parts(self) -> Path:
        return self.root / "parts"

    def parts_dir(self, number: int) -> Path:
        """``parts/object_NN``: the parts of closed object ``number`` (the files of
        ``lamina parts``)."""
        return self.parts / f"object_{number:02d}"

    @property
    def grasps(self) -> Path:
        return self.root / "grasps.json"

    @property
    def classes(self) -> Path:
        return self.root / "classes.json"

    @property
    def classified(self) -> Path:
        """``classified.json``: each closed object's class (``lamina batch``'s classify
        stage: ``lamina classify closed --db DB``'s results)."""
        return self.root / "classified.json"

    @property
    def pick(self) -> Path:
        return self.root / "pick"

    def pick_dir(self, number: int) -> Path:
        """``pick/object_NN``: the pick of object ``number``."""
        return self.pick / f"object_{number:02d}"

    def pick_trajectories(self) -> list[Path]:
        """Every pick's ``trajectory.csv``, by object number."""
        return sorted(self.pick.glob("object_*/trajectory.csv"))

    def pick_reports(self) -> list[Path]:
        return sorted(self.pick.glob("object_*/report.json"))

    @property
    def report(self) -> Path:
        return self.root / "report.html"

    def segment_summary(self) -> Path | None:
        """The segmentation's ``summary.json``: in ``segment/``, or in the folder itself
        (a ``lamina segment --out`` folder); None when neither exists."""
        return next((p for p in (self.segment / "summary.json", self.root / "summary.json") if p.exists()), None)

    def scene_meshes(self) -> list[ObjectFile]:
        """The objects to grasp and pick: ``closed/object_NN.ply`` (as ``lamina demo``
        writes them), else ``object_NN.ply`` in the folder itself."""
        if not self.root.is_dir():
            raise FileNotFoundError(f"{self.root}: not a directory")
        for sub in (self.closed, self.root):
            files = object_files(sub)
            if files:
                return files
        raise FileNotFoundError(f"{self.root}: no closed/object_NN.ply or object_NN.ply meshes")

    def segment_input(self) -> tuple[Path | None, Path | None]:
        """The segmentation's input (log or cloud) and hand-eye file, as its summary
        records them (absolute; a relative path, as older summaries hold, is taken from the
        working directory), each None when not recorded or no longer there."""
        s = self.segment_summary()
        if s is None:
            return None, None
        try:
            d = json.loads(s.read_text())
        except (OSError, ValueError):
            return None, None

        def there(key: str) -> Path | None:
            v = d.get(key) if isinstance(d, dict) else None
            return Path(v) if isinstance(v, str) and v and Path(v).is_file() else None

        return there("input"), there("hand_eye")

    def segment_scanner(self) -> Path | None:
        """The scanner model (TOML) the segmentation's input was projected with, as its
        summary records it; None when not recorded (the default LMS400) or gone."""
        s = self.segment_summary()
        try:
            d = json.loads(s.read_text()) if s is not None else None
        except (OSError, ValueError):
            return None
        v = d.get("scanner") if isinstance(d, dict) else None
        return Path(v) if isinstance(v, str) and v and Path(v).is_file() else None

    def table_z(self) -> float | None:
        """The table's height from the segmentation's summary, if there is one and its
        first plane is level enough to be a table."""
        from .segmentation import table_height

        s = self.segment_summary()
        return None if s is None else table_height(s)
