"""Active scanning benchmark (issue 17): nbv (by gain per arm second, and by gain alone:
"nbv-gain") against today's fixed passes and random valid sweeps, with the same number of
sweeps, on every built-in object alone and on the tabletop, LMS400 noise.

Per run and sweep: the coverage of each object's visible-in-principle surface (samples
within 5 mm of a reading), the arm time so far, the planning time (one core: the whole
benchmark runs with RAYON_NUM_THREADS=1) and the map's memory. After the last sweep, on
the objects alone: the watertight closing of the object's readings (MLS-smoothed as
bench_mesh does) scored against the truth (Chamfer-L1, F@2 mm, F@5 mm), and Open3D's
screened Poisson (depth 8, trimmed at the 5 % density quantile) on the same readings
when Open3D is installed (`make bench`).

    .venv/bin/python bench/bench_active.py        # ~5 min; bench/out/active.json
"""

from __future__ import annotations

import os

os.environ.setdefault("RAYON_NUM_THREADS", "1")  # before the core starts its pool: one core

import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "python"))
sys.path.insert(0, str(HERE))
import lamina  # noqa: E402
from common import machine  # noqa: E402
from lamina import filter as F  # noqa: E402
from lamina.active import active_scan  # noqa: E402
from lamina.evaluation import evaluate  # noqa: E402
from lamina.reconstruct import smooth, watertight  # noqa: E402

OBJECTS = ["doll", "jug", "horse", "table", "t"]
STRATEGIES = ["nbv", "nbv-gain", "fixed", "random"]  # nbv-gain: nbv choosing by gain alone
SWEEPS = 6
SAMPLES = 50_000


def closing_scores(cloud, truth, table_z: float) -> dict:
    """The watertight closing (and Open3D's Poisson, if installed) of the readings above
    the table within 1 cm of the object's true box (what segmentation would cut out),
    scored against the truth."""
    lo, hi = truth[0].min(axis=0) - 0.01, truth[0].max(axis=0) + 0.01
    keep = (cloud.points[:, 2] > table_z + 0.004) & np.all((cloud.points >= lo) & (cloud.points <= hi), axis=1)
    c = lamina.Cloud(points=cloud.points[keep], viewpoints=cloud.viewpoints[keep], scan=cloud.scan[keep],
                     ray=cloud.ray[keep])
    c = smooth(c, 0.015)
    normals, _ = F.estimate_normals(c.points, k=20, viewpoints=c.viewpoints)
    ok = np.isfinite(normals).all(axis=1)
    c = lamina.Cloud(points=c.points[ok], viewpoints=c.viewpoints[ok], scan=c.scan[ok], ray=c.ray[ok])
    out = {}
    w = watertight(c, floor=table_z)
    out["watertight"] = _score(evaluate((w.vertices, w.faces), truth, samples=SAMPLES, seed=2))
    try:
        import open3d as o3d
    except ImportError:
        return out
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(c.points))
    pc.normals = o3d.utility.Vector3dVector(normals[ok])
    mesh, dens = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(pc, depth=8)
    dens = np.asarray(dens)
    mesh.remove_vertices_by_mask(dens < np.quantile(dens, 0.05))
    v, f = np.asarray(mesh.vertices, float), np.asarray(mesh.triangles, np.uint32)
    out["poisson d8"] = _score(evaluate((v, f), truth, samples=SAMPLES, seed=2))
    return out


def _score(r: dict) -> dict:
    fs = {x["tau"]: x["f"] for x in r["fscore"]}
    return {"chamfer_mm": 1000 * r["chamfer_l1"], "f2": fs[0.002], "f5": fs[0.005]}


def run(scene_spec: str, strategy: str, seed: int = 1) -> dict:
    scene = lamina.load_scene(scene_spec)
    t0 = time.perf_counter()
    strat, objective = ("nbv", "gain") if strategy == "nbv-gain" else (strategy, "rate")
    r = active_scan(scene, strategy=strat, sweeps=SWEEPS, seed=seed, objective=objective)
    secs = time.perf_counter() - t0
    arm = np.cumsum([s.arm_seconds for s in r.steps]).tolist()
    row = {"scene": scene_spec, "strategy": strategy, "objects": [n for n, _, _ in scene.objects()],
           "coverage": [s.coverage for s in r.steps], "arm_seconds": arm,
           "plan_seconds": [s.plan_seconds for s in r.steps], "valid": [s.valid for s in r.steps],
           "candidates": [s.candidates for s in r.steps], "memory_bytes": r.map.memory_bytes(),
           "observed_cells": r.map.observed(), "seconds": secs, "visible": r.visible}
    if len(row["objects"]) == 1:
        _, tv, tf = scene.objects()[0]  # the object alone (the scene's truth has the table too)
        row["closing"] = closing_scores(r.cloud, (tv, tf), scene.table_height or 0.0)
    return row


def summary(rows: list[dict]) -> str:
    by = {(r["scene"], r["strategy"]): r for r in rows}
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    out = []
    for strat in ("nbv", "nbv-gain"):
        ahead = total = 0
        reach = []
        for sc in scenes:
            nbv, fixed = by.get((sc, strat)), by.get((sc, "fixed"))
            if nbv is None or fixed is None:
                continue
            for k in range(1, min(len(nbv["coverage"]), len(fixed["coverage"]))):
                total += 1
                ahead += min(nbv["coverage"][k]) > min(fixed["coverage"][k])
            reach.append(min(nbv["coverage"][-1]))
        met = sum(c >= 0.95 for c in reach)
        out.append(f"{strat}: ahead of the fixed passes at {ahead} of {total} (scene, N ≥ 2) points; ≥ 95 % coverage "
                   f"after {SWEEPS} sweeps on {met} of {len(reach)} scenes (worst object per scene: "
                   f"{', '.join(f'{c:.3f}' for c in reach)})")
    plans = [p for r in rows for p in r["plan_seconds"] if p is not None]
    mem = max(r["memory_bytes"] for r in rows)
    out.append(f"planning a sweep {max(plans):.3f} s at most on one core (median {np.median(plans):.3f} s); "
               f"map memory {mem / 1e6:.2f} MB at most")
    return "; ".join(out)


def _fmt(s: dict | None) -> str:
    return "—" if s is None else f"{s['chamfer_mm']:.1f} / {s['f2']:.3f} / {s['f5']:.3f}"


def table(rows: list[dict]) -> str:
    head = ["scene", "strategy"] + [f"N={k + 1}" for k in range(SWEEPS)] + ["arm s", "closing CD mm / F@2 / F@5",
                                                                            "Poisson d8 CD / F@2 / F@5"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cov = [f"{min(c):.3f}" for c in r["coverage"]] + ["—"] * (SWEEPS - len(r["coverage"]))
        cl = r.get("closing", {})
        lines.append("| " + " | ".join([r["scene"], r["strategy"], *cov, f"{r['arm_seconds'][-1]:.0f}",
                                        _fmt(cl.get("watertight")), _fmt(cl.get("poisson d8"))]) + " |")
    return "\n".join(lines)


def main() -> None:
    print(f"machine: {machine()} (RAYON_NUM_THREADS={os.environ['RAYON_NUM_THREADS']})\n", flush=True)
    rows = []
    for name in OBJECTS + ["tabletop"]:
        for strat in STRATEGIES:
            r = run(f"builtin:{name}", strat)
            rows.append(r)
            print(f"{name:9s} {strat:6s} coverage " + " ".join(f"{min(c):.3f}" for c in r["coverage"])
                  + f"  arm {r['arm_seconds'][-1]:.0f} s  ({r['seconds']:.1f} s)"
                  + (f"  closing {r['closing']}" if "closing" in r else ""), flush=True)
    (HERE / "out").mkdir(exist_ok=True)
    (HERE / "out" / "active.json").write_text(json.dumps({"machine": machine(), "rows": rows}, indent=1))
    print("\n" + table(rows) + "\n\n" + summary(rows))


if __name__ == "__main__":
    main()
