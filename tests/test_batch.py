"""``lamina batch`` (issue 20): many logs on a process pool and on a local Ray cluster give
the very files the single commands write one log at a time; a broken log is reported with
its one-line error while the others finish; a rerun does no work and redoes only what
changed; a batch killed halfway resumes to the same files; the class database is built
from a batch's labelled logs."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import json_result, run_cli
from lamina.classify import Database, descriptor

LOGS = (("jug", "builtin:jug", 1), ("t", "builtin:t", 2), ("doll", "builtin:doll", 3))
STAGES = ["segment", "reconstruct", "close", "classify", "grasps"]


@pytest.fixture(scope="module")
def logs(tmp_path_factory) -> Path:
    """Three short simulated logs, one broken, a manifest naming them (with labels), and a
    class database made from the scenes' true objects."""
    from lamina.sim import load_scene, simulate

    d = tmp_path_factory.mktemp("batch")
    db = Database()
    for name, scene, seed in LOGS:
        res = simulate(load_scene(scene), spacing=0.004, seed=seed)
        res.write(d / name)
        for n, v, f in load_scene(scene).objects():
            db.add(n, v, f, f"truth {n}")
    (d / "broken").mkdir()
    (d / "broken" / "scan.carmen").write_text("FLASER 3 1.0 1.0\n")
    db.save(d / "classes.json")
    entries = "".join(f'[[log]]\npath = "{n}/scan.carmen"\nname = "{n}"\nlabel = "{n}"\n\n' for n, _, _ in LOGS)
    (d / "batch.toml").write_text(entries + '[[log]]\npath = "broken/scan.carmen"\nname = "broken"\n')
    return d


@pytest.fixture(scope="module")
def single(logs) -> Path:
    """Each good log run stage by stage with the single commands (every core)."""
    out = logs / "single"
    db = logs / "classes.json"
    for name, _, _ in LOGS:
        o = out / name
        for args in (["segment", str(logs / name / "scan.carmen"), "--out", str(o / "segment")],
                     ["reconstruct", str(o / "segment"), "--out", str(o / "meshes")],
                     ["reconstruct", str(o / "segment"), "--method", "watertight", "--out", str(o / "closed")],
                     ["grasps", str(o / "closed"), "--out", str(o / "grasps.json")]):
            r = run_cli("-q", *args)
            assert r.returncode == 0, r.stderr
        r = run_cli("classify", str(o / "closed"), "--db", str(db), "--json")
        (o / "classified.json").write_text(json.dumps(json_result(r, "classify")["results"]))
    return out


def _without_times(summary: bytes) -> dict:
    d = json.loads(summary)
    for s in d["stages"]:
        s.pop("seconds")
    return d


def assert_same_as_single(batch_dir: Path, single_dir: Path) -> None:
    """Every file of the single runs, byte for byte — but the segmentation summary's stage
    times (which no two runs share) and classified.json, whose results must equal what
    ``lamina classify --json`` printed."""
    for name, _, _ in LOGS:
        a, b = batch_dir / name, single_dir / name
        files = sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file())
        assert len(files) >= 8
        for rel in files:
            x, y = (a / rel).read_bytes(), (b / rel).read_bytes()
            if rel == Path("segment/summary.json"):
                assert _without_times(x) == _without_times(y), (name, rel)
            elif rel == Path("classified.json"):
                got = json.loads(x)
                assert got["results"] == json.loads(y), (name, rel)
                assert got["database"] == str((single_dir.parent / "classes.json").resolve())
            else:
                assert x == y, (name, rel)
        # nothing else but the batch's own record
        extra = {p.relative_to(a) for p in a.rglob("*") if p.is_file()} - set(files)
        assert extra == {Path("stages.json")}, (name, extra)


def _batch(*args: str, timeout: float = 240):
    return run_cli("batch", *args, "--json", timeout=timeout)


def test_local_batch_equals_single_runs_reruns_nothing_and_redoes_what_changed(logs, single, tmp_path):
    out = tmp_path / "out"
    db = str(logs / "classes.json")
    r = _batch(str(logs / "batch.toml"), "--out", str(out), "--workers", "2", "--db", db)
    assert r.returncode == 3, r.stderr  # ran, one log failed
    res = json_result(r, "batch")
    by = {g["name"]: g for g in res["logs"]}
    assert [by[n]["status"] for n, _, _ in LOGS] == ["done"] * 3
    assert by["broken"]["status"] == "failed"
    err = by["broken"]["error"]
    assert "\n" not in err and f"{logs / 'broken' / 'scan.carmen'}:1:" in err, err
    assert not (out / "broken").exists()  # nothing of it written
    assert_same_as_single(out, single)
    record = json.loads((out / "batch.json").read_text())
    assert record["counts"] == {"pending": 0, "running": 0, "done": 3, "failed": 1, "interrupted": 0}
    jug = next(g for g in record["logs"] if g["name"] == "jug")
    from lamina.batch import file_hash

    assert jug["inputs"]["log"] == file_hash(logs / "jug" / "scan.carmen")
    assert jug["outputs"]["grasps.json"] == file_hash(out / "jug" / "grasps.json")
    assert set(jug["workers"]) == set(STAGES) and all(jug["seconds"][s] > 0 for s in STAGES)

    # a rerun does no work: every stage is skipped, the broken log stays failed unrun
    r = _batch(str(logs / "batch.toml"), "--out", str(out), "--workers", "2", "--db", db)
    res = json_result(r, "batch")
    assert r.returncode == 3 and res["tasks"] == 0
    assert all(g["stages_run"] == [] for g in res["logs"])
    assert [g["stages_skipped"] for g in res["logs"][:3]] == [STAGES] * 3

    # a lost output is redone, and only it; a changed parameter redoes that log's chain
    (out / "jug" / "grasps.json").unlink()
    m = (logs / "batch.toml").read_text().replace('name = "t"\n', 'name = "t"\nset = ["voxel_grid.leaf=0.004"]\n')
    (tmp_path / "changed.toml").write_text(m.replace('path = "', f'path = "{logs}/'))
    r = _batch(str(tmp_path / "changed.toml"), "--out", str(out), "--workers", "2", "--db", db)
    by = {g["name"]: g for g in json_result(r, "batch")["logs"]}
    assert by["jug"]["stages_run"] == ["grasps"] and by["doll"]["stages_run"] == []
    assert by["t"]["stages_run"] == STAGES
    assert (out / "jug" / "grasps.json").read_bytes() == (single / "jug" / "grasps.json").read_bytes()
    assert "leaf = 0.004" in (out / "t" / "segment" / "config.toml").read_text()

    # the class database from the batch: each labelled log's largest closing
    r = run_cli("classify", "--db", str(tmp_path / "db.json"), "--build-db", "--from", str(out), "--workers", "2",
                "--json")
    assert r.returncode == 0, r.stderr
    built = Database.load(tmp_path / "db.json")
    assert sorted(e["label"] for e in built.examples) == sorted(n for n, _, _ in LOGS)
    from lamina._lamina import mesh_mass_properties, read_mesh

    for e in built.examples:
        meshes = [read_mesh(str(p)) for p in sorted((out / e["label"] / "closed").glob("object_*.ply"))]
        largest = max(meshes, key=lambda m: abs(mesh_mass_properties(*m)[0]))
        want = descriptor(*largest, seed=0)
        assert np.allclose(e["descriptor"]["mu"], want["mu"]) and np.allclose(e["descriptor"]["size"], want["size"])


def test_ray_batch_on_a_local_cluster_equals_single_runs(logs, single, tmp_path):
    pytest.importorskip("ray", reason="the cluster extra (make build installs it)")
    out = tmp_path / "ray"
    r = _batch(str(logs / "batch.toml"), "--out", str(out), "--engine", "ray", "--workers", "2",
               "--db", str(logs / "classes.json"))
    assert r.returncode == 3, r.stderr
    res = json_result(r, "batch")
    assert res["engine"] == "ray"
    assert {g["name"]: g["status"] for g in res["logs"]} == {"jug": "done", "t": "done", "doll": "done",
                                                             "broken": "failed"}
    assert_same_as_single(out, single)
    # the tasks ran in Ray's worker processes, not in the driver
    record = json.loads((out / "batch.json").read_text())
    workers = {w for g in record["logs"][:3] for ws in g["workers"].values() for w in ws}
    assert len(workers) >= 2


def test_a_batch_killed_halfway_resumes_to_the_same_files(logs, single, tmp_path):
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "lamina", "-q", "batch", str(logs / "batch.toml"), "--out", str(out),
           "--workers", "1", "--db", str(logs / "classes.json")]
    p = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 180
        while time.monotonic() < deadline:  # until the first log is done and the second begun
            try:
                rec = json.loads((out / "batch.json").read_text())
            except (OSError, ValueError):
                rec = None
            if rec and rec["counts"]["done"] >= 1 and any(len(g["outputs"]) for g in rec["logs"][1:]):
                break
            assert p.poll() is None, "the batch ended before it could be killed"
            time.sleep(0.05)
        else:
            pytest.fail("the batch did not get halfway in 180 s")
    finally:
        os.killpg(p.pid, signal.SIGKILL)
        p.wait()
    rec = json.loads((out / "batch.json").read_text())
    assert rec["counts"]["done"] < 3  # killed before the end
    r = _batch(str(logs / "batch.toml"), "--out", str(out), "--workers", "1", "--db", str(logs / "classes.json"))
    res = json_result(r, "batch")
    assert r.returncode == 3 and [g["status"] for g in res["logs"]] == ["done", "done", "done", "failed"]
    assert res["logs"][0]["stages_run"] == []  # what was done is not redone
    assert_same_as_single(out, single)
    assert not list(out.rglob(".lamina-*")) and not list(out.rglob("*.tmp"))


def test_manifest_errors_name_the_file_and_the_entry(logs, tmp_path):
    def fails(text: str, *more: str) -> str:
        m = tmp_path / "m.toml"
        m.write_text(text)
        r = run_cli("batch", str(m), "--out", str(tmp_path / "o"), *more)
        assert r.returncode == 1, r.stderr
        assert not (tmp_path / "o").exists()  # nothing written
        return r.stderr

    assert "m.toml: [[log]] entry 1: unknown key 'hand_eyes'" in fails(
        f'[[log]]\npath = "{logs}/jug/scan.carmen"\nhand_eyes = "x.toml"\n')
    assert "matches no file" in fails('[[log]]\npath = "nowhere/*.carmen"\n')
    assert "would both write scan/" in fails(f'[[log]]\npath = "{logs}/jug/scan.carmen"\n[[log]]\npath = "{logs}/t/scan.carmen"\n')
    assert "line 1" in fails("[[log]\n")
    assert "table_z must be a number" in fails(f'[[log]]\npath = "{logs}/jug/scan.carmen"\ntable_z = "low"\n')
    assert "the classify stage needs a class database" in fails(f'[[log]]\npath = "{logs}/jug/scan.carmen"\n',
                                                                "--stages", "classify")


def test_engine_ray_without_ray_names_the_extra(logs, tmp_path):
    code = ("import sys; sys.modules['ray'] = None; sys.argv = ['lamina', 'batch', sys.argv[1], '--out', sys.argv[2], "
            "'--engine', 'ray']; from lamina.cli import main; main()")
    r = subprocess.run([sys.executable, "-c", code, str(logs / "jug" / "scan.carmen"), str(tmp_path / "o")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and "pip install 'lamina[cluster]'" in r.stderr, r.stderr
    assert not (tmp_path / "o").exists()


def _stat(pid: int) -> list[str] | None:
    """The fields of /proc/PID/stat after the command's name (None once it is gone)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None


def _pool_workers(pid: int) -> list[int]:
    """The worker processes a batch's process pool spawned (children of ``pid``)."""
    found = []
    for p in Path("/proc").iterdir():
        if not p.name.isdigit():
            continue
        f = _stat(int(p.name))
        try:
            cmd = (p / "cmdline").read_bytes()
        except OSError:
            continue
        if f is not None and int(f[1]) == pid and b"spawn_main" in cmd:
            found.append(int(p.name))
    return found


def _cpu_ticks(pid: int) -> int:
    """A process's user + system time, in clock ticks (0 once it is gone)."""
    f = _stat(pid)
    return 0 if f is None else int(f[11]) + int(f[12])


def _gone(pid: int) -> bool:
    f = _stat(pid)
    return f is None or f[0] == "Z"


def test_a_dead_worker_loses_only_its_task_and_is_replaced():
    """The process pool: a worker killed while it runs a task loses that task (WorkerLost,
    reported at once, not after a timeout) while the other worker's task ends as if
    nothing happened; a worker killed while idle is replaced, and the tasks sent after
    either death run on the new workers; the pool keeps its two workers."""
    from lamina.batch import WorkerLost, _Local

    eng = _Local(2, 1)
    try:
        first = eng.submit(os.getpid)
        assert eng.wait([first]) == [first]
        assert eng.result(first)["value"] in _pool_workers(os.getpid())
        slow, other = eng.submit(time.sleep, 60), eng.submit(time.sleep, 1.5)
        victim = next(eng.workers[i][0].pid for i, t in eng.busy.items() if t is slow)
        os.kill(victim, signal.SIGKILL)
        t0 = time.monotonic()
        assert eng.wait([slow, other]) == [slow]
        assert time.monotonic() - t0 < 10
        with pytest.raises(WorkerLost, match=f"died \\(pid {victim}, killed by signal 9\\)"):
            eng.result(slow)
        assert eng.wait([other]) == [other] and eng.result(other)["value"] is None
        pids = _pool_workers(os.getpid())
        assert len(pids) == 2 and victim not in pids
        idle = pids[0]
        proc = next(p for p, _ in eng.workers if p.pid == idle)
        os.kill(idle, signal.SIGKILL)   # idle: nothing of it pending
        # dead once every thread of it is (its second thread, numpy's, outlives the main one by a
        # moment, and until then its pipe is open): when it can be reaped
        deadline = time.monotonic() + 30
        while proc.is_alive() and time.monotonic() < deadline:
            time.sleep(0.01)
        tasks = [eng.submit(os.getpid) for _ in range(6)]
        left, ran = list(tasks), set()
        while left:
            for t in eng.wait(left):
                left.remove(t)
                ran.add(eng.result(t)["value"])
        now = set(_pool_workers(os.getpid()))
        assert ran <= now and idle not in now and len(now) == 2
    finally:
        eng.close(cancel=True)


def test_a_task_that_does_not_unpickle_in_the_worker_raises_and_the_worker_goes_on():
    """A task's arguments that pickle in the driver but fail to load in the worker (here
    a value that rebuilds as int("x")) come back as the task's exception — not a worker
    death, retried three times — and the same worker runs the next task."""
    from lamina.batch import _Local

    class Bad:
        def __reduce__(self):
            return (int, ("x",))

    eng = _Local(1, 1)
    try:
        first = eng.submit(os.getpid)
        assert eng.wait([first]) == [first]
        pid = eng.result(first)["value"]
        bad = eng.submit(len, Bad())
        assert eng.wait([bad]) == [bad]
        with pytest.raises(ValueError, match="invalid literal"):
            eng.result(bad)
        again = eng.submit(os.getpid)
        assert eng.wait([again]) == [again] and eng.result(again)["value"] == pid
    finally:
        eng.close(cancel=True)


def test_pool_workers_die_with_their_driver():
    """A driver killed with a task out: its worker goes with it (not left to finish the
    task for nobody)."""
    code = ("import os, sys, time\n"
            "from lamina.batch import _Local\n"
            "eng = _Local(1, 1)\n"
            "t = eng.submit(time.sleep, 120)\n"
            "print(eng.workers[0][0].pid, flush=True)\n"
            "time.sleep(120)\n")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, start_new_session=True)
    try:
        worker = int(p.stdout.readline())
        assert not _gone(worker)
        os.kill(p.pid, signal.SIGKILL)
        p.wait(timeout=30)
        deadline = time.monotonic() + 30
        while not _gone(worker) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert _gone(worker), "the worker outlived its driver by 30 s"
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
        try:
            os.killpg(p.pid, signal.SIGKILL)  # the worker, if the test failed
        except ProcessLookupError:
            pass
        p.wait()


def test_a_killed_worker_is_replaced_and_its_tasks_run_again(logs, single, tmp_path):
    out = tmp_path / "lost"
    cmd = [sys.executable, "-m", "lamina", "-q", "batch", str(logs / "batch.toml"), "--out", str(out),
           "--workers", "2", "--db", str(logs / "classes.json"), "--json"]
    p = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        killed = None
        while killed is None and time.monotonic() < deadline:  # a worker, once the first stage is in
            try:
                rec = json.loads((out / "batch.json").read_text())
            except (OSError, ValueError):
                rec = None
            if rec and rec["tasks_done"] >= 1 and rec["counts"]["done"] == 0:
                before = {w: _cpu_ticks(w) for w in _pool_workers(p.pid)}
                time.sleep(0.2)
                busy = [w for w, t in before.items() if _cpu_ticks(w) > t]  # running a task
                if busy:
                    killed = busy[0]
                    os.kill(killed, signal.SIGKILL)
            assert p.poll() is None, "the batch ended before a worker could be killed"
            time.sleep(0.02)
        assert killed is not None, "no worker to kill in 120 s"
        stdout, stderr = p.communicate(timeout=240)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
    assert p.returncode == 3, stderr
    res = json.loads(stdout)
    assert [g["status"] for g in res["logs"]] == ["done", "done", "done", "failed"]
    assert_same_as_single(out, single)
    assert json.loads((out / "batch.json").read_text())["tasks_resent"] >= 1
