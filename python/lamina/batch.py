"""Many logs through the chain: ``lamina batch`` on a process pool or on Ray (issue 20).

Each log runs the stages one run folder holds — ``segment`` (``segment/``),
``reconstruct`` (``meshes/``), ``close`` (``closed/``), ``classify`` (``classified.json``)
and ``grasps`` (``grasps.json``) — into ``OUT/<name>/``, by the very functions the
single commands call, so the files are the bytes ``lamina segment``, ``lamina
reconstruct`` (``--method watertight`` for ``closed/``), ``lamina classify`` and
``lamina grasps`` write one log at a time.

Tasks: one per log for the cloud stages (read the log, segment, the objects' readings),
one per object for meshing, closing, classifying and grasping. What crosses between them
is numpy arrays and plain dicts (never a library object); the workers read their inputs
(the logs, their hand-eye, scanner and configuration files, an earlier run's
``segment/``) by path and return results; only the driver writes, every output staged and
moved in whole (:func:`lamina.workspace.staged`).

Content-addressed: a stage's key is the hash of its inputs' bytes, its parameters, the
key of the stage it reads, and lamina's version. ``OUT/<name>/stages.json`` records each
finished stage's key and its outputs' hashes; a stage whose key and files still match is
skipped, anything else is redone. ``OUT/batch.json`` (rewritten atomically as the
batch goes: readable while it runs) lists every log with its status, error, stage times,
workers and hashes.

Must not: schedule by itself (the engine does), retry bad input (a failing log is
recorded and the others go on; only a task whose worker was lost is sent again), or
write a file that is not staged.
"""

from __future__ import annotations

import dataclasses
import functools
import glob
import hashlib
import json
import os
import pickle
import signal
import socket
import sys
import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ._errors import InvalidInputError, LaminaError
from .workspace import Workspace, object_file_name, object_files, staged, write_text_atomic

__all__ = ["STAGES", "LogSpec", "read_manifest", "specs_for_logs", "stage_plan", "BatchResult", "run_batch",
           "ENGINES", "CLUSTER_EXTRA", "build_database"]

#: The stages, in the order they run.
STAGES = ("segment", "reconstruct", "close", "classify", "grasps")
#: What each stage reads (besides the log's own inputs).
NEEDS = {"segment": (), "reconstruct": ("segment",), "close": ("segment",), "classify": ("close",),
         "grasps": ("close",)}
ENGINES = ("local", "ray")
#: The extra that brings Ray.
CLUSTER_EXTRA = "pip install 'lamina[cluster]'"

#: The meshers' parameters: those ``lamina reconstruct`` uses by default.
MESH_METHOD, MESH_MLS = "quadedge", 0.015
#: ``lamina grasps``' defaults.
GRASP_DEFAULTS: dict[str, Any] = {"friction": 0.4, "per_part": 10, "density": 500.0, "seed": 0}

_LOG_KEYS = {"path", "name", "hand_eye", "scanner", "config", "set", "table_z", "label"}
_DEFAULT_KEYS = _LOG_KEYS - {"path", "name"}


# ---------------------------------------------------------------- what to run
@dataclass(frozen=True)
class LogSpec:
    """One log of a batch and how to run it."""

    name: str
    log: Path
    hand_eye: Path | None = None
    scanner: Path | None = None
    config: Path | None = None
    set: tuple[str, ...] = ()
    table_z: float | None = None     # the grasps' table (default: the segmentation's plane)
    label: str | None = None         # the class of its objects, for ``classify --build-db``


def _is_glob(s: str) -> bool:
    return any(c in s for c in "*?[")


def read_manifest(path: str | os.PathLike) -> list[LogSpec]:
    """The logs a manifest names. TOML: an optional ``[defaults]`` table and ``[[log]]``
    entries, each with ``path`` (a file or a glob, relative to the manifest) and optionally
    ``name`` (not with a glob; default: the file's stem), ``hand_eye``, ``scanner``,
    ``config``, ``set`` (``STAGE.PARAM=VALUE`` overrides of the pipeline), ``table_z`` and
    ``label``; ``[defaults]`` takes the same keys but ``path`` and ``name``. An unknown key,
    a wrong type, a glob that matches nothing or two logs of one name is an error naming
    the file and the entry."""
    from . import _toml as tomllib

    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except ValueError as e:
        raise InvalidInputError(f"{path}: {e}") from None
    here = path.resolve().parent
    unknown = set(doc) - {"defaults", "log"}
    if unknown:
        raise InvalidInputError(f"{path}: unknown table or key {sorted(unknown)[0]!r} (a manifest has [defaults] "
                                "and [[log]] entries)")
    defaults = doc.get("defaults", {})
    if not isinstance(defaults, dict):
        raise InvalidInputError(f"{path}: [defaults] must be a table")
    _check_keys(path, "[defaults]", defaults, _DEFAULT_KEYS)
    logs = doc.get("log", [])
    if not isinstance(logs, list) or not logs:
        raise InvalidInputError(f"{path}: no [[log]] entries")
    specs: list[LogSpec] = []
    for i, entry in enumerate(logs):
        where = f"[[log]] entry {i + 1}"
        if not isinstance(entry, dict):
            raise InvalidInputError(f"{path}: {where} must be a table")
        _check_keys(path, where, entry, _LOG_KEYS)
        if "path" not in entry:
            raise InvalidInputError(f"{path}: {where} has no path")
        merged = {**defaults, **entry}
        pattern = _text(path, where, merged, "path")
        assert pattern is not None
        full = pattern if os.path.isabs(pattern) else os.fspath(here / pattern)
        if _is_glob(pattern):
            if "name" in entry:
                raise InvalidInputError(f"{path}: {where}: name goes with one path, not with the glob {pattern!r}")
            found = sorted(glob.glob(full))
            if not found:
                raise InvalidInputError(f"{path}: {where}: {pattern!r} matches no file")
        else:
            found = [full]
        for f in found:
            specs.append(_spec(path, where, merged, Path(f), here))
    _unique(path, specs)
    return specs


def _check_keys(path: Path, where: str, d: dict, known: set[str]) -> None:
    for k in d:
        if k not in known:
            raise InvalidInputError(f"{path}: {where}: unknown key {k!r} (known: {', '.join(sorted(known))})")


def _text(path: Path, where: str, e: dict, key: str) -> str | None:
    v = e.get(key)
    if v is not None and not isinstance(v, str):
        raise InvalidInputError(f"{path}: {where}: {key} must be a string, got {v!r}")
    return v


def _spec(path: Path, where: str, e: dict, log: Path, here: Path) -> LogSpec:
    def file(key: str) -> Path | None:
        v = _text(path, where, e, key)
        return None if v is None else (Path(v) if os.path.isabs(v) else here / v)

    sets = e.get("set", [])
    if not isinstance(sets, list) or not all(isinstance(s, str) for s in sets):
        raise InvalidInputError(f"{path}: {where}: set must be a list of 'STAGE.PARAM=VALUE' strings")
    tz = e.get("table_z")
    if tz is not None and (isinstance(tz, bool) or not isinstance(tz, (int, float)) or not np.isfinite(tz)):
        raise InvalidInputError(f"{path}: {where}: table_z must be a number (m), got {tz!r}")
    name = _text(path, where, e, "name") or log.stem
    _check_name(f"{path}: {where}", name)
    return LogSpec(name, log, file("hand_eye"), file("scanner"), file("config"), tuple(sets),
                   None if tz is None else float(tz), _text(path, where, e, "label"))


def _check_name(where: str, name: str) -> None:
    if not name or name in (".", "..") or "/" in name or "\\" in name or name.startswith("."):
        raise InvalidInputError(f"{where}: {name!r} cannot name an output folder")


def _unique(where: str | os.PathLike, specs: Sequence[LogSpec]) -> None:
    seen: dict[str, Path] = {}
    for s in specs:
        if s.name in seen:
            raise InvalidInputError(f"{where}: {seen[s.name]} and {s.log} would both write {s.name}/ "
                                    "(give them names in a manifest)")
        seen[s.name] = s.log


def specs_for_logs(logs: Iterable[str | os.PathLike], hand_eye: str | os.PathLike | None = None,
                   scanner: str | os.PathLike | None = None, config: str | os.PathLike | None = None,
                   set: Sequence[str] = ()) -> list[LogSpec]:
    """One :class:`LogSpec` per log given on the command line (named by its stem), all with
    the same hand-eye, scanner and configuration."""
    specs = [LogSpec(Path(p).stem, Path(p), None if hand_eye is None else Path(hand_eye),
                     None if scanner is None else Path(scanner), None if config is None else Path(config), tuple(set))
             for p in logs]
    if not specs:
        raise InvalidInputError("give a manifest or at least one log")
    for s in specs:
        _check_name(str(s.log), s.name)
    _unique("the logs given", specs)
    return specs


def stage_plan(stages: Sequence[str] | None, database: str | os.PathLike | None) -> tuple[str, ...]:
    """The stages to run, in order, with what they read: ``stages`` (default: all; without
    a database, all but ``classify``). ``classify`` needs ``database``."""
    want = list(stages) if stages else [s for s in STAGES if s != "classify" or database is not None]
    for s in want:
        if s not in STAGES:
            raise InvalidInputError(f"unknown stage {s!r} (stages: {', '.join(STAGES)})")
    if "classify" in want and database is None:
        raise InvalidInputError("the classify stage needs a class database (--db; made by `lamina classify --build-db`)")
    need = set(want)
    for s in reversed(STAGES):
        if s in need:
            need.update(NEEDS[s])
    return tuple(s for s in STAGES if s in need)


# ---------------------------------------------------------------- keys and hashes
def file_hash(path: str | os.PathLike) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _key(*parts: Any) -> str:
    return hashlib.sha256(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()


def _inputs(spec: LogSpec) -> dict[str, str]:
    """The hashes of a log's input files (the log, hand-eye, scanner model — given or found
    beside the log — and pipeline configuration)."""
    from .log import scanner_beside

    files = {"log": spec.log, "hand_eye": spec.hand_eye, "scanner": spec.scanner or scanner_beside(spec.log),
             "config": spec.config}
    out = {}
    for k, p in files.items():
        if p is None:
            continue
        try:
            out[k] = file_hash(p)
        except FileNotFoundError:
            raise FileNotFoundError(2, "no such file", os.fspath(p)) from None
    return out


def stage_keys(spec: LogSpec, inputs: dict[str, str], stages: Sequence[str], db_hash: str | None,
               gripper_hash: str | None) -> dict[str, str]:
    """Each stage's key: its inputs' hashes, its parameters, and the key of what it reads."""
    from . import __version__

    keys: dict[str, str] = {}
    keys["segment"] = _key("segment", __version__, inputs, list(spec.set), os.fspath(spec.log.resolve()))
    keys["reconstruct"] = _key("reconstruct", keys["segment"], MESH_METHOD, MESH_MLS)
    keys["close"] = _key("close", keys["segment"], "watertight")
    keys["classify"] = _key("classify", keys["close"], db_hash)
    keys["grasps"] = _key("grasps", keys["close"], gripper_hash, spec.table_z, GRASP_DEFAULTS)
    return {s: keys[s] for s in stages}


# ---------------------------------------------------------------- the workers' tasks
def _who() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def _one_line(e: BaseException) -> str:
    """An expected failure as the one line a log's record keeps."""
    msg = f"{e.filename}: no such file" if isinstance(e, FileNotFoundError) and e.filename else str(e)
    return (msg.splitlines() or [type(e).__name__])[0]


def _what(stage: str, name: str | None) -> str:
    """``stage`` or ``stage object_NN.ply``: what a task did, in a log's error."""
    return stage if name is None else f"{stage} {name}"


def _timed(threads: int, fn: Callable, *args: Any) -> dict:
    """``fn(*args)`` in a worker, timed, with the worker's name; bad input comes back as
    ``{"error": one line}`` (recorded, not retried). ``threads``: the rayon pool's size,
    set before the worker's first parallel call (the pool starts then)."""
    os.environ["RAYON_NUM_THREADS"] = str(threads)
    t0 = time.perf_counter()
    try:
        value = fn(*args)
    except (LaminaError, OSError, ValueError) as e:
        return {"error": _one_line(e), "worker": _who(), "seconds": time.perf_counter() - t0}
    return {"value": value, "worker": _who(), "seconds": time.perf_counter() - t0}


def _arrays(c) -> dict:
    """A cloud as its arrays (what pickles; ``Cloud(**arrays)`` makes it again)."""
    return {f.name: getattr(c, f.name) for f in dataclasses.fields(c) if getattr(c, f.name) is not None}


def _cloud_stage(spec: dict, segment_dir: str | None) -> dict:
    """The cloud stages of one log: its cloud, segmented (``segment_dir`` None: the files of
    ``segment/`` come back as bytes) or as an earlier run's ``segment_dir`` holds it; and
    each object's readings — the log's points within √3 voxel leaves of it, as ``lamina
    reconstruct`` rebuilds them — as arrays."""
    import tempfile

    from .cloud import Cloud
    from .log import read_cloud, scanner_beside
    from .reconstruct import object_readings
    from .segmentation import folder_leaf, segment, table_height

    log = Path(spec["log"])
    scanner = spec["scanner"] or scanner_beside(log)
    cloud = read_cloud(log, spec["hand_eye"], scanner)
    files: dict[str, bytes] | None = None
    if segment_dir is None:
        # absolute, as `lamina segment` records them: later stages find the input again
        seg = segment(cloud, spec["config"], list(spec["set"]), input_name=str(log.resolve()))
        seg.hand_eye = "" if spec["hand_eye"] is None else str(Path(spec["hand_eye"]).resolve())
        seg.scanner = "" if scanner is None else str(Path(scanner).resolve())
        with tempfile.TemporaryDirectory() as tmp:
            seg.write(Path(tmp) / "segment")
            files = {p.name: p.read_bytes() for p in sorted((Path(tmp) / "segment").iterdir())}
        objects = {object_file_name(i): c for i, c in enumerate(seg.clusters)}
        leaf, table_z = seg.leaf, seg.table_z
    else:
        d = Path(segment_dir)
        objects = {f.name: Cloud.read(f.path) for f in object_files(d)}
        leaf, table_z = folder_leaf(d), table_height(d / "summary.json")
    readings = {name: _arrays(object_readings(c, cloud, leaf)) for name, c in objects.items()}
    return {"files": files, "objects": readings, "table_z": table_z}


def _mesh_object(arrays: dict, method: str) -> dict:
    """One object's mesh by ``method`` (``quadedge`` or ``watertight``), as ``lamina
    reconstruct`` makes it."""
    from .cloud import Cloud
    from .reconstruct import reconstruct

    m = reconstruct(Cloud(**arrays), method, MESH_MLS)
    return {"vertices": m.vertices, "faces": m.faces}


def _grasp_object(closed: dict, i: int, gripper: str | None, table_z: float | None) -> dict:
    """Closed object ``i``'s entry of grasps.json, the others its obstacles."""
    from .grasping import object_grasps

    return object_grasps({k: (v["vertices"], v["faces"]) for k, v in closed.items()}, i, gripper, table_z, None,
                         **GRASP_DEFAULTS)


def _classify_object(closed: dict, name: str, examples: list) -> dict:
    """Closed object ``name``'s class (``closed``: the log's closings, or just it)."""
    from .classify import Database, classify

    return classify(closed[name]["vertices"], closed[name]["faces"], Database(examples))


def _describe(path: str, label: str, source: str) -> dict:
    """A class database example of the closed mesh at ``path``."""
    from .classify import descriptor

    m = _mesh_dict(Path(path))
    return {"label": label, "descriptor": descriptor(m["vertices"], m["faces"], 0), "source": source}


def _nbytes(x: Any) -> int:
    """The bytes of the arrays and file contents in ``x`` (what a task's arguments or
    result carry between machines; an object put once counts where it is passed)."""
    if isinstance(x, np.ndarray):
        return int(x.nbytes)
    if isinstance(x, (bytes, bytearray)):
        return len(x)
    if isinstance(x, dict):
        return sum(_nbytes(v) for v in x.values())
    if isinstance(x, (list, tuple)):
        return sum(_nbytes(v) for v in x)
    return 0


def _mesh_dict(path: Path) -> dict:
    from ._lamina import read_mesh

    v, f = read_mesh(os.fspath(path))
    return {"vertices": v, "faces": f}


def _closed_on_disk(ws: Workspace) -> dict[str, dict]:
    """The closings an earlier run left in ``closed/`` (when only what reads them is redone)."""
    return {f.name: _mesh_dict(f.path) for f in object_files(ws.closed)}


# ---------------------------------------------------------------- engines
#: Tries of a task whose worker was lost (a process killed, a node gone) before its log fails.
TRIES = 3


class WorkerLost(LaminaError):
    """A task's worker died under it (not the task's own error)."""


class _Task:
    """A task of the process pool: the call, and once it ended its outcome (``("ok",
    result)`` or ``("raised", exception)``) or why it was lost."""

    __slots__ = ("call", "outcome", "lost")

    def __init__(self, call: tuple) -> None:
        self.call = call
        self.outcome: tuple[str, Any] | None = None
        self.lost: str | None = None

    def done(self) -> bool:
        return self.outcome is not None or self.lost is not None


def _die_with(parent: int) -> None:
    """A pool worker ends when its driver does (Linux: the kernel kills it as its parent
    goes; elsewhere it ends at its next task, when the pipe is found closed)."""
    if sys.platform.startswith("linux"):
        import ctypes

        try:
            ctypes.CDLL(None).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):  # pragma: no cover - no prctl
            pass
    if os.getppid() != parent:  # the driver went before the line above
        os._exit(0)


def _serve(conn: Any, threads: int, parent: int) -> None:
    """A pool worker: runs the tasks the driver sends, one at a time, until it sends None
    or goes. Ctrl-C (sent to the whole process group) ends it quietly: the driver handles
    the interruption."""
    _die_with(parent)
    try:
        while True:
            try:
                data = conn.recv_bytes()
            except (EOFError, OSError):
                return
            try:
                call = pickle.loads(data)
                if call is None:
                    return
                fn, args = call
                out: tuple[str, Any] = ("ok", _timed(threads, fn, *args))
            except Exception as e:  # a bug of the task, or one that does not unpickle here
                out = ("raised", e)
            try:
                conn.send(out)
            except (EOFError, OSError):
                return
            except Exception as e:  # what the task returned or raised does not pickle
                conn.send(("raised", RuntimeError(f"a task's outcome could not be sent back: {e}")))
    except KeyboardInterrupt:
        return


class _Local:
    """Worker processes (spawned) on this machine, each fed one task at a time through its
    own pipe; tasks beyond the idle workers wait in the driver. A worker that dies loses
    only the task it ran (``WorkerLost``, sent again by the driver) and is replaced; the
    others go on. (``concurrent.futures``' pool, used before, breaks as a whole when one
    worker dies, and before Python 3.13 could drop a task or hang at exit while it broke.)
    The driver waits on the workers' pipes and process sentinels together, so a death is
    seen at once, not polled for. Workers die with the driver (Linux)."""

    name = "local"
    #: a pool whose workers die idle more than this many times per worker in a row, with
    #: no task ending in between, stops (the workers cannot start: a broken installation,
    #: no memory)
    IDLE_DEATHS = 3

    def __init__(self, workers: int, threads: int) -> None:
        import multiprocessing

        self.ctx = multiprocessing.get_context("spawn")
        self.threads = threads
        self.slots = workers
        self.dashboard: str | None = None
        self.queue: deque[_Task] = deque()
        self.busy: dict[int, _Task] = {}   # worker index → the task it runs
        self.idle_deaths = 0
        self.workers: list[tuple[Any, Any]] = []   # (process, the driver's end of its pipe)
        for _ in range(workers):
            self.workers.append(self._spawn())

    def _spawn(self) -> tuple[Any, Any]:
        mine, theirs = self.ctx.Pipe()
        p = self.ctx.Process(target=_serve, args=(theirs, self.threads, os.getpid()), daemon=True,
                             name="lamina-batch-worker")
        p.start()
        theirs.close()
        return p, mine

    def put(self, x: Any) -> Any:
        return x

    def submit(self, fn: Callable, *args: Any) -> _Task:
        t = _Task((fn, args))
        self.queue.append(t)
        self._dispatch()
        return t

    def _dispatch(self) -> None:
        """Queued tasks to idle workers, in order."""
        from multiprocessing.reduction import ForkingPickler

        for i in range(len(self.workers)):
            if not self.queue:
                return
            if i in self.busy:
                continue
            if not self.workers[i][0].is_alive():  # died idle, not yet seen by a wait
                self._replace(i)
            conn = self.workers[i][1]
            t = self.queue.popleft()
            try:
                data = ForkingPickler.dumps(t.call)
            except Exception as e:  # a bug: an argument that does not pickle
                t.outcome = ("raised", e)
                continue
            try:
                conn.send_bytes(data)
            except OSError:  # the worker is gone: the task never reached it
                self.queue.appendleft(t)
                self._replace(i)
                continue
            self.busy[i] = t

    def _replace(self, i: int) -> None:
        """Worker ``i`` died: its task (if any) is lost, a new worker takes its place."""
        p, conn = self.workers[i]
        p.join(timeout=5)
        if p.exitcode is None:  # its pipe closed, yet alive: not a worker to keep
            p.kill()
            p.join()
        how = f"killed by signal {-p.exitcode}" if p.exitcode is not None and p.exitcode < 0 else f"exit {p.exitcode}"
        conn.close()
        t = self.busy.pop(i, None)
        if t is not None:
            t.lost = f"a worker process died (pid {p.pid}, {how})"
        else:
            self.idle_deaths += 1
            if self.idle_deaths > self.IDLE_DEATHS * self.slots:
                raise LaminaError(f"the batch's worker processes keep dying before any task (the last: pid {p.pid}, {how})")
        self.workers[i] = self._spawn()

    def _receive(self, i: int) -> None:
        p, conn = self.workers[i]
        try:
            outcome = conn.recv()
        except (EOFError, OSError):  # it died before or while sending
            self._replace(i)
            return
        self.busy.pop(i).outcome = outcome
        self.idle_deaths = 0

    def wait(self, pending: Sequence[_Task]) -> list[_Task]:
        from multiprocessing.connection import wait

        while True:
            self._dispatch()
            done = [t for t in pending if t.done()]
            if done:
                return done
            if not self.busy:  # pragma: no cover - nothing runs that could end them
                raise LaminaError("internal error: waiting on tasks the pool does not hold")
            conns = {self.workers[i][1]: i for i in self.busy}
            ends = {p.sentinel: (i, p) for i, (p, _) in enumerate(self.workers)}
            ready = wait([*conns, *ends])
            for r in ready:
                if r in conns:
                    self._receive(conns[r])
            for r in ready:
                if r in ends:
                    i, p = ends[r]
                    if self.workers[i][0] is p:  # not already replaced above
                        if i in self.busy:  # died with its result unsent, or sent: read it first
                            self._receive(i)
                        if self.workers[i][0] is p:
                            self._replace(i)

    def result(self, handle: _Task) -> dict:
        if handle.lost is not None:
            raise WorkerLost(handle.lost)
        assert handle.outcome is not None
        kind, value = handle.outcome
        if kind == "raised":
            raise value
        return value

    def close(self, cancel: bool = False) -> None:
        """Ends the workers: at once (``cancel``), or once each has had its stop."""
        self.queue.clear()
        for p, conn in self.workers:
            if cancel:
                p.kill()
            else:
                try:
                    conn.send(None)
                except OSError:
                    pass
        for p, conn in self.workers:
            p.join(timeout=10)
            if p.exitcode is None:
                p.kill()
                p.join()
            conn.close()
        self.workers = []


class _Ray:
    """Ray tasks: a local cluster of ``workers`` CPUs (``address`` None), or the cluster
    at ``address`` (``auto``: the one ``ray start`` runs here). A task lost with its worker
    is retried three times; one that raised is not."""

    name = "ray"

    def __init__(self, workers: int, threads: int, address: str | None) -> None:
        ray = self.ray = _need_ray()
        self.threads = threads
        quiet = {"logging_level": "ERROR", "log_to_driver": False}
        if address is None:
            ctx = ray.init(num_cpus=workers, include_dashboard=False, **quiet)
        else:
            ctx = ray.init(address=address, **quiet)
        url = getattr(ctx, "dashboard_url", None)
        self.dashboard = f"http://{url}" if url else None
        self.slots = max(1, int(ray.cluster_resources().get("CPU", workers)) // threads)
        self.task = ray.remote(num_cpus=threads, max_retries=TRIES, retry_exceptions=False)(_timed)

    def put(self, x: Any) -> Any:
        return self.ray.put(x)

    def submit(self, fn: Callable, *args: Any) -> Any:
        return self.task.remote(self.threads, fn, *args)

    def wait(self, pending: Sequence[Any]) -> list[Any]:
        done, _ = self.ray.wait(list(pending), num_returns=1)
        return done

    def result(self, handle: Any) -> dict:
        try:
            return self.ray.get(handle)
        except self.ray.exceptions.RayError as e:  # lost past Ray's own retries
            raise WorkerLost(f"a Ray task failed: {(str(e).splitlines() or ['?'])[0]}") from None

    def close(self, cancel: bool = False) -> None:
        self.ray.shutdown()


def _need_ray():
    try:
        import ray
    except ImportError:
        raise InvalidInputError(f"--engine ray needs Ray: {CLUSTER_EXTRA}") from None
    return ray


def _check_engine(engine: str, workers: int, threads: int, address: str | None) -> None:
    """The engine's options, checked before anything is written."""
    if engine not in ENGINES:
        raise InvalidInputError(f"unknown engine {engine!r} (engines: {', '.join(ENGINES)})")
    if workers < 1 or threads < 1:
        raise InvalidInputError("--workers and --threads must be ≥ 1")
    if engine == "local" and address is not None:
        raise InvalidInputError("--address goes with --engine ray")
    if engine == "ray":
        _need_ray()


def _engine(engine: str, workers: int, threads: int, address: str | None):
    """The engine, once :func:`_check_engine` has passed its options."""
    return _Local(workers, threads) if engine == "local" else _Ray(workers, threads, address or None)


# ---------------------------------------------------------------- the record on disk
def _output(ws: Workspace, stage: str) -> Path:
    """Where a stage's outputs are in a log's folder (the workspace names them)."""
    return {"segment": ws.segment, "reconstruct": ws.meshes, "close": ws.closed, "classify": ws.classified,
            "grasps": ws.grasps}[stage]


def _output_hashes(ws: Workspace, stage: str) -> dict[str, str] | None:
    """The hashes of a stage's outputs (a folder's files, or one file) by their path in
    the log's folder; None when absent."""
    p = _output(ws, stage)
    files = sorted(f for f in p.iterdir() if f.is_file()) if p.is_dir() else [p] if p.is_file() else None
    return None if files is None else {f.relative_to(ws.root).as_posix(): file_hash(f) for f in files}


def _valid(ws: Workspace, record: dict, stage: str, key: str) -> bool:
    """Whether the stage's outputs are there, made with ``key``, and unchanged since."""
    r = record.get(stage)
    if not isinstance(r, dict) or r.get("key") != key or not isinstance(r.get("outputs"), dict):
        return False
    try:
        return _output_hashes(ws, stage) == r["outputs"]
    except OSError:
        return False


@contextmanager
def _lock(out: Path) -> Iterator[None]:
    """One batch at a time into ``out`` (``out/.batch.lock``); the stage folders and
    temporary files a killed batch left behind (``.lamina-*``, ``.NAME.*.tmp``) are
    removed under it."""
    import fcntl
    import shutil

    fh = open(out / ".batch.lock", "w")
    try:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise InvalidInputError(f"{out}: another lamina batch is writing there") from None
        for pattern in ("*/.lamina-*", "*/*/.lamina-*"):
            for stale in out.glob(pattern):
                shutil.rmtree(stale, ignore_errors=True)
        for pattern in (".*.tmp", "*/.*.tmp", "*/*/.*.tmp"):
            for stale in out.glob(pattern):
                stale.unlink(missing_ok=True)
        yield
    finally:
        fh.close()


def _earlier_failures(out: Path) -> dict[str, tuple[dict, str]]:
    """The logs the last batch into ``out`` recorded as failed: name → (keys, error)."""
    try:
        rows = json.loads((out / "batch.json").read_text())["logs"]
        return {r["name"]: (r["keys"], r["error"]) for r in rows if r.get("status") == "failed" and r.get("keys")}
    except (OSError, ValueError, KeyError, TypeError):
        return {}


def _read_record(root: Path) -> dict:
    try:
        d = json.loads((root / "stages.json").read_text())
        return d.get("stages", {}) if isinstance(d, dict) and isinstance(d.get("stages"), dict) else {}
    except (OSError, ValueError):
        return {}


# ---------------------------------------------------------------- the driver
@dataclass
class _Log:
    spec: LogSpec
    ws: Workspace
    keys: dict[str, str] = field(default_factory=dict)
    inputs: dict[str, str] = field(default_factory=dict)
    todo: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    status: str = "pending"
    error: str | None = None
    record: dict = field(default_factory=dict)                   # stages.json's stages
    seconds: dict[str, float] = field(default_factory=dict)
    workers: dict[str, list[str]] = field(default_factory=dict)
    open_tasks: int = 0
    table_z: float | None = None                                 # the segmentation's plane
    names: list[str] = field(default_factory=list)               # the objects, in order
    found: dict[str, dict[str, Any]] = field(default_factory=dict)  # stage → name → result
    moved: dict[str, int] = field(default_factory=dict)          # array and file bytes to and from tasks

    @property
    def grasp_table_z(self) -> float | None:
        """The table the grasps avoid: the manifest's, else the segmentation's plane."""
        return self.spec.table_z if self.spec.table_z is not None else self.table_z

    def release(self) -> None:
        """Drops the arrays of a log that has ended (the driver keeps only its record)."""
        self.found = {}

    def row(self) -> dict:
        outputs = {k: v for s in self.record.values() if isinstance(s, dict)
                   for k, v in (s.get("outputs") or {}).items()}
        return {"name": self.spec.name, "log": os.fspath(self.spec.log), "label": self.spec.label,
                "status": self.status, "error": self.error, "stages_run": list(self.todo),
                "stages_skipped": list(self.skipped), "seconds": {k: round(v, 4) for k, v in self.seconds.items()},
                "bytes_moved": dict(self.moved),
                "workers": self.workers, "keys": self.keys, "inputs": self.inputs, "outputs": outputs}


@dataclass
class BatchResult:
    """What :func:`run_batch` did: ``logs`` as ``batch.json`` lists them."""

    out: Path
    logs: list[dict]
    engine: str
    workers: int
    seconds: float
    tasks: int = 0
    dashboard: str | None = None

    @property
    def failed(self) -> list[dict]:
        return [g for g in self.logs if g["status"] == "failed"]


class _Driver:
    """Submits each log's tasks as what they read is ready, writes each stage's outputs
    when its last task is in, and keeps ``batch.json`` current."""

    def __init__(self, logs: list[_Log], out: Path, plan: tuple[str, ...], engine: str, workers: int,
                 database: str | os.PathLike | None, db_examples: list | None, gripper: str | None,
                 progress: Callable[[int, int], None] | None) -> None:
        self.logs, self.out, self.plan = logs, out, plan
        self.engine_name, self.workers = engine, workers
        self.database, self.db_examples, self.gripper = database, db_examples, gripper
        self.progress = progress
        self.eng: Any = None
        self.db_ref: Any = None
        # handle → (log, stage, object, the task, its arguments, tries so far)
        self.pending: dict[Any, tuple[_Log, str, str | None, Callable, tuple, int]] = {}
        self.total = self.done = 0
        self.t0 = time.perf_counter()
        self.last_write, self.write_cost = -1e9, 0.0
        self.flying: dict[int, _Log] = {}   # the logs started and not yet ended
        self.resent = 0                     # tasks sent again after a lost worker

    # -- the record
    def write_batch(self, force: bool = False) -> None:
        """``batch.json`` anew — at once when ``force``, else when the last write is older
        than ten times what it took (at least 1 s): a large batch's record is not
        rewritten after every task."""
        from . import __version__

        now = time.perf_counter()
        if not force and now - self.last_write < max(1.0, 10.0 * self.write_cost):
            return

        statuses = ("pending", "running", "done", "failed", "interrupted")
        doc = {"format": "lamina batch 1", "lamina": __version__, "engine": self.engine_name,
               "workers": self.workers, "dashboard": None if self.eng is None else self.eng.dashboard,
               "stages": list(self.plan), "tasks_done": self.done, "tasks_submitted": self.total,
               "tasks_resent": self.resent,
               "elapsed_s": round(time.perf_counter() - self.t0, 3),
               "counts": {s: sum(g.status == s for g in self.logs) for s in statuses},
               "logs": [g.row() for g in self.logs]}
        write_text_atomic(self.out / "batch.json", json.dumps(doc, indent=1))
        self.last_write, self.write_cost = time.perf_counter(), time.perf_counter() - now

    def recorded(self, g: _Log, stage: str) -> None:
        g.record[stage] = {"key": g.keys[stage], "outputs": _output_hashes(g.ws, stage)}
        write_text_atomic(g.ws.root / "stages.json",
                          json.dumps({"log": os.fspath(g.spec.log), "stages": g.record}, indent=1))

    # -- tasks
    def submit(self, g: _Log, stage: str, name: str | None, fn: Callable, *args: Any, tries: int = 0) -> None:
        self.pending[self.eng.submit(fn, *args)] = (g, stage, name, fn, args, tries)
        if not tries:
            g.moved["to_tasks"] = g.moved.get("to_tasks", 0) + _nbytes(args)
        g.open_tasks += 1
        self.total += 1

    def start(self, g: _Log) -> None:
        g.status = "running"
        if any(s in g.todo for s in ("segment", "reconstruct", "close")):
            s = g.spec
            spec = {"log": os.fspath(s.log), "hand_eye": None if s.hand_eye is None else os.fspath(s.hand_eye),
                    "scanner": None if s.scanner is None else os.fspath(s.scanner),
                    "config": None if s.config is None else os.fspath(s.config), "set": list(s.set)}
            self.submit(g, "segment", None, _cloud_stage, spec, None if "segment" in g.todo else os.fspath(g.ws.segment))
        else:  # only what reads the closings is redone: from the files
            g.table_z = g.ws.table_z()
            self.closed_ready(g, _closed_on_disk(g.ws))

    def cloud_done(self, g: _Log, value: dict) -> None:
        objects = value["objects"]
        g.table_z, g.names = value["table_z"], list(objects)
        if value["files"] is not None:
            with staged(g.ws.root, into={"segment": g.ws.segment}) as st:
                (st / "segment").mkdir()
                for fname, data in value["files"].items():
                    (st / "segment" / fname).write_bytes(data)
            self.recorded(g, "segment")
        # each object's readings put once (Ray: in the object store, for both meshers)
        readings = {name: self.eng.put(arrays) for name, arrays in objects.items()}
        if any(readings[n] is not objects[n] for n in g.names):
            g.moved["to_tasks"] = g.moved.get("to_tasks", 0) + _nbytes(objects)
        for stage, method in (("reconstruct", MESH_METHOD), ("close", "watertight")):
            if stage in g.todo:
                g.found[stage] = {}
                for name in g.names:
                    self.submit(g, stage, name, _mesh_object, readings[name], method)
                if not g.names:
                    self.meshes_done(g, stage)
        if "close" in self.plan and "close" not in g.todo:
            self.closed_ready(g, _closed_on_disk(g.ws))

    def meshes_done(self, g: _Log, stage: str) -> None:
        from .reconstruct import Mesh, write_meshes

        found = g.found.pop(stage)  # written: the driver keeps no copy
        write_meshes({n: Mesh(found[n]["vertices"], found[n]["faces"]) for n in g.names},
                     g.ws.meshes if stage == "reconstruct" else g.ws.closed)
        self.recorded(g, stage)
        if stage == "close":
            self.closed_ready(g, {n: found[n] for n in g.names})

    def closed_ready(self, g: _Log, closed: dict[str, dict]) -> None:
        g.names = list(closed)
        shared = self.eng.put(closed) if {"grasps", "classify"} & set(g.todo) else closed
        if shared is not closed:  # in the object store once, fetched once per node
            g.moved["to_tasks"] = g.moved.get("to_tasks", 0) + _nbytes(closed)
        if "grasps" in g.todo:
            g.found["grasps"] = {}
            for i, name in enumerate(closed):
                self.submit(g, "grasps", name, _grasp_object, shared, i, self.gripper, g.grasp_table_z)
            if not closed:
                self.grasps_done(g)
        if "classify" in g.todo:
            g.found["classify"] = {}
            if self.db_ref is None:
                self.db_ref = self.eng.put(self.db_examples)
            for name, m in closed.items():
                # Ray: the shared closings; a pool: only this one (it is pickled per task)
                one = shared if shared is not closed else {name: m}
                self.submit(g, "classify", name, _classify_object, one, name, self.db_ref)
            if not closed:
                self.classify_done(g)

    def grasps_done(self, g: _Log) -> None:
        from .grasping import grasps_document, write_json

        doc = grasps_document(g.grasp_table_z, [g.found["grasps"][n] for n in g.names])
        with staged(g.ws.root, into={"grasps.json": g.ws.grasps}) as st:
            write_json(doc, st / "grasps.json")
        self.recorded(g, "grasps")

    def classify_done(self, g: _Log) -> None:
        assert self.database is not None
        doc = {"database": os.fspath(Path(self.database).resolve()),
               "results": [{"file": n, **g.found["classify"][n]} for n in g.names]}
        with staged(g.ws.root, into={"classified.json": g.ws.classified}) as st:
            write_text_atomic(st / "classified.json", json.dumps(doc, indent=1))
        self.recorded(g, "classify")

    def absorb(self, g: _Log, stage: str, name: str | None, value: Any) -> None:
        if stage == "segment":
            self.cloud_done(g, value)
            return
        assert name is not None
        g.found[stage][name] = value
        if len(g.found[stage]) < len(g.names):
            return
        if stage in ("reconstruct", "close"):
            self.meshes_done(g, stage)
        elif stage == "grasps":
            self.grasps_done(g)
        else:
            self.classify_done(g)

    def lost(self, g: _Log, stage: str, name: str | None, fn: Callable, args: tuple, tries: int,
             e: WorkerLost) -> dict | None:
        """A task whose worker died: sent again, up to :data:`TRIES` tries, after which its
        log fails with the reason (returned as the task's error); None when sent again.
        Only the dead worker's task is lost (the process pool replaces the worker, Ray
        its own), so a task that kills every worker it meets fails its log alone."""
        if tries + 1 >= TRIES:
            return {"error": f"{e} (tried {TRIES} times)", "worker": "?", "seconds": 0.0}
        self.resent += 1
        self.total -= 1
        self.submit(g, stage, name, fn, *args, tries=tries + 1)
        return None

    def land(self, g: _Log) -> None:
        """A log out of flight once it has ended and none of its tasks is out: its arrays
        dropped, its place in the window free."""
        if g.open_tasks == 0 and g.status != "running" and id(g) in self.flying:
            del self.flying[id(g)]
            g.release()

    def settle(self, g: _Log) -> None:
        if g.status == "running" and g.open_tasks == 0:
            complete = all(g.record.get(s, {}).get("key") == g.keys[s] for s in g.todo)
            g.status, g.error = ("done", None) if complete else ("failed", g.error or "stopped before its stages ended")

    def fail(self, g: _Log, msg: str) -> None:
        if g.status != "failed":
            g.status, g.error = "failed", msg

    def run(self, engine: Callable[[], Any], on_ready: Callable[[str | None], None] | None) -> None:
        self.write_batch(force=True)
        queue = [g for g in self.logs if g.status == "pending"]
        if not queue:
            return
        self.eng = engine()
        if on_ready is not None:
            on_ready(self.eng.dashboard)
        # logs in flight at once: enough to keep every slot busy while one log's objects
        # wait for its cloud stage, few enough that the driver holds only their arrays
        window = 2 * max(1, self.eng.slots)
        queue.reverse()

        def fill() -> None:
            while queue and len(self.flying) < window:
                g = queue.pop()
                self.flying[id(g)] = g
                self.guarded(g, "segment", functools.partial(self.start, g))
                self.land(g)

        try:
            fill()
            self.write_batch()
            while self.pending or queue:
                if not self.pending:  # every log in flight has ended: on to the queue
                    for g in list(self.flying.values()):
                        self.settle(g)
                        self.land(g)
                    fill()   # each pass starts or ends at least one queued log
                    continue
                for h in self.eng.wait(list(self.pending)):
                    g, stage, name, fn, args, tries = self.pending.pop(h)
                    g.open_tasks -= 1
                    try:
                        r = self.eng.result(h)
                    except WorkerLost as e:
                        r = self.lost(g, stage, name, fn, args, tries, e)
                        if r is None:
                            continue
                    self.done += 1
                    if self.progress is not None:
                        self.progress(self.done, self.total + len(queue))
                    g.seconds[stage] = g.seconds.get(stage, 0.0) + r["seconds"]
                    g.moved["from_tasks"] = g.moved.get("from_tasks", 0) + _nbytes(r.get("value"))
                    who = g.workers.setdefault(stage, [])
                    if r["worker"] not in who:
                        who.append(r["worker"])
                    if g.status == "running":
                        if "error" in r:
                            self.fail(g, f"{_what(stage, name)}: {r['error']}")
                        else:
                            self.guarded(g, stage, functools.partial(self.absorb, g, stage, name, r["value"]))
                    self.settle(g)
                    self.land(g)
                    fill()
                    self.write_batch()
        except BaseException:
            for g in self.logs:
                if g.status in ("running", "pending"):
                    g.status, g.error = "interrupted", "interrupted: a rerun resumes it"
            self.write_batch(force=True)
            self.eng.close(cancel=True)
            raise
        self.eng.close()
        self.write_batch(force=True)

    def guarded(self, g: _Log, stage: str, step: Callable[[], None]) -> None:
        """A driver step of log ``g``; bad input (an unreadable earlier output) fails the log."""
        try:
            step()
        except (LaminaError, OSError, ValueError) as e:
            self.fail(g, f"{stage}: {e}")
        self.settle(g)


def run_batch(specs: Sequence[LogSpec], out: str | os.PathLike, stages: Sequence[str] | None = None, *,
              engine: str = "local", workers: int = 1, threads: int = 1, address: str | None = None,
              database: str | os.PathLike | None = None, gripper: str | os.PathLike | None = None,
              retry_failed: bool = False, progress: Callable[[int, int], None] | None = None,
              on_ready: Callable[[str | None], None] | None = None) -> BatchResult:
    """Runs ``stages`` (:func:`stage_plan`) of every log into ``out/<name>/`` on ``engine``
    (``local``: a pool of ``workers`` processes; ``ray``: a local Ray cluster of ``workers``
    CPUs, or the cluster at ``address``), ``threads`` rayon threads per task. ``database``:
    the class database for ``classify``; ``gripper``: a gripper TOML for ``grasps``.
    ``progress(done, total)`` counts tasks; ``on_ready(dashboard)`` once the engine is up.
    A log whose input is bad is recorded ``failed`` with its one-line error and the others
    go on; a rerun leaves it failed without running it while its inputs and the
    parameters stay the same (``retry_failed`` runs it again). On Ctrl-C the batch stops
    (``batch.json`` says where; a rerun resumes)."""
    plan = stage_plan(stages, database)
    _check_engine(engine, workers, threads, address)
    _unique("the batch", specs)
    out = Path(out)
    db_examples, db_hash = None, None
    if "classify" in plan:
        from .classify import Database

        assert database is not None
        db_examples, db_hash = Database.load(database).examples, file_hash(database)
    gtext, g_hash = (Path(gripper).read_text(), file_hash(gripper)) if gripper is not None else (None, None)
    out.mkdir(parents=True, exist_ok=True)
    with _lock(out):
        logs = [_Log(s, Workspace(out / s.name)) for s in specs]
        earlier = _earlier_failures(out) if not retry_failed else {}
        for g in logs:
            try:
                g.inputs = _inputs(g.spec)
            except OSError as e:
                g.status, g.error = "failed", _one_line(e)
                continue
            g.keys = stage_keys(g.spec, g.inputs, plan, db_hash, g_hash)
            g.record = _read_record(g.ws.root)
            if earlier.get(g.spec.name, ({}, ""))[0] == g.keys:  # the same inputs failed before: they fail again
                g.status, g.error = "failed", earlier[g.spec.name][1]
                continue
            valid = {s for s in plan if _valid(g.ws, g.record, s, g.keys[s])}
            for s in plan:  # a stage is redone when it changed or what it reads is redone
                if s not in valid or any(n in g.todo for n in NEEDS[s]):
                    g.todo.append(s)
            g.skipped = [s for s in plan if s not in g.todo]
            if not g.todo:
                g.status = "done"
        d = _Driver(logs, out, plan, engine, workers, database, db_examples, gtext, progress)
        d.run(lambda: _engine(engine, workers, threads, address), on_ready)
    return BatchResult(out, [g.row() for g in logs], engine, workers, time.perf_counter() - d.t0, d.done,
                       None if d.eng is None else d.eng.dashboard)


# ---------------------------------------------------------------- the class database
def build_database(batch_dirs: Sequence[str | os.PathLike], *, engine: str = "local", workers: int = 1,
                   threads: int = 1, address: str | None = None,
                   progress: Callable[[int, int], None] | None = None):
    """A class database from batches' outputs: for every finished log with a ``label``
    (the manifest's, recorded in ``batch.json``), its largest closed object (by enclosed
    volume: a labelled log scans one object, and the segmentation may split off a small
    piece of it) as an example of that label. The objects are described in parallel, one
    task each. Returns the :class:`lamina.classify.Database`."""
    from .classify import Database

    jobs: list[tuple[str, str, str, Path]] = []   # (log key, label, source, closed mesh)
    for d in batch_dirs:
        d = Path(d)
        bj = d / "batch.json"
        if not bj.is_file():
            raise FileNotFoundError(2, "no such file (is it a `lamina batch` output?)", os.fspath(bj))
        try:
            rows = json.loads(bj.read_text())["logs"]
            labelled = [(r["name"], r["label"]) for r in rows if r.get("status") == "done" and r.get("label")]
        except (ValueError, KeyError, TypeError) as e:
            raise InvalidInputError(f"{bj}: not a lamina batch record ({e})") from None
        for name, label in labelled:
            for f in object_files(d / name / "closed"):
                jobs.append((f"{d}/{name}", label, f"{name}/closed/{f.name}", f.path))
    if not jobs:
        raise InvalidInputError("no labelled closed objects in the batches given (label the logs in the manifest)")
    _check_engine(engine, workers, threads, address)
    eng = _engine(engine, workers, threads, address)
    found: dict[int, dict] = {}
    try:
        handles = {eng.submit(_describe, os.fspath(p), label, src): k for k, (_, label, src, p) in enumerate(jobs)}
        pending = list(handles)
        while pending:
            for h in eng.wait(pending):
                pending.remove(h)
                r = eng.result(h)
                if "error" in r:
                    raise InvalidInputError(f"{jobs[handles[h]][2]}: {r['error']}")
                found[handles[h]] = r["value"]
                if progress is not None:
                    progress(len(found), len(jobs))
    finally:
        eng.close()
    best: dict[str, int] = {}
    for k, (log, *_rest) in enumerate(jobs):
        if log not in best or found[k]["descriptor"]["size"][4] > found[best[log]]["descriptor"]["size"][4]:
            best[log] = k
    return Database([found[k] for k in sorted(best.values())])
