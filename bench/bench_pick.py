"""Pick and place (issue 7, part 4): every built-in object, scanned alone on the table
with LMS400 noise and closed (watertight), picked by the Smart SiX-class arm with the
PG 70 and placed at three goals, in MuJoCo. Two physics worlds per pick: the
reconstruction itself (set down and settled: what the issue asks), and the scene's true
object (the planner still sees only the reconstruction). Success = lifted, held (both
jaws on it until the release) and released within 2 cm of the goal (the issue's rule); also counted: still within
2 cm at rest after the arm has backed off. Writes bench/out/pick.json and prints the table.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import numpy as np  # noqa: E402
from common import machine  # noqa: E402
from lamina.classify import BUILTIN_CLASSES, scan_builtin  # noqa: E402
from lamina.pick import pick  # noqa: E402
from lamina.sim import load_scene  # noqa: E402

GOALS = [(-0.3, 0.7, 0.0), (0.3, 0.7, 0.0), (0.25, 1.1, 0.0)]


def main() -> None:
    rows = []
    t_all = time.perf_counter()
    with tempfile.TemporaryDirectory() as d:
        for k, name in enumerate(BUILTIN_CLASSES):
            t0 = time.perf_counter()
            v, f = scan_builtin(name, 0.0, 100 + k, 1, d)
            scene = Path(d) / f"{name}_0_{100 + k}_1.toml"
            _, tv, tf = load_scene(str(scene)).objects()[0]
            t_scan = time.perf_counter() - t0
            for goal in GOALS:
                for physics in ("reconstructed", "truth"):
                    t1 = time.perf_counter()
                    kw = dict(physics=[(tv, tf)], physics_target=0) if physics == "truth" else {}
                    try:
                        r = pick([(v, f)], 0, goal, 0.0, seed=k, **kw)
                        rep = r.report
                        row = dict(object=name, goal=goal, physics=physics, success=r.success, lifted=rep["lifted"],
                                   held=rep["held"], placed=rep["placed"], stays=rep["stays_put"],
                                   release_error_mm=1e3 * rep["release_error_m"], tilt_deg=rep["tilt_at_release_deg"],
                                   error_mm=1e3 * rep["placement_error_m"],
                                   slip_mm=1e3 * rep["largest_slip_in_gripper_m"], motion_s=rep["duration_s"],
                                   grasps_passed_over=len(rep["grasps_passed_over"]), why="")
                    except Exception as e:  # no grasp or no plan: a failure, with its reason
                        row = dict(object=name, goal=goal, physics=physics, success=False, lifted=False, held=False,
                                   placed=False, stays=False, release_error_mm=None, tilt_deg=None, error_mm=None, slip_mm=None, motion_s=None, grasps_passed_over=None,
                                   why=str(e)[:160])
                    row["seconds"] = time.perf_counter() - t1
                    row["scan_seconds"] = t_scan
                    rows.append(row)
                    fmt = lambda x: "—" if x is None else f"{x:.1f}"  # noqa: E731
                    print(f"{name:6s} goal {goal[0]:+.2f},{goal[1]:.2f}  {physics:13s} "
                          f"{'ok  ' if row['success'] else 'FAIL'} at release {fmt(row['release_error_mm']):>6s} mm, "
                          f"tilt {fmt(row['tilt_deg']):>5s}°, slip {fmt(row['slip_mm']):>5s} mm; "
                          f"{'stays' if row['stays'] else 'moves'} (at rest {fmt(row['error_mm']):>6s} mm) "
                          f"({row['seconds']:.1f} s) {row['why']}", flush=True)
    summary = {}
    for physics in ("reconstructed", "truth"):
        rs = [r for r in rows if r["physics"] == physics]
        summary[physics] = {"picks": len(rs), "successes": sum(r["success"] for r in rs),
                            "rate": sum(r["success"] for r in rs) / len(rs),
                            "stays_put": sum(r["stays"] for r in rs),
                            "per_object": {n: sum(r["success"] for r in rs if r["object"] == n) for n in BUILTIN_CLASSES}}
    errs = [r["release_error_mm"] for r in rows if r["success"]]
    print("\nsuccess rate (target ≥ 90 %):")
    for physics, s in summary.items():
        print(f"  physics on the {physics:13s}: {s['successes']}/{s['picks']} = {100 * s['rate']:.0f} %  per object "
              f"{s['per_object']}; still in place at rest {s['stays_put']}/{s['picks']}")
    if errs:
        print(f"error at release of the successful picks: median {np.median(errs):.1f} mm, worst {max(errs):.1f} mm")
    print(f"total {time.perf_counter() - t_all:.0f} s on {machine()}")
    out = HERE / "out"
    out.mkdir(exist_ok=True)
    (out / "pick.json").write_text(json.dumps({"machine": machine(), "goals": GOALS, "summary": summary, "rows": rows},
                                              indent=1))


if __name__ == "__main__":
    main()
