"""Runs every benchmark under bench/ (make bench), each in a process of its own (so one's
memory peak or warm caches do not reach the next), then writes docs/benchmarks.md's
tables from what they wrote to bench/out (bench/tables.py)."""

import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).parent
for script in ["bench_foundation.py", "bench_pipeline.py", "bench_knn.py", "bench_mesh.py", "bench_calib.py",
               "bench_classify.py", "bench_parts.py", "bench_pick.py", "bench_live.py", "bench_rig.py", "bench_active.py",
               "bench_pcl.py", "bench_batch.py"]:
    print(f"## {script}\n", flush=True)
    r = subprocess.run([sys.executable, str(HERE / script)])
    if r.returncode != 0:
        sys.exit(f"{script} failed (exit {r.returncode})")

sys.exit(subprocess.run([sys.executable, str(HERE / "tables.py")]).returncode)
