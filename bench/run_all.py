"""Runs every benchmark under bench/ (make bench)."""

import runpy
from pathlib import Path

for script in ["bench_foundation.py", "bench_pipeline.py", "bench_knn.py", "bench_mesh.py", "bench_calib.py", "bench_classify.py", "bench_pick.py", "bench_live.py", "bench_rig.py"]:
    print(f"## {script}\n", flush=True)
    runpy.run_path(str(Path(__file__).parent / script), run_name="__main__")

# the tables of docs/benchmarks.md, from what the runs above wrote to bench/out
runpy.run_path(str(Path(__file__).parent / "tables.py"), run_name="__main__")
