"""``lamina demo``: the emulated rig's acquisition, then the whole chain on the simulated
tabletop (``lamina.pipeline.run``), printed stage by stage."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..pipeline import NO_MUJOCO, Run
from ._app import app
from ._common import JSON_HELP, PRECISION_HELP, Precision, _guard, _hand_eye, _json_result, _progress, out
from .segment import _print_segmentation


@app.command()
@_guard
def demo(
    out_dir: Path = typer.Option(Path("lamina-demo"), "--out", help="output directory"),
    seed: int = typer.Option(0, help="noise seed"),
    hand_eye: Optional[Path] = typer.Option(None, "--hand-eye", help="laser→tool transform (TOML); default: the thesis calibration"),
    precision: Precision = typer.Option(Precision.float, "--precision", help=PRECISION_HELP),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """Acquire the jug from an emulated LMS4000 and UR arm (real protocols, jitter), scan the small table actively (`lamina scan`: three sweeps planned from what is unseen), then simulate the built-in tabletop (five objects on a table) with LMS400 noise and run the chain: segment, mesh, close, classify, parts, grasps, pick."""
    from ..pipeline import run

    demo_acquire(Path(out_dir))
    demo_active(Path(out_dir), seed)
    prog = _progress()
    task = prog.add_task("scanning", total=None)
    prog.start()

    def tick(done: int, total: int) -> None:
        prog.update(task, completed=done, total=total)

    def on_stage(stage: str, r: Run) -> None:
        if stage == "acquired":
            prog.stop()
        {"acquired": _acquired, "segmented": _segmented, "meshed": _meshed, "object": _object, "done": _done}[stage](r)

    try:
        r = run(out_dir, "builtin:tabletop", noise=True, seed=seed, hand_eye=_hand_eye(hand_eye), progress=tick,
                on_stage=on_stage)
    finally:
        prog.stop()
    if as_json:
        _json_result("demo", demo_result(r))


def demo_result(r: Run) -> dict:
    """What ``lamina demo --json`` prints of a run (schema: ``lamina schema demo``)."""
    return {"out": r.workspace.root, "seconds": r.seconds, "gripper": r.gripper,
            "meshes": [{"file": m.file, "scene_object": m.scene_object, **m.evaluation} for m in r.meshes],
            "objects": [{"file": o.file, "scene_object": o.scene_object, "label": o.label, "score": o.score,
                         "part_areas_m2": o.part_areas, "grasps": len(o.grasps.get("grasps", [])),
                         "pick": None if o.pick is None else o.pick.success, "pick_error": o.pick_error}
                        for o in r.objects]}


def _acquired(r: Run) -> None:
    assert r.sim is not None
    out.print(f"[bold]lamina demo[/]: built-in tabletop, {len(r.sim.log)} scans of {r.sim.log.ranges.shape[1]} rays, "
              f"{len(r.sim.cloud)} points, {r.seconds['acquire']:.2f} s")
    for k, p in r.files.items():
        out.print(f"  {k:13s} {p}", highlight=False)


def _segmented(r: Run) -> None:
    assert r.segmentation is not None
    _print_segmentation(r.segmentation)
    out.print(f"segmentation written to {r.workspace.segment}", highlight=False)


def _meshed(r: Run) -> None:
    from rich.table import Table

    t = Table(title="meshes (viewpoint triangulation) against the scene's ground truth", title_justify="left")
    for c in ("NN", "object", "tris", "CD mm", "acc mm", "F@2mm", "F@5mm", "manifold", "oriented", "closed"):
        t.add_column(c, justify="left" if c in ("NN", "object") else "right")
    for m in r.meshes:
        e, tp = m.evaluation, m.evaluation["topology"]
        t.add_row(f"{m.number:02d}", m.scene_object, str(len(m.mesh.faces)), f"{1000 * e['chamfer_l1']:.2f}",
                  f"{1000 * e['accuracy']:.2f}", f"{e['fscore'][1]['f']:.3f}", f"{e['fscore'][2]['f']:.3f}",
                  str(tp["edge_manifold"]), str(tp["oriented"]), str(tp["watertight"]))
    out.print(t)
    out.print(f"meshes written to {r.workspace.meshes}; CD = Chamfer-L1 (it counts the surface the scanner never saw), "
              "acc = mean distance of the mesh to the truth, manifold = edge-manifold, closed = watertight", highlight=False)


def _object(r: Run) -> None:
    o = r.objects[-1]
    g = o.grasps["grasps"]
    best = f"best grasp {g[0]['score']:.3f}" if g else "no grasp"
    if o.pick is not None:
        p, rep = o.pick, o.pick.report
        picked = (f"pick to ({o.goal[0]:+.2f}, {o.goal[1]:.2f}): {'success' if p.success else 'failed'} "
                  f"({1e3 * rep['release_error_m']:.0f} mm at release{'' if rep['stays_put'] else ', then it topples'})")
    elif o.pick_error == NO_MUJOCO:
        picked = f"pick: {o.pick_error}"
    else:
        e = o.pick_error or ""
        why = e.split(": ", 1)[-1] if e.startswith("object ") else e
        picked = f"pick: failed ({why[:90]})"
    out.print(f"  object {o.number:02d} ({o.scene_object}): class {o.label} ({o.score:.2f}), "
              f"{o.parts} parts, {len(g)} grasps, {best}, {o.grasps['mass']:.3f} kg; {picked}", highlight=False)
    areas = ", ".join(f"{1e4 * a:.0f}" for a in o.part_areas)
    out.print(f"    parts (cm², grasps per part in {r.workspace.grasps.name}): {areas}", highlight=False)


def _done(r: Run) -> None:
    ws = r.workspace
    out.print(f"closed meshes in {ws.closed}, grasps for the {r.gripper} in {ws.grasps}, "
              f"classes from {ws.classes}, picks (trajectory.csv, report.json) in {ws.pick} "
              f"({r.seconds['use']:.1f} s)", highlight=False)


def demo_active(out_dir: Path, seed: int = 0) -> None:
    """The demo's second step: the small table scanned actively (`lamina scan`'s loop) —
    the thesis sweep, then three sweeps planned from the occupancy map — each sweep's
    coverage of the table's visible surface printed beside the thesis sweep's; written to
    ``active/`` in `lamina scan`'s layout."""
    from ..active import active_scan
    from ..sim import load_scene

    r = active_scan(load_scene("builtin:table"), strategy="nbv", sweeps=4, seed=seed, objective="gain")
    r.write(out_dir / "active")
    cov = " → ".join(f"{s.coverage[0]:.2f}" for s in r.steps if s.coverage)
    arm = sum(s.arm_seconds for s in r.steps)
    out.print(f"[bold]active scan[/] of the small table (thesis sweep, then sweeps planned from what is unseen): "
              f"coverage of its visible surface {cov} after {len(r.steps)} sweeps, {arm:.0f} s of arm time; "
              f"written to {out_dir / 'active'}", highlight=False)


def demo_acquire(out_dir: Path) -> None:
    """The demo's first step: two seconds of the jug from an emulated LMS4000 and UR arm
    over CoLa-B and RTDE, with 3 ms transport jitter and a 100 ppm scanner clock; every
    acquired point against the simulator's own ray."""
    import numpy as np

    from ..rig.acquire import acquire as run_acquire
    from ..rig.emulate import EmulatedRig, Faults, fast_sweep, scanner_model
    from ..sim import load_scene, simulate

    scene = load_scene("builtin:jug")
    traj = fast_sweep(scene, None, speed=0.5, rate_hz=600.0)
    f = Faults(latency_s=0.0005, jitter_s=0.003, arm_jitter_s=0.0005)
    with EmulatedRig(scene, traj, "lms4000", faults=f, noise=False, start_delay=0.5) as rig:
        a, files = run_acquire(f"lms4000://127.0.0.1:{rig.scanner_port}", f"rtde://127.0.0.1:{rig.rtde_port}",
                               out_dir / "acquire", duration=rig.duration + 0.2)
    s, fs = a.summary, a.summary["clock_fit"]["scanner"]
    truth = simulate(scene, traj, noise=False, scanner=scanner_model("lms4000"), moving_scans=True).cloud
    assert truth.scan is not None and truth.ray is not None and a.cloud.scan is not None and a.cloud.ray is not None
    key = {(int(k), int(r)): i for i, (k, r) in enumerate(zip(truth.scan, truth.ray))}
    idx = np.array([key.get((int(k), int(r)), -1) for k, r in zip(a.cloud.scan, a.cloud.ray)])
    err_mm = np.linalg.norm(a.cloud.points[idx >= 0] - truth.points[idx[idx >= 0]], axis=1) * 1e3
    out.print(f"[bold]acquired[/] from an emulated LMS4000 (CoLa-B) + UR (RTDE), 3 ms jitter: {s['scans']} scans, "
              f"{s['points']} points; scanner clock {fs['drift_ppm']:+.0f} ppm, latency {fs['latency_above_envelope_ms']['median']:.1f} ms "
              f"above the envelope; per-ray poses: {np.median(err_mm):.3f} mm median from the true hits; "
              f"written to {out_dir / 'acquire'}", highlight=False)
