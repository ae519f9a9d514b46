"""The watertight closing alone on bench_mesh's 22 runs (the same clouds and scoring),
compared row by row with the closing's row in bench/out/mesh.json (the last full
`bench_mesh.py` run): F@2mm, Chamfer-L1 and components, before and now.

    .venv/bin/python bench/bench_closing.py            # ~3 min
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "python"))
sys.path.insert(0, str(HERE))
import bench_mesh as B  # noqa: E402
import lamina  # noqa: E402
from lamina import filter as F  # noqa: E402
from lamina.evaluation import evaluate  # noqa: E402
from lamina.reconstruct import smooth, watertight  # noqa: E402


def main() -> None:
    old = {(r["object"], r["passes"]): r for r in json.loads((HERE / "out" / "mesh.json").read_text())["rows"]
           if r["method"] == "lamina watertight"}
    names = B.BUILTIN + [n for n in B.SHARED if (B.MESHES / f"{n}.obj").exists()]
    diffs, one = [], 0
    print("| object | sweeps | F@2mm now (before) | Chamfer-L1 mm now (before) | components now (before) | s |")
    print("|---|---|---|---|---|---|", flush=True)
    with tempfile.TemporaryDirectory() as d:
        for name in names:
            scene = B.scene_for(name, Path(d))
            truth = scene.ground_truth()
            for passes in (1, 2):
                res = lamina.simulate(scene, passes=passes, spacing=0.001, seed=1)
                c = smooth(res.cloud, 0.015)
                normals, _ = F.estimate_normals(c.points, k=20, viewpoints=c.viewpoints)
                ok = np.isfinite(normals).all(axis=1)
                c = lamina.Cloud(points=c.points[ok], viewpoints=c.viewpoints[ok], scan=c.scan[ok], ray=c.ray[ok])
                t0 = time.perf_counter()
                w = watertight(c, floor=0.0)
                secs = time.perf_counter() - t0
                r = evaluate((w.vertices, w.faces), truth, samples=B.SAMPLES, seed=2)
                o = old[(name, passes)]["metrics"]
                f2, f2o = r["fscore"][1]["f"], o["fscore"][1]["f"]
                comps = r["topology"]["components"]
                diffs.append(f2 - f2o)
                one += comps == 1
                print(f"| {name} | {passes} | {f2:.3f} ({f2o:.3f}) | {1000 * r['chamfer_l1']:.1f} "
                      f"({1000 * o['chamfer_l1']:.1f}) | {comps} ({o['topology']['components']}) | {secs:.2f} |", flush=True)
    print(f"\nF@2mm change: worst {min(diffs):+.3f}, mean {np.mean(diffs):+.3f}; one component on {one} of {len(diffs)}")


if __name__ == "__main__":
    main()
