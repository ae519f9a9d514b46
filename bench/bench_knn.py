"""Table 5.1 of the thesis, reproduced and beaten: k = 10 neighbours of every point, one
core, side by side in one process — lamina's proximity graph, the thesis's graph (Alg.
4.8–4.10 as written), kiddo 5 (Rust, ImmutableKdTree), scipy's cKDTree and Open3D's
KDTreeFlann (Python, single worker).

Rows: the five built-in objects alone (no table), two trajectories each, with LMS400
noise; a multi-pass tabletop of ≥ 1M points; the real LMS400 outliers of
table_scene_lms400_sor_outliers_3881.pcd in their sweep order (no scan ids).
Recall: share of the exact 10-NN found (truth from scipy, an independent exact search;
a neighbour counts when within 1e-9 m of the true 10th distance), mean and worst query.

Timings are the best of 3 runs (1 on the 1.1M row). Run with ``make bench`` (it builds lamina with the ``bench`` feature, which adds kiddo).
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import lamina  # noqa: E402
from common import machine  # noqa: E402
from lamina import _lamina  # noqa: E402
from lamina.cloud import Cloud  # noqa: E402
from lamina.neighbors import graph_from_cloud, thesis_graph_from_cloud  # noqa: E402

K = 10
OBJECTS = ["doll", "jug", "horse", "table", "t"]
# trajectory 1: one thesis sweep, scans 0.25 mm apart; trajectory 2: two passes, 0.4 mm
TRAJECTORIES = {1: dict(passes=1, spacing=0.00025), 2: dict(passes=2, spacing=0.0004)}
SHARED = HERE.parent.parent / "shared" / "data" / "pcl" / "table_scene_lms400_sor_outliers_3881.pcd"


def object_cloud(name: str, passes: int, spacing: float) -> Cloud:
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "scene.toml"
        p.write_text(f'[[object]]\nbuiltin = "{name}"\nposition = [0.0, 0.9]\n')
        scene = lamina.load_scene(str(p))
        return lamina.simulate(scene, seed=1, passes=passes, spacing=spacing).cloud


def tabletop_cloud() -> Cloud:
    return lamina.simulate(lamina.load_scene("builtin:tabletop"), seed=0, passes=4, spacing=0.0007).cloud


def recall(dist: np.ndarray, truth10: np.ndarray) -> tuple[float, float]:
    per = (dist <= truth10[:, None] + 1e-9).mean(axis=1)
    return float(per.mean()), float(per.min())


REPEAT = 3  # best of 3 (1 on rows above 500 000 points)


def timed(fn, repeat: int = 1):
    """(result, best wall time of `repeat` runs)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = fn()
        best = min(best, time.perf_counter() - t0)
    return r, best


def row(name: str, cloud: Cloud) -> dict:
    import open3d as o3d
    from scipy.spatial import cKDTree

    pts = np.ascontiguousarray(cloud.points, dtype=np.float64)
    n = len(pts)
    rep = REPEAT if n <= 500_000 else 1
    out = {"experiment": name, "points": n, "scans": None if cloud.scan is None else int(len(np.unique(cloud.scan))),
           "repeat": rep}
    # truth and scipy
    tree, tb = timed(lambda: cKDTree(pts), rep)
    (sd, _), tq = timed(lambda: tree.query(pts, k=K + 1, workers=1), rep)
    truth10 = sd[:, K]
    out["scipy"] = {"build_s": tb, "query_us": 1e6 * tq / n}
    # lamina's graph
    g, tb = timed(lambda: graph_from_cloud(cloud), rep)
    (gi, gd), tq = timed(lambda: g.knn_all(K, 1), rep)
    m, w = recall(gd, truth10)
    out["graph"] = {"build_s": tb, "insert_us": 1e6 * tb / n, "query_us": 1e6 * tq / n, "recall": m, "worst": w,
                    "bytes_per_point": g.memory_bytes() / n, "cell_m": g.cell}
    # the thesis's graph (a cloud without scans is one long "scan")
    c2 = cloud if cloud.scan is not None else Cloud(points=pts, scan=np.zeros(n, np.uint32))
    t, tb = timed(lambda: thesis_graph_from_cloud(c2), rep)
    (ti, td), tq = timed(lambda: t.knn_all(K, 1), rep)
    m, w = recall(td, truth10)
    out["thesis"] = {"build_s": tb, "insert_us": 1e6 * tb / n, "query_us": 1e6 * tq / n, "recall": m, "worst": w,
                     "bytes_per_point": t.memory_bytes() / n, "global_searches": t.global_searches}
    # kiddo (Rust loop, one thread)
    runs = [_lamina.kiddo_knn(pts, K) for _ in range(rep)]
    kb, kq = min(r[0] for r in runs), min(r[1] for r in runs)
    ki, kd = runs[0][2]
    out["kiddo"] = {"build_s": kb, "query_us": 1e6 * kq / n, "recall": recall(kd, truth10)[0]}
    # Open3D KDTreeFlann, one query per call from Python
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    ft, tb = timed(lambda: o3d.geometry.KDTreeFlann(pc), rep)
    sample = np.arange(0, n, max(1, n // 200_000))

    def o3d_loop():
        for i in sample:
            ft.search_knn_vector_3d(pts[i], K + 1)

    def bare_loop():
        for i in sample:
            pts[i]

    _, tq = timed(o3d_loop, rep)
    _, loop = timed(bare_loop, rep)
    out["open3d"] = {"build_s": tb, "query_us": 1e6 * tq / len(sample), "python_loop_us": 1e6 * loop / len(sample)}
    return out


def fmt(rows: list[dict]) -> str:
    head = ("| experiment | points | graph recall (worst) | graph µs | thesis recall (worst) | thesis µs | kiddo µs | "
            "scipy µs | Open3D µs | graph / kiddo | graph insert µs/pt | kiddo build µs/pt | graph B/pt |")
    lines = [head, "|" + "---|" * 13]
    for r in rows:
        g, t, k, s, o = r["graph"], r["thesis"], r["kiddo"], r["scipy"], r["open3d"]
        lines.append(
            f"| {r['experiment']} | {r['points']} | {100 * g['recall']:.2f}% ({100 * g['worst']:.0f}%) | {g['query_us']:.2f} | "
            f"{100 * t['recall']:.1f}% ({100 * t['worst']:.0f}%) | {t['query_us']:.2f} | {k['query_us']:.2f} | "
            f"{s['query_us']:.2f} | {o['query_us']:.2f} | {g['query_us'] / k['query_us']:.2f} | {g['insert_us']:.2f} | "
            f"{1e6 * k['build_s'] / r['points']:.2f} | {g['bytes_per_point']:.1f} |")
    return "\n".join(lines)


def main() -> None:
    if not hasattr(_lamina, "kiddo_knn"):
        sys.exit("bench_knn needs lamina built with the bench feature: run `make bench`")
    print(f"machine: {machine()}\n", flush=True)
    rows = []
    for name in OBJECTS:
        for j, kw in TRAJECTORIES.items():
            rows.append(row(f"{name.capitalize() if name != 't' else 'T'}{j}", object_cloud(name, **kw)))
            print(fmt(rows[-1:]).splitlines()[-1], flush=True)
    rows.append(row("Tabletop, 4 passes", tabletop_cloud()))
    print(fmt(rows[-1:]).splitlines()[-1], flush=True)
    if SHARED.exists():
        rows.append(row("LMS400 outliers 3881 (real, file order)", lamina.read_pcd(str(SHARED))[0]))
        print(fmt(rows[-1:]).splitlines()[-1], flush=True)
    print("\n" + fmt(rows))
    (HERE / "out").mkdir(exist_ok=True)
    (HERE / "out" / "knn.json").write_text(json.dumps({"machine": machine(), "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
