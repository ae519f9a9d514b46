"""lamina vs PCL 1.13 itself (issue 19's peer): every point-processing step run by PCL's
own command-line tools (Debian's pcl-tools) and by lamina on one core, on the same
float32 PCD, side by side in one run; PCL's time is the compute time the tool prints
(loading and saving excluded), lamina's the time of the same call; each the best of 3
runs (1 for the kNN steps on the 1.1M cloud), both sides alike. Results (counts) beside the times.

Run: .venv/bin/python bench/bench_pcl.py   (apt-get install pcl-tools; .ci/run installs it)
Writes bench/out/pcl.json and prints a Markdown table.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))


def _pcl(tool: str, *args: str) -> str:
    exe = shutil.which(tool)
    if exe is None:
        raise SystemExit(f"{tool} not found: apt-get install pcl-tools")
    r = subprocess.run([exe, *args], capture_output=True, text=True, timeout=3600)
    return r.stdout + r.stderr


def _ms(pattern: str, text: str) -> float:
    m = re.search(pattern, text)
    if m is None:
        raise SystemExit(f"no time in PCL's output ({pattern}):\n{text}")
    return float(m.group(1)) / 1000.0


def _filtered(out: str) -> tuple[float, int]:
    """pcl_outlier_removal's compute time and kept count ("Computing filtered cloud … [done,
    T ms : N points, …]")."""
    m = re.search(r"Computing filtered cloud.*?\[done, ([0-9.]+) ms : (\d+) points", out)
    if m is None:
        raise SystemExit(f"no time in PCL's output:\n{out}")
    return float(m.group(1)) / 1000.0, int(m.group(2))


def run(name: str, pts, d: Path) -> list[dict]:
    import lamina
    import numpy as np
    from common import best_of
    from lamina import filter as F
    from lamina import segmentation as S

    src = d / f"{name}.pcd"
    lamina.Cloud(pts).write(src)
    rep = 3 if len(pts) < 200_000 else 1  # the kNN steps take seconds on the 1.1M cloud
    cheap = 3  # the voxel grid and RANSAC take milliseconds: best of 3 on both clouds
    rows = []

    def best(seconds, tool: str, *args: str, rep: int = rep) -> str:
        """The output of the fastest of ``rep`` runs of a PCL tool, by the compute time
        ``seconds`` reads from it."""
        return min((_pcl(tool, *args) for _ in range(rep)), key=seconds)

    def row(step, params, lam_s, lam_res, pcl_s, pcl_res):
        rows.append({"dataset": name, "points": len(pts), "step": step, "params": params, "lamina_s": lam_s,
                     "pcl_s": pcl_s, "speedup": pcl_s / lam_s, "lamina": lam_res, "pcl": pcl_res})
        print(f"{name:9s} {step:20s} lamina {lam_s:8.4f} s  PCL {pcl_s:8.4f} s  ×{pcl_s / lam_s:5.2f}  "
              f"({lam_res} / {pcl_res})", flush=True)

    vox = r"Computing \[done, ([0-9.]+) ms"
    out = best(lambda o: _ms(vox, o), "pcl_voxel_grid", str(src), str(d / "v.pcd"), "-leaf", "0.01,0.01,0.01",
               rep=cheap)
    row("voxel grid", "leaf 0.01", best_of(lambda: F.voxel_grid(pts, 0.01), cheap), len(F.voxel_grid(pts, 0.01)),
        _ms(vox, out), len(lamina.Cloud.read(d / "v.pcd")))
    out = best(lambda o: _filtered(o)[0], "pcl_outlier_removal", str(src), str(d / "s.pcd"), "-method",
               "statistical", "-mean_k", "50", "-std_dev_mul", "1.0")
    row("statistical outlier", "k 50, 1.0σ", best_of(lambda: F.statistical_outlier(pts, 50, 1.0, threads=1), rep),
        len(F.statistical_outlier(pts, 50, 1.0, threads=1)[0]), *_filtered(out))
    out = best(lambda o: _filtered(o)[0], "pcl_outlier_removal", str(src), str(d / "r.pcd"), "-method", "radius",
               "-radius", "0.02", "-min_pts", "10")
    row("radius outlier", "r 0.02, 10", best_of(lambda: F.radius_outlier(pts, 0.02, 10, threads=1), rep),
        len(F.radius_outlier(pts, 0.02, 10, threads=1)), *_filtered(out))
    nrm = r"Computed normals in ([0-9.]+) ms"
    out = best(lambda o: _ms(nrm, o), "pcl_normal_estimation", str(src), str(d / "n.pcd"), "-k", "20")
    row("normals", "k 20", best_of(lambda: F.estimate_normals(pts, k=20, threads=1), rep), "",
        _ms(nrm, out), "")
    sac = r"\[done, ([0-9.]+) ms, plane has"
    out = best(lambda o: _ms(sac, o), "pcl_sac_segmentation_plane", str(src), str(d / "p.pcd"), "-thresh", "0.02",
               "-max_it", "1000", rep=cheap)
    pl = S.ransac_plane(pts, 0.02, iterations=1000, threads=1, seed=1)
    row("RANSAC plane", "0.02 m, ≤ 1000 it.", best_of(lambda: S.ransac_plane(pts, 0.02, iterations=1000, threads=1,
                                                                          seed=1), cheap),
        len(pl[1]), _ms(sac, out),
        int(re.search(r"plane has : (\d+) points", out).group(1)))  # type: ignore[union-attr]
    rest = pts[np.setdiff1d(np.arange(len(pts)), pl[1])]
    lamina.Cloud(rest).write(d / "rest.pcd")
    cl = r"\[done, ([0-9.]+) ms : \d+ clusters"
    out = best(lambda o: _ms(cl, o), "pcl_cluster_extraction", str(d / "rest.pcd"), str(d / "c.pcd"), "-tolerance",
               "0.02", "-min", "1", "-max", "100000000")
    row("Euclidean clusters", "0.02 m, min 1", best_of(lambda: S.euclidean_clusters(rest, 0.02, 1), rep),
        len(S.euclidean_clusters(rest, 0.02, 1)), _ms(cl, out),
        int(re.search(r"ms : (\d+) clusters", out).group(1)))  # type: ignore[union-attr]
    return rows


def main() -> None:
    import lamina
    from bench_pipeline import dataset
    from common import machine

    rows = []
    with tempfile.TemporaryDirectory() as t:
        for name in ("lms400", "tabletop"):
            rows += run(name, dataset(name), Path(t))
    (HERE / "out").mkdir(exist_ok=True)
    (HERE / "out" / "pcl.json").write_text(json.dumps({"machine": machine(), "lamina": lamina.__version__,
                                                       "peer": "PCL 1.13 (Debian pcl-tools)", "rows": rows}, indent=2))
    print(f"\nmachine: {machine()}\n")
    print("| dataset | step | parameters | lamina 1 core (s) | PCL 1.13 (s) | PCL / lamina | lamina result | PCL result |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['dataset']} ({r['points']}) | {r['step']} | {r['params']} | {r['lamina_s']:.4f} | {r['pcl_s']:.4f} "
              f"| {r['speedup']:.2f}× | {r['lamina']} | {r['pcl']} |")


if __name__ == "__main__":
    main()
