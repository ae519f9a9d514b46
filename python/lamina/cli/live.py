"""``lamina live``: scan by scan, with the cloud, the mesh and the objects kept current."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ._app import app
from ._common import (
    JSON_HELP,
    PRECISION_HELP,
    RERUN_FILE_HELP,
    RERUN_HELP,
    Precision,
    _done,
    _fail,
    _guard,
    _hand_eye,
    _json_result,
    _viewer,
    out,
)


@app.command()
@_guard
def live(
    source: str = typer.Argument(..., help="sim:builtin:tabletop (or sim:SCENE.toml), a .carmen log, a ROS bag, or a scanner URL (lms4000://HOST, lms400://HOST) with --arm"),
    rate: str = typer.Option("recorded", "--rate", help="recorded: at the scans' time stamps (the simulator: in real time); max: as fast as possible"),
    speed: float = typer.Option(1.0, "--speed", help="with --rate recorded: replay this many times faster"),
    out_dir: Optional[Path] = typer.Option(None, "--out", help="write cloud.ply, mesh.ply, object_NN.ply and summary.json here at the end"),
    max_scans: Optional[int] = typer.Option(None, "--max-scans", min=1, help="stop after this many scans"),
    hand_eye: Optional[Path] = typer.Option(None, "--hand-eye", help="laser→tool transform (TOML); a bag's comes from its tf"),
    scanner: Optional[Path] = typer.Option(None, "--scanner", help="scanner model TOML (for a .carmen log)"),
    scan_topic: Optional[str] = typer.Option(None, "--scan-topic", help="ROS bag: the LaserScan topic"),
    base_frame: Optional[str] = typer.Option(None, "--base-frame", help="ROS bag: the base frame"),
    max_edge: Optional[float] = typer.Option(None, "--max-edge", help="longest mesh edge, m (default: 3 × the grid step of the first 20 scans)"),
    dedup: Optional[float] = typer.Option(None, "--dedup", help="drop readings within this distance (m) of an earlier scan's point: bounded memory on long runs"),
    seed: int = typer.Option(0, "--seed", help="noise seed of the simulator"),
    arm: Optional[str] = typer.Option(None, "--arm", help="with a scanner URL: the arm's (rtde://HOST, rsi://:PORT, poses://HOST:PORT)"),
    duration: Optional[float] = typer.Option(None, "--duration", help="with a scanner URL: stop after this many seconds"),
    map_voxel: Optional[float] = typer.Option(None, "--map", min=0.0005, help="also keep active scanning's occupancy map at this cell size (m, e.g. 0.005), updated with every scan: its counts in the summary, map.ply with --out"),
    rerun: bool = typer.Option(False, "--rerun", help=RERUN_HELP),
    rerun_file: Optional[Path] = typer.Option(None, "--rerun-file", help=RERUN_FILE_HELP),
    precision: Precision = typer.Option(Precision.float, "--precision", help=PRECISION_HELP),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """Live mode: consume scans one at a time and keep the cloud, the proximity graph, the mesh, the table plane and the objects up to date; print per-scan latency (median, p99) and whether it kept up."""
    from ..live import open_source, run_live, write_live

    if rate not in ("recorded", "max"):
        _fail(f"--rate must be recorded or max, not {rate!r}")
    sc = None
    if scanner is not None:
        from ..bag import read_scanner

        sc = read_scanner(scanner)
    device = source.startswith(("lms4000://", "lms400://"))
    src = open_source(source, _hand_eye(hand_eye) if hand_eye else None, sc, seed, scan_topic, base_frame, arm=arm,
                      duration=duration)
    paced = rate == "recorded" and not device
    what = "scans as the rig sends them" if device else f"{src.n_scans} scans"
    out.print(f"live: {src.name}, {what} of {src.scanner.rays} rays"
              f"{' at their recorded rate' if paced else ('' if device else ', as fast as possible')}", highlight=False)
    v = _viewer(rerun, rerun_file, "live", (out_dir or Path(".")) / "lamina.rrd")
    on_scan = None
    if v is not None:
        v.hand_eye(src.hand_eye.matrix)
        state = {"logged": 0, "chunk": 0, "scan": 0}

        def on_scan(i, session):  # the cloud as it grows: the new points every ≥ 64 scans
            if i + 1 - state["scan"] >= 64:
                v.time(i)
                v.cloud(session.points_since(state["logged"]), f"world/cloud/{state['chunk']:04d}")
                state.update(logged=session.points, chunk=state["chunk"] + 1, scan=i + 1)
    r = run_live(src, paced=paced, max_scans=max_scans, speed=speed, max_edge=max_edge, dedup=dedup, on_scan=on_scan,
                 voxel=map_voxel)
    sm = r.summary()
    out.print(f"{r.scans} scans, {r.points} points in {r.wall:.2f} s; per scan in the core: median "
              f"{sm['core_ms_median']:.3f} ms, p99 {sm['core_ms_p99']:.3f} ms "
              f"({sm['points_per_core_second'] / 1e6:.2f} M points per core-second)", highlight=False)
    if paced:
        verdict = "kept up" if r.behind == 0 else f"[red]fell behind[/] on {r.behind} scans"
        out.print(f"latency (arrival → done): median {sm['latency_ms_median']:.3f} ms, p99 {sm['latency_ms_p99']:.3f} ms; "
                  f"{verdict}", highlight=False)
    pl = sm["plane"]
    out.print(f"table plane {'none' if pl is None else '(' + ', '.join(f'{x:.4f}' for x in pl) + ')'}; "
              f"{len(sm['objects'])} objects ({', '.join(map(str, sm['objects']))} points); "
              f"mesh {sm['triangles']} triangles (max edge {1e3 * sm['max_edge_m']:.1f} mm)", highlight=False)
    if sm["map"] is not None:
        mp = sm["map"]
        out.print(f"map: {mp['observed_cells']} cells observed, {mp['occupied_cells']} occupied, "
                  f"{mp['frontier_cells']} on the frontier, {mp['memory_bytes'] / 1e6:.1f} MB", highlight=False)
    files = {}
    if out_dir is not None:
        files = write_live(r, out_dir)
        out.print(f"wrote {len(files)} files to {out_dir}", highlight=False)
    if as_json:
        _json_result("live", {"source": src.name, "scans": r.scans, "points": r.points, "wall_s": r.wall,
                              "behind": r.behind if paced else None, **sm, "files": files})
    if v is not None and r.session is not None and r.final is not None:
        c = r.session.cloud()
        v.time(max(r.scans - 1, 0))
        v.cloud(r.session.points_since(state["logged"]), f"world/cloud/{state['chunk']:04d}")
        v.meshes([(r.final.vertices, r.final.faces)], root="world/mesh")
        v.objects([c.points[o] for o in r.final.objects])
        if r.final.plane is not None:
            v.plane(r.final.plane, c.points.mean(axis=0))
        _done(v)
