"""The same hot paths timed through whichever lamina is installed — to compare two builds
on one machine (issue 15: "no hot path slower by > 5 %"). Run it under each build's
Python; it prints one JSON object (best of `--repeat` wall times per path, seconds).

    python bench/bench_ab.py --repeat 7 > a.json

It uses only calls that both the pre-renovation package (bc200e4) and today's have.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import lamina
import numpy as np
from lamina import filter as F
from lamina import neighbors as N
from lamina import reconstruct as R

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import best_of as best  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=7)
    a = ap.parse_args()
    scene = lamina.load_scene("builtin:tabletop")
    res = lamina.simulate(scene, seed=0)              # 1 150 scans, 90 878 points
    log, cloud = res.log, res.cloud
    pts = np.ascontiguousarray(cloud.points)
    out = {"points": len(cloud)}
    out["transform"] = best(lambda: log.to_cloud(), a.repeat)
    out["voxel_grid_5mm"] = best(lambda: F.voxel_grid(pts, [0.005]), a.repeat)
    out["statistical_outlier"] = best(lambda: F.statistical_outlier(pts, mean_k=50, stddev_mul=1.0), a.repeat)
    out["segment_pipeline"] = best(lambda: lamina.segment(cloud), a.repeat)
    out["graph_knn10"] = best(lambda: N.knn(cloud, 10, "graph"), a.repeat)
    out["kdtree_knn10"] = best(lambda: N.knn(cloud, 10, "kdtree"), a.repeat)
    out["scan_grid_mesh"] = best(lambda: R.scan_grid(cloud), a.repeat)
    out["quad_edge_mesh"] = best(lambda: R.quad_edge(cloud), a.repeat)
    jug = lamina.simulate(lamina.load_scene("builtin:jug"), seed=0).cloud
    out["watertight_jug"] = best(lambda: R.watertight(jug, floor=0.0), max(2, a.repeat // 3))
    out["proximity_jug"] = best(lambda: R.proximity(jug), max(2, a.repeat // 3))
    out["mls_jug"] = best(lambda: R.smooth(jug, 0.015), a.repeat)

    def live():
        s = lamina.LiveSession(None, None)
        s.push(np.ascontiguousarray(log.ranges), np.ascontiguousarray(log.poses))
        s.finish()

    out["live_push_finish"] = best(live, a.repeat)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
