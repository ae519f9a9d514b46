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
from lamina import filter as F  # noqa: E402
from lamina.evaluation import evaluate  # noqa: E402
from lamina.reconstruct import proximity, quad_edge, scan_grid, smooth, watertight  # noqa: E402

from common import machine  # noqa: E402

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


if __name__ == "__main__":
    main()
