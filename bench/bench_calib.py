"""Hand-eye calibration (issue 6): accuracy against the number of scans and the noise,
and time; and the closed-form absolute orientation beside scipy's and Open3D's.

The simulated rig's true laser → tool transform is the thesis's perturbed by 5 mm and
2°; the calibration starts from the thesis values. Scans come from the calibration
scene (a 7.5 cm sphere on the table) with `calibration_trajectory`: P tool orientations
spread within 35° of the vertical, each with a sweep of S scans across the target.
Errors are |Δt| and the angle of R_estᵀ R_true; three seeds per row (mean and worst),
with the σ the calibration reports (its cluster-robust standard deviation, summed over
the three axes). Times: the calibration alone (the simulation not counted), one core
for the solver (the selection's RANSAC uses rayon).
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import lamina  # noqa: E402
from common import machine  # noqa: E402
from lamina.calibration import absolute_orientation, calibrate, calibration_trajectory, difference, perturbed  # noqa: E402

SEEDS = (1, 2, 3)


def rot(axis, deg):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    t = math.radians(deg)
    return np.eye(3) + math.sin(t) * k + (1 - math.cos(t)) * k @ k


def truth() -> lamina.HandEye:
    shift = 0.005 * np.array([0.6, 0.7, -0.4]) / np.linalg.norm([0.6, 0.7, -0.4])
    return perturbed(lamina.HandEye(), shift, [0.3, -0.5, 0.8], math.radians(2.0))


def errors(a, b):
    dt, dr = difference(a, b)
    return 1e3 * dt, math.degrees(dr)


def run(target, poses, sweep, scale, seed, scene, he):
    traj = calibration_trajectory(scene, poses=poses, sweep=sweep, seed=seed)
    res = lamina.simulate(scene, traj, hand_eye=he, seed=seed, noise=scale > 0, noise_scale=scale)
    t0 = time.perf_counter()
    kind, r = ("sphere", 0.075) if target == "sphere" else ("plane", None)
    c = calibrate(res.log, kind, r)
    secs = time.perf_counter() - t0
    dt, dr = errors(c.hand_eye, he)
    rep = c.report
    st = [s for s in rep.std_translation if s is not None]
    sr = [s for s in rep.std_rotation if s is not None]
    weak = sum(d.kind != "observable" for d in rep.directions)
    return dict(target=target, poses=poses, sweep=sweep, scans=poses * sweep, noise=scale, seed=seed, dt_mm=dt,
                dr_deg=dr, sigma_t_mm=1e3 * math.sqrt(sum(s * s for s in st)),
                sigma_r_deg=math.degrees(math.sqrt(sum(s * s for s in sr))), rms_mm=1e3 * rep.rms,
                points=rep.points, condition=rep.condition, weak=weak, seconds=secs)


def table(rows, key):
    out = []
    groups: dict = {}
    for r in rows:
        groups.setdefault((r["target"], r[key]), []).append(r)
    for (target, k), g in groups.items():
        dt = [r["dt_mm"] for r in g]
        dr = [r["dr_deg"] for r in g]
        out.append(f"| {target} | {k} | {np.mean([r['points'] for r in g]):.0f} | {np.mean(dt):.3f} / {max(dt):.3f} | "
                   f"{np.mean(dr):.4f} / {max(dr):.4f} | {np.mean([r['sigma_t_mm'] for r in g]):.3f} | "
                   f"{np.mean([r['sigma_r_deg'] for r in g]):.4f} | {np.mean([r['rms_mm'] for r in g]):.2f} | "
                   f"{np.mean([r['weak'] for r in g]):.1f} | {np.mean([r['seconds'] for r in g]):.2f} |")
    return out


def absolute_orientation_peers():
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(0)
    rows = []
    r_true = rot([1, 2, 3], 37.0)
    t_true = np.array([0.1, -0.4, 2.0])
    for n in (1000, 100_000):
        src = rng.uniform(-0.5, 0.5, (n, 3))
        dst = src @ r_true.T + t_true + rng.normal(0, 1e-3, (n, 3))

        def scipy_fit(src=src, dst=dst):
            cs, cd = src.mean(0), dst.mean(0)
            r, _ = Rotation.align_vectors(dst - cd, src - cs)
            return r.as_matrix()

        def o3d_fit(src=src, dst=dst, n=n):
            import open3d as o3d

            ps = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(src))
            pd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(dst))
            corr = o3d.utility.Vector2iVector(np.stack([np.arange(n), np.arange(n)], 1))
            t = o3d.pipelines.registration.TransformationEstimationPointToPoint().compute_transformation(ps, pd, corr)
            return np.asarray(t)[:3, :3]

        for name, f in (("lamina Horn", lambda src=src, dst=dst: absolute_orientation(src, dst, method="horn").rotation),
                        ("lamina Umeyama",
                         lambda src=src, dst=dst: absolute_orientation(src, dst, method="umeyama").rotation),
                        ("scipy align_vectors", scipy_fit), ("Open3D point-to-point", o3d_fit)):
            best = float("inf")
            for _ in range(5):
                t0 = time.perf_counter()
                r = f()
                best = min(best, time.perf_counter() - t0)
            err = math.degrees(math.acos(min(1.0, (np.trace(r.T @ r_true) - 1) / 2)))
            rows.append({"n": n, "method": name, "rotation_error_deg": err, "ms": 1e3 * best})
    return rows


def main() -> None:
    print(f"machine: {machine()}\n", flush=True)
    scene = lamina.load_scene("builtin:calibration")
    he = truth()
    rows = []
    for target in ("sphere", "plane"):
        for poses, sweep in ((30, 1), (30, 10), (100, 10), (100, 30), (300, 30)):
            for seed in SEEDS:
                rows.append(run(target, poses, sweep, 1.0, seed, scene, he))
                print(rows[-1], flush=True)
    noise_rows = []
    for target in ("sphere", "plane"):
        for scale in (0.0, 0.5, 1.0, 2.0):
            for seed in SEEDS:
                noise_rows.append(run(target, 100, 30, scale, seed, scene, he))
                print(noise_rows[-1], flush=True)
    head = ("| target | {} | points | \\|Δt\\| mm mean / worst | angle ° mean / worst | σ_t mm | σ_r ° | RMS mm | "
            "weak dirs | s |")
    print("\n" + head.format("scans") + "\n|" + "---|" * 10)
    print("\n".join(table(rows, "scans")))
    print("\n" + head.format("noise × LMS400 (3000 scans)") + "\n|" + "---|" * 10)
    print("\n".join(table(noise_rows, "noise")))
    # the spread over noise seeds, for another perturbation (the README's: 5.4 mm, 2°)
    other = perturbed(lamina.HandEye(), [0.003, 0.004, -0.002], [0.3, -0.5, 0.8], math.radians(2.0))
    spread = [run("sphere", 300, 30, 1.0, seed, scene, other) for seed in range(8)]
    dts, drs = [r["dt_mm"] for r in spread], [r["dr_deg"] for r in spread]
    ok = sum(t < 0.5 and a < 0.05 for t, a in zip(dts, drs))
    print("\nsphere, 9000 scans, README perturbation, seeds 0–7: |Δt| mm " + ", ".join(f"{t:.3f}" for t in dts)
          + f" (mean {np.mean(dts):.2f}, worst {max(dts):.2f}); angle ° worst {max(drs):.3f}; "
          f"within 0.5 mm and 0.05°: {ok} of 8")
    ao = absolute_orientation_peers()
    print("\n" + "\n".join(f"| {r['n']} | {r['method']} | {r['rotation_error_deg']:.2e} | {r['ms']:.2f} |" for r in ao))
    (HERE / "out").mkdir(exist_ok=True)
    (HERE / "out" / "calib.json").write_text(json.dumps({"machine": machine(), "scans": rows, "noise": noise_rows,
                                                        "spread": spread, "absolute_orientation": ao},
                                                        indent=1, default=float))


if __name__ == "__main__":
    main()
