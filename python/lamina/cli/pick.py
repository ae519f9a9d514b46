"""``lamina pick``: grasp, plan and run a pick and place in MuJoCo."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ._app import app
from ._common import EXIT_FAILED, JSON_HELP, _bar, _fail, _guard, _json_result, out


@app.command()
@_guard
def pick(
    scene_dir: Path = typer.Argument(..., help="a scene directory: closed/object_NN.ply (or object_NN.ply) and a segment summary, as `lamina demo` writes"),
    obj: int = typer.Option(..., "--object", min=0, help="NN of the object_NN.ply to pick"),
    goal: str = typer.Option(..., "--goal", help="x,y,z (base frame, m): where the object's centre of mass goes (x, y) and the surface it is set on (z)"),
    out_dir: Path = typer.Option(..., "--out", help="directory for trajectory.csv, report.json and world.xml"),
    physics: str = typer.Option("reconstructed", "--physics", help="what the physics runs on: reconstructed (the meshes, settled) or truth (the scene's true objects, truth/*.ply)"),
    gripper: Optional[Path] = typer.Option(None, "--gripper", help="gripper TOML (default: Schunk PG 70)"),
    table_z: Optional[float] = typer.Option(None, "--table-z", help="table height (m); default: from the segment summary, else 0"),
    friction: float = typer.Option(0.4, "--friction", help="Coulomb friction coefficient μ (grasps and physics)"),
    rate: float = typer.Option(100.0, "--rate", help="trajectory rows per second (the controller's period)"),
    seed: int = typer.Option(0, "--seed", help="grasp sampling and RRT seed"),
    pg70: Optional[str] = typer.Option(None, "--pg70", help="after planning, send the trajectory's gripper commands to a PG 70 in real time (pg70:///dev/ttyUSB0)"),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """Pick and place in simulation: grasp, IK, RRT-Connect in the five phases of the thesis, run in MuJoCo on a Smart SiX-class arm with the PG 70. Writes trajectory.csv (time, six joints, gripper, phase: what a controller is sent) and report.json (success, placement error, slip)."""
    from ..pick import pick_scene_dir

    try:
        g = [float(x) for x in goal.split(",")]
    except ValueError:
        g = []
    if len(g) != 3:
        _fail(f"--goal must be x,y,z in metres, not {goal!r}")
    try:
        import mujoco  # noqa: F401
    except ImportError:
        _fail("lamina pick needs MuJoCo: pip install 'lamina[sim]' (make build installs it)")
    with _bar("physics") as tick:
        r = pick_scene_dir(scene_dir, obj, g, out_dir, table_z=table_z, physics=physics, gripper=gripper,
                           friction=friction, rate=rate, seed=seed, progress=tick)
    rep = r.report
    verdict = "[green]success[/]" if r.success else "[red]failed[/]"
    out.print(f"object {obj:02d} → {goal}: {verdict} (lifted {rep['lifted']}, held {rep['held']}, placed {rep['placed']}); "
              f"placement error {1e3 * rep['placement_error_m']:.1f} mm, largest slip {1e3 * rep['largest_slip_in_gripper_m']:.1f} mm, "
              f"grasp score {rep['grasp']['score']:.3f}, {rep['duration_s']:.1f} s of motion", highlight=False)
    out.print(f"wrote {out_dir / 'trajectory.csv'}, {out_dir / 'report.json'}, {out_dir / 'world.xml'}", highlight=False)
    if pg70 is not None:
        from ..pick import read_trajectory_csv
        from ..rig.gripper import PG70, play_gripper
        from ..rig.urls import parse_url

        with PG70.open(parse_url(pg70)) as gr:
            sent = play_gripper(read_trajectory_csv(out_dir / "trajectory.csv"), gr)
            st = gr.state()
        out.print(f"PG 70: {len(sent)} commands sent; now at {st['position_mm']:.1f} mm", highlight=False)
    if as_json:
        _json_result("pick", {"object": obj, "goal": g, "success": r.success, "report": rep,
                              "files": {"trajectory": out_dir / "trajectory.csv", "report": out_dir / "report.json",
                                        "world": out_dir / "world.xml"}})
    if not r.success:
        raise typer.Exit(EXIT_FAILED)
