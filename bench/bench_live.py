"""Live mode (issue 8, part 1): the built-in tabletop swept as an LMS400 at 500 Hz would
sweep it (141 rays, scan lines 0.76 mm apart: the thesis's arm speed), fed scan by scan
to the live session as fast as possible on one core. Reports the per-scan work (median,
p99, mean → the share of one core at 500 Hz), the throughput of cloud + graph + mesh
(plane and objects off) for graph lists of v = 4, 6, 10, the whole offline chain on the
same scans for comparison, that the finished mesh equals the offline scan-grid mesh, and
a paced run of the simulator in real time (190 Hz, 6 s). Writes bench/out/live.json.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import numpy as np  # noqa: E402
from common import machine  # noqa: E402
from lamina import _lamina  # noqa: E402
from lamina._lamina import LiveSession  # noqa: E402
from lamina.live import open_source, run_live  # noqa: E402
from lamina.sim import load_scene, simulate  # noqa: E402

SPACING_500HZ = 0.002 * 190 / 500


def main() -> None:
    out = {"machine": machine()}
    res = simulate(load_scene("builtin:tabletop"), spacing=SPACING_500HZ, seed=0, threads=1)
    R = np.ascontiguousarray(res.log.ranges)
    P = np.ascontiguousarray(res.log.poses)
    n_scans = len(R)
    rows = []
    for v in (4, 6, 10):
        for label, kw in (("cloud + graph + mesh", dict(first_fit=10**12)), ("everything", {})):
            best = None
            for _ in range(3):  # the best of three (the machine is shared)
                s = LiveSession(None, None, v=v, **kw)
                t = s.push(R, P)
                if best is None or t.sum() < best[0].sum():
                    best = (t, s)
            t, s = best
            row = dict(v=v, stages=label, scans=n_scans, points=s.points, mean_ms=1e3 * t.mean(),
                       median_ms=1e3 * float(np.median(t)), p99_ms=1e3 * float(np.percentile(t, 99)),
                       max_ms=1e3 * float(t.max()), core_share_500hz=float(t.mean() * 500),
                       mpts_per_s=s.points / t.sum() / 1e6)
            if label == "everything":
                f = s.finish()
                row["objects"] = len(f.objects)
                row["triangles"] = int(len(f.faces))
                if v == 10:
                    out["finished"] = f
            rows.append(row)
            print(f"v = {v:2d}  {label:22s} {row['points']} points: per scan median {row['median_ms']:.3f} ms, "
                  f"p99 {row['p99_ms']:.3f} ms, mean {row['mean_ms']:.3f} ms = {100 * row['core_share_500hz']:.1f} % "
                  f"of a core at 500 Hz; {row['mpts_per_s']:.2f} M points/s", flush=True)
    out["rows"] = rows
    # the offline chain on the same scans (one thread): transform, graph, mesh, plane, objects
    f = out.pop("finished")
    t0 = time.perf_counter()
    cloud = res.log.to_cloud(threads=1)
    t1 = time.perf_counter()
    _lamina.ProximityGraph.from_cloud(cloud._core())
    t2 = time.perf_counter()
    from lamina.reconstruct import scan_grid

    m = scan_grid(cloud, max_edge=f.max_edge)
    t3 = time.perf_counter()
    same = (np.array_equal(m.vertices, f.vertices) and np.array_equal(m.faces, f.faces))
    out["offline"] = dict(transform_s=t1 - t0, graph_s=t2 - t1, mesh_s=t3 - t2, total_s=t3 - t0,
                          mpts_per_s=len(cloud.points) / (t3 - t0) / 1e6, mesh_equal=bool(same))
    print(f"offline on the same scans (transform + graph + scan-grid mesh): {t3 - t0:.2f} s = "
          f"{out['offline']['mpts_per_s']:.2f} M points/s; the live mesh equals it: {same}")
    # real time: the simulator at 190 Hz, 6 s of sweeping
    src = open_source("sim:builtin:tabletop")
    r = run_live(src, paced=True, max_scans=190 * 6)
    sm = r.summary()
    out["paced"] = sm
    print(f"paced, the simulator at 190 Hz for {r.scans} scans: latency median {sm['latency_ms_median']:.3f} ms, "
          f"p99 {sm['latency_ms_p99']:.3f} ms; fell behind on {r.behind} scans")
    (HERE / "out").mkdir(exist_ok=True)
    (HERE / "out" / "live.json").write_text(json.dumps(out, indent=1))
    print(f"on {machine()}")


if __name__ == "__main__":
    main()
