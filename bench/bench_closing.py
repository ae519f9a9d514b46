"""The watertight closing alone on bench_mesh's 22 runs (the same clouds and scoring),
compared row by row with an earlier run: F@2mm, Chamfer-L1 and components, before and
now. The rows go to bench/out/closing.json; "before" is `--before FILE` (a closing.json
kept from a run of the code before a change), else the closing's rows of
bench/out/mesh.json (the last full `bench_mesh.py` run), else nothing.

    .venv/bin/python bench/bench_closing.py                       # ~3 min
    .venv/bin/python bench/bench_closing.py --before old.json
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
from common import machine  # noqa: E402
from lamina import filter as F  # noqa: E402
from lamina.evaluation import evaluate  # noqa: E402
from lamina.reconstruct import smooth, watertight  # noqa: E402


def baseline(argv: list[str]) -> dict:
    """The rows to compare with, by (object, passes): each {"metrics": {...}}."""
    if argv[:1] == ["--before"] and len(argv) == 2:
        rows = json.loads(Path(argv[1]).read_text())["rows"]
    elif argv:
        raise SystemExit("usage: bench_closing.py [--before closing.json]")
    elif (HERE / "out" / "mesh.json").exists():
        rows = [r for r in json.loads((HERE / "out" / "mesh.json").read_text())["rows"]
                if r["method"] == "lamina watertight"]
    else:
        rows = []
    return {(r["object"], r["passes"]): r for r in rows}


def main() -> None:
    old = baseline(sys.argv[1:])
    rows = []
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
                m = {"fscore": r["fscore"], "chamfer_l1": r["chamfer_l1"],
                     "topology": {"components": r["topology"]["components"]}}
                rows.append({"object": name, "passes": passes, "seconds": secs, "metrics": m})
                f2, comps = r["fscore"][1]["f"], r["topology"]["components"]
                one += comps == 1
                o = old.get((name, passes), {}).get("metrics")
                if o is None:
                    print(f"| {name} | {passes} | {f2:.3f} | {1000 * r['chamfer_l1']:.1f} | {comps} | {secs:.2f} |",
                          flush=True)
                    continue
                f2o = o["fscore"][1]["f"]
                diffs.append(f2 - f2o)
                print(f"| {name} | {passes} | {f2:.3f} ({f2o:.3f}) | {1000 * r['chamfer_l1']:.1f} "
                      f"({1000 * o['chamfer_l1']:.1f}) | {comps} ({o['topology']['components']}) | {secs:.2f} |", flush=True)
    (HERE / "out").mkdir(exist_ok=True)
    (HERE / "out" / "closing.json").write_text(json.dumps({"machine": machine(), "rows": rows}, indent=1))
    change = f"F@2mm change: worst {min(diffs):+.3f}, mean {np.mean(diffs):+.3f}; " if diffs else ""
    print(f"\n{change}one component on {one} of {len(rows)}")


if __name__ == "__main__":
    main()
