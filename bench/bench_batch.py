"""Many logs (issue 20): 16 simulated tabletop logs (the built-in tabletop, LMS400 noise,
seeds 1–16) through segment → reconstruct → close → grasps, four ways on this machine:

- the plain sequential loop: the library calls the single commands make, one log after
  another, in this process, on one rayon thread;
- ``lamina batch --engine local`` (a process pool) with ``--workers 2``;
- ``lamina batch --engine ray`` (a local Ray cluster) with ``--workers 1`` and ``2``.

Every run's files are checked against the loop's (the segmentation summaries' stage times
aside). Ray's cost per task: on one worker, the batch's time that no task spent, over its
tasks (and its time less the loop's); and the round trip of an empty task. Writes
bench/out/batch.json.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ["RAYON_NUM_THREADS"] = "1"   # the loop on one core, as each batch task

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from common import machine  # noqa: E402
from lamina.batch import LogSpec, run_batch  # noqa: E402

LOGS = int(os.environ.get("BENCH_BATCH_LOGS", "16"))  # the 16 (fewer: a quick check)


def sequential(logs: list[Path], out: Path) -> float:
    """What `lamina segment`, `reconstruct` (twice) and `grasps` do, log after log."""
    from lamina.grasping import grasps_for_dir, write_json
    from lamina.log import read_cloud
    from lamina.reconstruct import reconstruct_dir
    from lamina.segmentation import segment

    t0 = time.perf_counter()
    for log in logs:
        d = out / log.parent.name
        seg = segment(read_cloud(log), input_name=str(log.resolve()))
        seg.write(d / "segment")
        raw = read_cloud(log)
        reconstruct_dir(d / "segment", d / "meshes", raw, "quadedge", 0.015)
        reconstruct_dir(d / "segment", d / "closed", raw, "watertight", 0.015)
        write_json(grasps_for_dir(d / "closed"), d / "grasps.json")
    return time.perf_counter() - t0


def same_files(a: Path, b: Path) -> bool:
    for p in sorted(b.rglob("*")):
        if not p.is_file():
            continue
        q = a / p.relative_to(b)
        if p.name == "summary.json":
            x, y = json.loads(p.read_text()), json.loads(q.read_text())
            for s in (*x["stages"], *y["stages"]):
                s.pop("seconds")
            if x != y:
                return False
        elif p.read_bytes() != q.read_bytes():
            return False
    return True


def ray_round_trip(n: int = 200) -> float:
    """Seconds per empty task on a local 2-CPU Ray cluster (submitted together, all waited)."""
    import ray

    ray.init(num_cpus=2, include_dashboard=False, logging_level="ERROR", log_to_driver=False)

    @ray.remote(num_cpus=1)
    def nothing(x):
        return x

    ray.get([nothing.remote(i) for i in range(20)])  # the workers are up
    t0 = time.perf_counter()
    ray.get([nothing.remote(i) for i in range(n)])
    per = (time.perf_counter() - t0) / n
    ray.shutdown()
    return per


def main() -> None:
    from lamina.sim import load_scene, simulate

    work = Path(tempfile.mkdtemp(prefix="lamina-bench-batch-"))
    logs = []
    t0 = time.perf_counter()
    for k in range(1, LOGS + 1):
        res = simulate(load_scene("builtin:tabletop"), seed=k)
        res.write(work / "logs" / f"table{k:02d}")
        logs.append(work / "logs" / f"table{k:02d}" / "scan.carmen")
    print(f"{LOGS} tabletop logs simulated in {time.perf_counter() - t0:.0f} s", flush=True)
    specs = [LogSpec(log.parent.name, log) for log in logs]
    stages = ["segment", "reconstruct", "close", "grasps"]
    runs: dict[str, dict] = {}
    t_seq = sequential(logs, work / "seq")
    runs["sequential loop"] = {"seconds": t_seq, "tasks": 0}
    print(f"sequential loop: {t_seq:.1f} s", flush=True)
    for engine, workers in (("local", 2), ("ray", 1), ("ray", 2)):
        name = f"{engine} --workers {workers}"
        out = work / f"{engine}{workers}"
        r = run_batch(specs, out, stages, engine=engine, workers=workers)
        assert not r.failed, r.failed
        ok = all(same_files(out / s.name, work / "seq" / s.name) for s in specs)
        busy = sum(sum(g["seconds"].values()) for g in r.logs)
        moved = [g["bytes_moved"] for g in r.logs]
        runs[name] = {"seconds": r.seconds, "tasks": r.tasks, "task_seconds": busy, "same_files": ok,
                      "to_tasks_mb_per_log": sum(m.get("to_tasks", 0) for m in moved) / len(moved) / 1e6,
                      "from_tasks_mb_per_log": sum(m.get("from_tasks", 0) for m in moved) / len(moved) / 1e6}
        print(f"{name}: {r.seconds:.1f} s, {r.tasks} tasks, speed-up {t_seq / r.seconds:.2f}x, same files: {ok}",
              flush=True)
    sizes = {"log_mb": sum(p.stat().st_size for p in logs) / len(logs) / 1e6,
             "outputs_mb": sum(f.stat().st_size for f in (work / "seq").rglob("*") if f.is_file()) / len(logs) / 1e6}
    per_stage: dict[str, float] = {}
    rec = json.loads((work / "ray1" / "batch.json").read_text())
    for g in rec["logs"]:
        for s, v in g["seconds"].items():
            per_stage[s] = per_stage.get(s, 0.0) + v / len(rec["logs"])
    r1, r2 = runs["ray --workers 1"], runs["ray --workers 2"]
    # Ray's cost per task: on one worker, the batch's time that no task spent (scheduling,
    # the object store, the driver writing and hashing); against the loop too, which
    # reads each log twice and each object's readings twice (the batch once)
    overhead = (r1["seconds"] - r1["task_seconds"]) / r1["tasks"]
    vs_loop = (r1["seconds"] - t_seq) / r1["tasks"]
    trip = ray_round_trip()
    print(f"Ray: speed-up 2 workers over 1 {r1['seconds'] / r2['seconds']:.2f}x, over the loop "
          f"{t_seq / r2['seconds']:.2f}x; cost per task {1e3 * overhead:.0f} ms (1 worker: wall less task time), "
          f"{1e3 * vs_loop:.0f} ms against the loop; empty task {1e3 * trip:.2f} ms")
    print(f"per log: {sizes['log_mb']:.1f} MB log, {sizes['outputs_mb']:.1f} MB written, "
          f"{r2['to_tasks_mb_per_log']:.1f} MB to tasks, {r2['from_tasks_mb_per_log']:.1f} MB back; "
          f"task seconds per log {', '.join(f'{k} {v:.2f}' for k, v in per_stage.items())}")
    out = {"machine": machine(), "logs": LOGS, "stages": stages, "runs": runs, "sizes": sizes,
           "seconds_per_log_by_stage": per_stage, "ray_overhead_per_task_s": overhead,
           "ray_vs_loop_per_task_s": vs_loop,
           "ray_empty_task_s": trip}
    (HERE / "out").mkdir(exist_ok=True)
    (HERE / "out" / "batch.json").write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
