"""Point-processing benchmark (issue 3): every step and the whole chain, lamina vs
Open3D 0.20, on PCL's real LMS400 data and on a ≥ 1M-point simulated tabletop, one core
and all cores, side by side in one run.

Open3D's thread count is fixed at import (OpenMP), so each (dataset, threads) is run in a
child process with OMP_NUM_THREADS set; lamina's runs in the same child with `threads=`.
Writes bench/out/pipeline.json and prints Markdown tables.

Run: make bench   (or .venv/bin/python bench/bench_pipeline.py)
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).parent
SHARED = Path(os.environ.get("LAMINA_SHARED_DATA", HERE.parent.parent / "shared" / "data"))
CACHE = HERE / "out" / "tabletop_1m.npy"


def dataset(name: str):
    import lamina
    import numpy as np

    if name == "lms400":
        return lamina.Cloud.read(SHARED / "pcl" / "table_scene_lms400_downsampled.pcd").points
    if not CACHE.exists():
        CACHE.parent.mkdir(exist_ok=True)
        scene = lamina.load_scene("builtin:tabletop")
        res = lamina.simulate(scene, seed=0, passes=4, spacing=0.0007)
        np.save(CACHE, res.cloud.points)
    return np.load(CACHE)


def child(name: str, threads: int) -> dict:
    """Runs in a process whose OMP_NUM_THREADS = threads (Open3D)."""
    import lamina
    import numpy as np
    import open3d as o3d
    from lamina import filter as F
    from lamina import segmentation as S

    sys.path.insert(0, str(HERE))
    from common import best_of

    lt = threads  # lamina threads (0 = all)
    pts = dataset(name)
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    n = len(pts)
    rows = []
    rep = 3 if n < 200_000 else 1

    def row(step, params, f_l, f_o, res_l, res_o):
        tl = best_of(f_l, rep)
        to = best_of(f_o, rep)
        rows.append({"step": step, "params": params, "lamina_s": tl, "open3d_s": to, "speedup": to / tl, "lamina": res_l, "open3d": res_o})

    leaf = 0.01
    row("voxel grid", f"leaf {leaf}", lambda: F.voxel_grid(pts, [leaf]), lambda: pc.voxel_down_sample(leaf),
        len(F.voxel_grid(pts, [leaf]).points), len(pc.voxel_down_sample(leaf).points))
    row("statistical outlier", "k 50, 1.0σ", lambda: F.statistical_outlier(pts, 50, 1.0, threads=lt),
        lambda: pc.remove_statistical_outlier(50, 1.0),
        len(F.statistical_outlier(pts, 50, 1.0, threads=lt)[0]), len(pc.remove_statistical_outlier(50, 1.0)[1]))
    row("radius outlier", "r 0.02, 10 points", lambda: F.radius_outlier(pts, 0.02, 10, threads=lt),
        lambda: pc.remove_radius_outlier(10, 0.02),
        len(F.radius_outlier(pts, 0.02, 10, threads=lt)), len(pc.remove_radius_outlier(10, 0.02)[1]))

    def o3d_normals():
        q = o3d.geometry.PointCloud(pc)
        q.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(20))
        return np.asarray(q.normals)

    nl = F.estimate_normals(pts, k=20, threads=lt)[0]
    no = o3d_normals()
    agree = float(np.median(np.abs((nl * no).sum(1))))
    row("normals", "k 20", lambda: F.estimate_normals(pts, k=20, threads=lt), o3d_normals, f"median |n·n'| {agree:.6f}", "")
    it = 1000
    pl = S.ransac_plane(pts, 0.02, iterations=it, threads=lt, seed=1)
    po = pc.segment_plane(0.02, 3, it)
    row("RANSAC plane", f"0.02 m, ≤ {it} it.", lambda: S.ransac_plane(pts, 0.02, iterations=it, threads=lt, seed=1),
        lambda: pc.segment_plane(0.02, 3, it), len(pl[1]), len(po[1]))
    # clusters on what is left after the plane
    rest = np.setdiff1d(np.arange(n), pl[1])
    sub = pts[rest]
    pcs = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(sub))
    cl = S.euclidean_clusters(sub, 0.02, 1)
    lab = np.asarray(pcs.cluster_dbscan(0.02, 1))
    big_l = sorted((len(c) for c in cl), reverse=True)[:5]
    big_o = sorted(np.bincount(lab[lab >= 0]).tolist(), reverse=True)[:5]
    row("Euclidean clusters / DBSCAN(min 1)", "0.02 m", lambda: S.euclidean_clusters(sub, 0.02, 1),
        lambda: pcs.cluster_dbscan(0.02, 1), f"{len(cl)} clusters, largest {big_l}", f"{lab.max() + 1} clusters, largest {big_o}")

    def chain_l():
        seg = lamina.segment(lamina.Cloud(pts), set=["mls.enabled=false", "sor.mean_k=50", "sor.stddev_mul=1.0", "voxel_grid.leaf=0.01",
                                                   "plane.threshold=0.02", "plane.iterations=1000", "prism.enabled=false",
                                                   "cluster.tolerance=0.02", "cluster.min_size=1"], threads=lt)
        return seg

    def chain_o():
        q, _ = pc.remove_statistical_outlier(50, 1.0)
        q = q.voxel_down_sample(0.01)
        _, inl = q.segment_plane(0.02, 3, 1000)
        r = q.select_by_index(inl, invert=True)
        return r.cluster_dbscan(0.02, 1)

    row("whole chain", "SOR → voxel → plane → clusters", chain_l, chain_o, f"{len(chain_l().clusters)} clusters",
        f"{int(np.asarray(chain_o()).max()) + 1} clusters")
    return {"dataset": name, "points": n, "threads": threads, "rows": rows}


def main() -> None:
    if len(sys.argv) == 4 and sys.argv[1] == "--child":
        print(json.dumps(child(sys.argv[2], int(sys.argv[3]))))
        return
    sys.path.insert(0, str(HERE))
    from common import machine

    dataset("tabletop")  # build the cache once
    results = []
    cores = os.cpu_count() or 1
    for name in ("lms400", "tabletop"):
        for threads in (1, cores):
            env = dict(os.environ, OMP_NUM_THREADS=str(threads))
            out = subprocess.run([sys.executable, __file__, "--child", name, str(threads)], env=env, capture_output=True, text=True)
            if out.returncode != 0:
                print(out.stderr, file=sys.stderr)
                raise SystemExit(1)
            results.append(json.loads(out.stdout.strip().splitlines()[-1]))
    (HERE / "out").mkdir(exist_ok=True)
    (HERE / "out" / "pipeline.json").write_text(json.dumps({"machine": machine(), "results": results}, indent=2))
    print(f"machine: {machine()}\n")
    for r in results:
        print(f"### {r['dataset']} ({r['points']} points), {r['threads']} thread(s)\n")
        print("| step | parameters | lamina (s) | Open3D (s) | speed-up | lamina result | Open3D result |")
        print("|---|---|---|---|---|---|---|")
        for x in r["rows"]:
            print(f"| {x['step']} | {x['params']} | {x['lamina_s']:.4f} | {x['open3d_s']:.4f} | {x['speedup']:.2f}× | {x['lamina']} | {x['open3d']} |")
        print()


if __name__ == "__main__":
    main()
