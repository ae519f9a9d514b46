"""Meshing benchmark (issue 5): lamina's scan-grid mesher and viewpoint triangulation against Open3D 0.20's screened
Poisson (depth 8 and 10, trimmed at the 5 % density quantile) and ball pivoting (radii
1, 2, 4 × the mean point spacing), all on the same simulated LMS400 cloud (noise on,
projected by lamina's MLS, r = 1.5 cm, as the pipeline does) with the same normals
(lamina's PCA normals, k = 20, toward each point's viewpoint), scored by
lamina.evaluation against the ground-truth mesh (50 000 samples each way), side by side
in one run; lamina's watertight closing (signed distance from the rays, the table top at
z = 0 as its floor) beside them. Objects: the five built-ins and the six meshes of ../shared/data/meshes scaled
to 20 cm; one sweep and two passes.

Run: ``make bench`` (or ``.venv/bin/python bench/bench_mesh.py``); raw results in
bench/out/mesh.json.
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
from lamina import filter as F  # noqa: E402
from lamina.evaluation import evaluate  # noqa: E402
from lamina.reconstruct import proximity, quad_edge, scan_grid, smooth, watertight  # noqa: E402

MESHES = HERE.parent.parent / "shared" / "data" / "meshes"
BUILTIN = ["doll", "jug", "horse", "table", "t"]
SHARED = ["bunny", "spot", "bob_tri", "fandisk", "teapot", "ycb_mustard_bottle"]
SAMPLES = 50_000


def scene_for(name: str, d: Path) -> lamina.Scene:
    p = d / f"{name}.toml"
    if name in BUILTIN:
        p.write_text(f'[[object]]\nbuiltin = "{name}"\nposition = [0.0, 0.9]\n')
    else:
        p.write_text(f'[[object]]\nmesh = "{MESHES / (name + ".obj")}"\nfit = 0.2\nposition = [0.0, 0.9]\n')
    return lamina.load_scene(str(p))


def o3d_mesh(m):
    return np.asarray(m.vertices, dtype=np.float64), np.asarray(m.triangles, dtype=np.uint32)


def run_methods(cloud, normals):
    import open3d as o3d

    out = {}
    t0 = time.perf_counter()
    m = scan_grid(cloud)
    out["lamina scan-grid"] = ((m.vertices, m.faces), time.perf_counter() - t0)
    t0 = time.perf_counter()
    q = quad_edge(cloud)
    out["lamina quad-edge"] = ((q.vertices, q.faces), time.perf_counter() - t0)
    if q.info["passes"] > 1:  # the same without zippering the seams, to show what it does
        t0 = time.perf_counter()
        qo = quad_edge(cloud, zip=False)
        out["lamina quad-edge, seams open"] = ((qo.vertices, qo.faces), time.perf_counter() - t0)
    t0 = time.perf_counter()
    pm = proximity(cloud)
    out["lamina proximity"] = ((pm.vertices, pm.faces), time.perf_counter() - t0)
    t0 = time.perf_counter()
    w = watertight(cloud, floor=0.0)  # the objects stand on z = 0
    out["lamina watertight"] = ((w.vertices, w.faces), time.perf_counter() - t0)
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cloud.points))
    pc.normals = o3d.utility.Vector3dVector(normals)
    for depth in (8, 10):
        t0 = time.perf_counter()
        mesh, dens = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(pc, depth=depth)
        dens = np.asarray(dens)
        mesh.remove_vertices_by_mask(dens < np.quantile(dens, 0.05))
        out[f"Open3D Poisson d{depth}"] = (o3d_mesh(mesh), time.perf_counter() - t0)
    t0 = time.perf_counter()
    s = float(np.mean(pc.compute_nearest_neighbor_distance()))
    bpa = o3d.geometry.TriangleMesh.create_from_point_cloud_ball_pivoting(pc, o3d.utility.DoubleVector([s, 2 * s, 4 * s]))
    out["Open3D ball pivoting"] = (o3d_mesh(bpa), time.perf_counter() - t0)
    return out


def main() -> None:
    print(f"machine: {machine()}\n", flush=True)
    rows = []
    names = BUILTIN + ([n for n in SHARED if (MESHES / f"{n}.obj").exists()])
    head = "| object | sweep | points | method | Chamfer-L1 mm | Hausdorff mm | F@1 | F@2 | F@5 | normals | edge-manifold | oriented | watertight | s |"
    print(head + "\n|" + "---|" * 14, flush=True)
    with tempfile.TemporaryDirectory() as d:
        for name in names:
            scene = scene_for(name, Path(d))
            truth = scene.ground_truth()
            for passes in (1, 2):
                res = lamina.simulate(scene, passes=passes, spacing=0.001, seed=1)
                c = smooth(res.cloud, 0.015)  # the pipeline's MLS, for every method
                normals, _ = F.estimate_normals(c.points, k=20, viewpoints=c.viewpoints)
                ok = np.isfinite(normals).all(axis=1)
                c = lamina.Cloud(points=c.points[ok], viewpoints=c.viewpoints[ok], scan=c.scan[ok], ray=c.ray[ok])
                for method, ((v, f), secs) in run_methods(c, normals[ok]).items():
                    if len(f) == 0:
                        r = None
                    else:
                        r = evaluate((v, f), truth, samples=SAMPLES, seed=2)
                    row = {"object": name, "passes": passes, "points": len(c), "method": method, "seconds": secs,
                           "triangles": int(len(f)), "metrics": r}
                    rows.append(row)
                    if r is None:
                        print(f"| {name} | {passes} | {len(c)} | {method} | (no triangles) |||||||||  {secs:.2f} |", flush=True)
                        continue
                    t = r["topology"]
                    fs = [x["f"] for x in r["fscore"]]
                    print(f"| {name} | {passes} | {len(c)} | {method} | {1000 * r['chamfer_l1']:.2f} | {1000 * r['hausdorff']:.1f} | "
                          f"{fs[0]:.3f} | {fs[1]:.3f} | {fs[2]:.3f} | {r['normal_consistency']:.3f} | {t['edge_manifold']} | "
                          f"{t['oriented']} | {t['watertight']} | {secs:.2f} |", flush=True)
    (HERE / "out").mkdir(exist_ok=True)
    (HERE / "out" / "mesh.json").write_text(json.dumps({"machine": machine(), "rows": rows}, indent=1, default=float))
    print("\n" + summary(rows))


ORDER = ["lamina scan-grid", "lamina quad-edge", "lamina proximity", "lamina watertight", "Open3D Poisson d8",
         "Open3D Poisson d10", "Open3D ball pivoting"]


def summary(rows: list) -> str:
    """The table of docs/benchmarks.md and the issue's targets, from the rows of one run."""
    runs: dict = {}
    for r in rows:
        runs.setdefault((r["object"], r["passes"], r["points"]), {})[r["method"]] = r

    def f2(r):
        return r["metrics"]["fscore"][1]["f"] if r and r["metrics"] else 0.0

    def cd(r):
        return f"{1000 * r['metrics']['chamfer_l1']:.1f}" if r and r["metrics"] else "–"

    out = ["| object | sweeps | points | F@2mm: scan-grid / quad-edge / proximity / watertight / Poisson d8 / d10 / BPA "
           "| Chamfer-L1 mm: same order | s: scan-grid / quad-edge / proximity / watertight / d10 / BPA |",
           "|---|---|---|---|---|---|"]
    wins_p = wins_b = 0
    best_of: dict = {}
    for (obj, passes, n), m in runs.items():
        get = [m.get(k) for k in ORDER]
        secs = [m.get(k, {}).get("seconds", float("nan")) for k in ORDER[:4] + ORDER[5:]]
        out.append(f"| {obj} | {passes} | {n} | " + " / ".join(f"{f2(r):.3f}" for r in get) + " | "
                   + " / ".join(cd(r) for r in get) + " | " + " / ".join(f"{x:.3f}" for x in secs) + " |")
        lam = {k: f2(m.get(k)) for k in ORDER[:4]}
        best = max(lam, key=lam.get)
        best_of[best] = best_of.get(best, 0) + 1
        wins_p += lam[best] >= max(f2(m.get(ORDER[4])), f2(m.get(ORDER[5])))
        wins_b += lam[best] >= f2(m.get(ORDER[6]))
    mean_cd = {k: 1000 * np.mean([m[k]["metrics"]["chamfer_l1"] for m in runs.values() if m.get(k) and m[k]["metrics"]])
               for k in ORDER}
    zips = [(m["lamina quad-edge"], m["lamina quad-edge, seams open"]) for m in runs.values() if "lamina quad-edge, seams open" in m]
    out += ["", f"best lamina F@2mm ≥ Poisson (d8 and d10) on {wins_p} of {len(runs)} runs, ≥ ball pivoting on {wins_b}; "
            f"best method: {best_of}",
            "mean Chamfer-L1 mm: " + ", ".join(f"{k} {v:.1f}" for k, v in mean_cd.items())]
    if zips:
        out.append("multi-pass quad-edge, zippered vs seams open: components "
                   f"{np.mean([z['metrics']['topology']['components'] for z, _ in zips]):.1f} vs "
                   f"{np.mean([o['metrics']['topology']['components'] for _, o in zips]):.1f}, boundary loops "
                   f"{np.mean([z['metrics']['topology']['boundary_loops'] for z, _ in zips]):.1f} vs "
                   f"{np.mean([o['metrics']['topology']['boundary_loops'] for _, o in zips]):.1f}, self-intersections "
                   f"{np.mean([z['metrics']['topology']['self_intersections'] for z, _ in zips]):.0f} vs "
                   f"{np.mean([o['metrics']['topology']['self_intersections'] for _, o in zips]):.0f}, F@2mm "
                   f"{np.mean([f2(z) for z, _ in zips]):.3f} vs {np.mean([f2(o) for _, o in zips]):.3f}")
    return "\n".join(out)


if __name__ == "__main__":
    main()
