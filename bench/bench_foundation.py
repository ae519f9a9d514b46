"""Foundation benchmarks (issue 2), side by side in one run on the same data:

1. transform throughput: log → base-frame points, lamina (Rust) vs numpy's einsum;
2. ray casting: rays/s on a ≥100k-triangle mesh, lamina's BVH vs Open3D's
   RaycastingScene (Embree), one core and all cores.

Writes bench/out/foundation.json and prints a Markdown table.
Run: make bench   (or .venv/bin/python bench/bench_foundation.py)
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import lamina  # noqa: E402
from common import best_of, machine, zyz_numpy  # noqa: E402


def numpy_transform(ranges, poses, he, theta, rmin, rmax):
    """The same work as lamina.transform, vectorised numpy (einsum for the products)."""
    T = np.einsum("sij,jk->sik", zyz_numpy(poses), he)  # base_from_laser per scan
    S, N = ranges.shape
    P = np.empty((S, N, 4))
    P[..., 0] = ranges * np.sin(theta)
    P[..., 1] = ranges * np.cos(theta)
    P[..., 2] = 0.0
    P[..., 3] = 1.0
    Q = np.einsum("sij,snj->sni", T, P)
    ok = np.isfinite(ranges) & (ranges >= rmin) & (ranges <= rmax)
    scan, ray = np.nonzero(ok)
    return Q[ok][:, :3], np.broadcast_to(T[:, None, :3, 3], (S, N, 3))[ok], scan, ray


def bench_transform(scans: int = 20000) -> dict:
    rng = np.random.default_rng(0)
    N = 141
    ranges = rng.uniform(0.6, 3.1, (scans, N))  # ~92% valid
    poses = np.column_stack([rng.uniform(-1, 1, (scans, 3)), rng.uniform(-3, 3, scans), rng.uniform(0.1, 3, scans), rng.uniform(-3, 3, scans)])
    he = lamina.HandEye()
    sc = lamina.Scanner()
    theta = sc.angles()
    ref = numpy_transform(ranges, poses, he.matrix, theta, sc.range_min, sc.range_max)
    got = lamina.transform(ranges, poses, hand_eye=he, threads=1)
    err = float(np.abs(got.points - ref[0]).max())
    assert err < 1e-9 and np.array_equal(got.ray, ref[3]), err
    n = len(got)
    t_np = best_of(lambda: numpy_transform(ranges, poses, he.matrix, theta, sc.range_min, sc.range_max))
    t_1 = best_of(lambda: lamina.transform(ranges, poses, hand_eye=he, threads=1))
    t_all = best_of(lambda: lamina.transform(ranges, poses, hand_eye=he, threads=0))
    return {
        "scans": scans,
        "points": n,
        "max_abs_diff_m": err,
        "numpy_points_per_s": n / t_np,
        "lamina_1core_points_per_s": n / t_1,
        "lamina_allcores_points_per_s": n / t_all,
        "ratio_1core_vs_numpy": t_np / t_1,
        "ratio_allcores_vs_numpy": t_np / t_all,
    }


def raycast_inputs(min_triangles: int = 100_000):
    """The tabletop scene tessellated to ≥ 100k triangles, and the rays of a simulated
    LMS400 sweep over it (coherent, as the simulator casts them) plus random rays."""
    detail = 1.0
    while True:
        scene = lamina.load_scene("builtin:tabletop", detail)
        v, f = scene.ground_truth()
        if len(f) >= min_triangles:
            break
        detail *= 1.15
    sim = lamina.simulate(scene, noise=False, spacing=0.001)
    # rebuild every ray of the sweep (valid or not) from the log
    log = sim.log
    he = lamina.HandEye().matrix
    T = np.einsum("sij,jk->sik", zyz_numpy(log.poses), he)
    th = lamina.Scanner().angles()
    dl = np.stack([np.sin(th), np.cos(th), np.zeros_like(th)], 1)  # N × 3 in the laser plane
    dirs = np.einsum("sij,nj->sni", T[:, :3, :3], dl).reshape(-1, 3)
    orig = np.repeat(T[:, :3, 3], len(th), axis=0)
    rng = np.random.default_rng(1)
    lo, hi = v.min(0), v.max(0)
    ro = rng.uniform(lo - 0.5, hi + 0.5, (len(dirs), 3))
    rt = rng.uniform(lo, hi, (len(dirs), 3))
    rd = rt - ro
    rd /= np.linalg.norm(rd, axis=1, keepdims=True)
    return v, f, {"sweep": (orig, dirs), "random": (ro, rd)}, detail


def bench_raycast() -> dict:
    v, f, sets, detail = raycast_inputs()
    out = {"triangles": int(len(f)), "detail": detail, "sets": {}}
    mesh = lamina.RayMesh(v, f)
    try:
        import open3d as o3d

        o3d_version = o3d.__version__
        scene = o3d.t.geometry.RaycastingScene()
        scene.add_triangles(o3d.core.Tensor(v.astype(np.float32)), o3d.core.Tensor(f.astype(np.uint32)))
    except ImportError:
        o3d = None
        o3d_version = None
    out["open3d"] = o3d_version
    for name, (o, d) in sets.items():
        row = {"rays": int(len(o))}
        t_l, idx = mesh.cast(o, d, threads=1)
        row["lamina_1core_rays_per_s"] = len(o) / best_of(lambda o=o, d=d: mesh.cast(o, d, threads=1), 3)
        row["lamina_allcores_rays_per_s"] = len(o) / best_of(lambda o=o, d=d: mesh.cast(o, d, threads=0), 3)
        row["hit_fraction"] = float(np.isfinite(t_l).mean())
        if o3d is not None:
            rays = o3d.core.Tensor(np.hstack([o, d]).astype(np.float32))
            ans = scene.cast_rays(rays, nthreads=1)
            t_o = ans["t_hit"].numpy().astype(np.float64)
            both = np.isfinite(t_o) & np.isfinite(t_l)
            row["agreement"] = float((np.isfinite(t_o) == np.isfinite(t_l)).mean())
            row["median_abs_t_diff_m"] = float(np.median(np.abs(t_o[both] - t_l[both]))) if both.any() else None
            row["embree_1core_rays_per_s"] = len(o) / best_of(lambda rays=rays: scene.cast_rays(rays, nthreads=1), 3)
            row["embree_allcores_rays_per_s"] = len(o) / best_of(lambda rays=rays: scene.cast_rays(rays, nthreads=0),
                                                                 3)
            row["embree_over_lamina_1core"] = row["embree_1core_rays_per_s"] / row["lamina_1core_rays_per_s"]
        out["sets"][name] = row
    return out


def main() -> None:
    res = {"machine": machine(), "transform": bench_transform(), "raycast": bench_raycast()}
    Path(__file__).parent.joinpath("out").mkdir(exist_ok=True)
    Path(__file__).parent.joinpath("out", "foundation.json").write_text(json.dumps(res, indent=2))
    t = res["transform"]
    print(f"machine: {res['machine']}\n")
    print(f"transform, {t['scans']} scans × 141 rays ({t['points']} valid points), max |lamina − numpy| = {t['max_abs_diff_m']:.1e} m")
    print("| implementation | Mpoints/s | vs numpy |\n|---|---|---|")
    print(f"| numpy einsum | {t['numpy_points_per_s'] / 1e6:.1f} | 1.0× |")
    print(f"| lamina, 1 core | {t['lamina_1core_points_per_s'] / 1e6:.1f} | {t['ratio_1core_vs_numpy']:.1f}× |")
    print(f"| lamina, all cores | {t['lamina_allcores_points_per_s'] / 1e6:.1f} | {t['ratio_allcores_vs_numpy']:.1f}× |")
    r = res["raycast"]
    print(f"\nray casting, {r['triangles']} triangles (tabletop at detail {r['detail']:.2f}), Open3D {r['open3d']}")
    print("| rays | count | hit | lamina 1 core Mrays/s | Embree 1 core | Embree/lamina | lamina all | Embree all | agreement |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, row in r["sets"].items():
        e1 = row.get("embree_1core_rays_per_s")
        ea = row.get("embree_allcores_rays_per_s")
        fmt = lambda x: f"{x / 1e6:.2f}" if x else "n/a"  # noqa: E731
        ratio = f"{row['embree_over_lamina_1core']:.2f}×" if e1 else "n/a"
        print(f"| {name} | {row['rays']} | {row['hit_fraction']:.2f} | {fmt(row['lamina_1core_rays_per_s'])} | {fmt(e1)} | {ratio} | "
              f"{fmt(row['lamina_allcores_rays_per_s'])} | {fmt(ea)} | {row.get('agreement', float('nan')):.5f} |")


if __name__ == "__main__":
    main()
