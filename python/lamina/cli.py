"""The ``lamina`` command line.

Every command that turns ranges into points takes ``--hand-eye FILE``. Errors print
one line (``lamina: error: …``) and exit with status 1; nothing partial is written.
"""

from __future__ import annotations

import sys
import time
from enum import Enum
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

from . import _lamina
from ._errors import LaminaError
from ._lamina import read_mesh as lamina_read_mesh
from .log import ScanLog, Trajectory

app = typer.Typer(
    name="lamina",
    help="3D objects from a 2D laser scanner on a robot arm: simulate, transform, …",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
from ._cliutil import _fail, _guard, _hand_eye, err, out  # noqa: E402  (shared with cli_rig)


class Noise(str, Enum):
    lms400 = "lms400"
    off = "off"


class Method(str, Enum):
    graph = "graph"
    kdtree = "kdtree"
    thesis = "thesis"


class Neighbors(str, Enum):
    graph = "graph"
    kdtree = "kdtree"


RERUN_HELP = "log to the Rerun viewer (spawned with a display; else saved to an .rrd file)"
RERUN_FILE_HELP = "the .rrd file to save the recording to (default: lamina.rrd in the output directory)"


def _viewer(rerun: bool, rerun_file: Optional[Path], name: str, default: Path):
    """A Rerun viewer when --rerun (or --rerun-file) is given, else None."""
    if not rerun and rerun_file is None:
        return None
    from .viewer import Viewer, has_display

    spawn = has_display() and rerun_file is None
    return Viewer(name, rerun_file or default, spawn=spawn)


def _done(v) -> None:
    if v is not None:
        v.close()
        if v.path is not None:
            out.print(f"Rerun recording saved to {v.path} (open it with `rerun {v.path}`)", highlight=False)


def _progress() -> Progress:
    return Progress(
        TextColumn("[progress.description]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        console=err,
        transient=True,
        disable=not err.is_terminal,
    )


def _simulate(scene_spec: str, path: Optional[Path], noise: Noise, seed: int, hand_eye: Optional[Path], passes: int, spacing: float, detail: float,
              calibration: Optional[int] = None, calibration_sweep: int = 30):
    from .sim import load_scene, simulate

    scene = load_scene(scene_spec, detail)
    he = _hand_eye(hand_eye)
    traj = Trajectory.read(path) if path is not None else None
    if calibration is None and path is None and scene_spec == "builtin:calibration":
        calibration = 300
    if calibration:
        if path is not None:
            _fail("give --path or --calibration, not both")
        from .calibration import calibration_trajectory

        # the poses are planned with the nominal (thesis) hand-eye, as a robot would
        traj = calibration_trajectory(scene, None, poses=calibration, sweep=calibration_sweep, seed=seed)
    with _progress() as prog:
        task = prog.add_task("scanning", total=None)

        def tick(done: int, total: int) -> None:
            prog.update(task, completed=done, total=total)

        return simulate(scene, traj, noise=noise == Noise.lms400, seed=seed, hand_eye=he, passes=passes, spacing=spacing, progress=tick)


def _log_scans(v, log, cloud, hand_eye, chunk: int = 64) -> None:
    """The flange path, the hand-eye, and the scans in chunks: the flange pose and the
    profile every 10 scans, the chunk's points (the growing cloud) on the scan timeline."""
    from ._lamina import Scanner

    v.hand_eye(hand_eye.matrix)
    v.flange_path(log.poses)
    scan = np.asarray(cloud.scan) if cloud.scan is not None else None
    starts = np.searchsorted(scan, np.arange(0, len(log) + chunk, chunk)) if scan is not None else None
    for k, s0 in enumerate(range(0, len(log), chunk)):
        pts = cloud.points[starts[k]:starts[k + 1]] if starts is not None else None
        v.scans(s0, log.ranges[s0:s0 + chunk], log.poses[s0:s0 + chunk], Scanner(), pts)


@app.command()
@_guard
def simulate(
    scene: str = typer.Option("builtin:tabletop", help="builtin:tabletop | builtin:calibration (a sphere on the table) | builtin:NAME (doll, jug, horse, table, t) | scene.toml"),
    path: Optional[Path] = typer.Option(None, "--path", help="trajectory to follow (.path); default: the thesis sweep for the scene"),
    noise: Noise = typer.Option(Noise.lms400, help="LMS400 noise model, or off for exact geometry"),
    seed: int = typer.Option(0, help="noise seed"),
    hand_eye: Optional[Path] = typer.Option(None, "--hand-eye", help="the rig's TRUE laser→tool transform (TOML); default: the thesis calibration"),
    passes: int = typer.Option(1, min=1, max=4, help="sweeps from 1–4 sides (generated trajectory only)"),
    spacing: float = typer.Option(0.002, help="scan spacing along the sweep, metres (generated trajectory only)"),
    detail: float = typer.Option(1.0, help="tessellation of built-in objects"),
    calibration: Optional[int] = typer.Option(None, "--calibration", min=0, help="N tool orientations spread around the scene's target, each with a sweep across it (hand-eye calibration data); default 300 for builtin:calibration, else off"),
    calibration_sweep: int = typer.Option(30, "--calibration-sweep", min=1, help="scans per calibration orientation"),
    out_dir: Path = typer.Option(..., "--out", help="output directory"),
    rerun: bool = typer.Option(False, "--rerun", help=RERUN_HELP),
    rerun_file: Optional[Path] = typer.Option(None, "--rerun-file", help=RERUN_FILE_HELP),
) -> None:
    """Simulate the arm and the LMS400: writes scan.carmen, cloud.obj, cloud.ply, sweep.path and ground_truth.ply into --out."""
    t0 = time.perf_counter()
    res = _simulate(scene, path, noise, seed, hand_eye, passes, spacing, detail, calibration, calibration_sweep)
    files = res.write(out_dir)
    v = _viewer(rerun, rerun_file, "simulate", out_dir / "lamina.rrd")
    if v is not None:
        _log_scans(v, res.log, res.cloud, res.hand_eye)
        v.meshes([(tv, tf) for _, tv, tf in res.scene.objects()], root="world/truth")
        _done(v)
    for w in res.warnings:
        err.print(f"[yellow]warning:[/] {w}", highlight=False)
    out.print(f"simulated {len(res.log)} scans, {len(res.cloud)} points in {time.perf_counter() - t0:.2f} s")
    for k, p in files.items():
        out.print(f"  {k:13s} {p}", highlight=False)


@app.command()
@_guard
def transform(
    log: Path = typer.Argument(..., help="scan log (.carmen)"),
    hand_eye: Optional[Path] = typer.Option(None, "--hand-eye", help="laser→tool transform (TOML); default: the thesis calibration"),
    scanner: Optional[Path] = typer.Option(None, "--scanner", help="scanner model (TOML, as `lamina import` writes it); default: the thesis's LMS400 set-up"),
    out_file: Path = typer.Option(..., "--out", help="cloud.ply | cloud.obj | cloud.pcd"),
) -> None:
    """Turn a .carmen log into a cloud in the robot base frame (valid readings, scan by scan, ray by ray)."""
    if out_file.suffix.lower() not in (".ply", ".obj", ".pcd"):
        _fail(f"{out_file}: output must end in .ply, .obj or .pcd")
    he = _hand_eye(hand_eye)
    sc = None
    if scanner is not None:
        from .bag import read_scanner

        sc = read_scanner(scanner)
    lg = ScanLog.read(log)
    if sc is not None and lg.ranges.shape[1] != sc.rays:
        _fail(f"{log}: {lg.ranges.shape[1]} readings per scan, but {scanner} describes {sc.rays} rays")
    cloud = lg.to_cloud(sc, he)
    cloud.write(out_file)
    out.print(f"{len(lg)} scans → {len(cloud)} points → {out_file}", highlight=False)


def _read_input(path: Path, hand_eye: Optional[Path]):
    from .cloud import Cloud

    if path.suffix.lower() == ".carmen":
        return ScanLog.read(path).to_cloud(None, _hand_eye(hand_eye))
    if path.suffix.lower() in (".ply", ".pcd", ".obj"):
        if hand_eye is not None:
            _fail("--hand-eye applies to .carmen logs only")
        return Cloud.read(path)
    _fail(f"{path}: input must be a .carmen log or a .ply, .pcd or .obj cloud")


def _print_segmentation(seg) -> None:
    from rich.table import Table

    t = Table(title="stages", title_justify="left")
    for c in ("stage", "points in", "points out", "seconds"):
        t.add_column(c, justify="right" if c != "stage" else "left")
    for s in seg.stages:
        t.add_row(s.name, str(s.points_in), str(s.points_out), f"{s.seconds:.3f}")
    out.print(t)
    for i, p in enumerate(seg.planes):
        a, b, c, d = p.coefficients
        out.print(f"plane {i}: {a:+.5f} x {b:+.5f} y {c:+.5f} z {d:+.5f} = 0, {p.inliers} inliers, rms {p.rms * 1000:.2f} mm", soft_wrap=True)
    summ = seg.summary()
    t = Table(title=f"{len(seg.clusters)} objects", title_justify="left")
    for c in ("file", "points", "centroid (m)", "size (m)"):
        t.add_column(c)
    for c in summ["clusters"]:
        ext = [hi - lo for lo, hi in zip(c["bbox_min"], c["bbox_max"])]
        t.add_row(c["file"], str(c["size"]), " ".join(f"{v:+.3f}" for v in c["centroid"]), " × ".join(f"{v:.3f}" for v in ext))
    out.print(t)


@app.command()
@_guard
def segment(
    input: Optional[Path] = typer.Argument(None, help="scan log (.carmen) or cloud (.ply, .pcd, .obj)"),
    out_dir: Optional[Path] = typer.Option(None, "--out", help="output directory"),
    config: Optional[Path] = typer.Option(None, "--config", help="pipeline TOML (default: lamina's thesis chain; see --print-config)"),
    set_: list[str] = typer.Option([], "--set", help="override one parameter: STAGE.PARAM=VALUE (repeatable)"),
    hand_eye: Optional[Path] = typer.Option(None, "--hand-eye", help="laser→tool transform for .carmen input"),
    print_config: bool = typer.Option(False, "--print-config", help="print the effective configuration and exit"),
    neighbors: Optional[Neighbors] = typer.Option(None, "--neighbors", help="neighbour structure of the stages (same results): kdtree or graph; default: the configuration's"),
    rerun: bool = typer.Option(False, "--rerun", help=RERUN_HELP),
    rerun_file: Optional[Path] = typer.Option(None, "--rerun-file", help=RERUN_FILE_HELP),
) -> None:
    """Clean and segment a cloud: crop, outliers, MLS, voxel grid, table plane, objects on it, clusters. Writes table.ply, object_NN.ply and summary.json."""
    from .segmentation import default_config
    from .segmentation import segment as run

    if print_config:
        print(default_config() if config is None else config.read_text(), end="")
        return
    if input is None or out_dir is None:
        _fail("segment needs an INPUT and --out DIR (or --print-config)")
    cloud = _read_input(input, hand_eye)
    if neighbors is not None:
        set_ = [f"neighbors.method={neighbors.value}", *set_]
    seg = run(cloud, config, set_, input_name=str(input))
    seg.write(out_dir)
    v = _viewer(rerun, rerun_file, "segment", out_dir / "lamina.rrd")
    if v is not None:
        v.cloud(seg.filtered.points, "world/filtered")
        if seg.planes:
            v.plane(seg.planes[0].coefficients, seg.filtered.points.mean(axis=0))
        v.objects([c.points for c in seg.clusters])
        _done(v)
    _print_segmentation(seg)
    out.print(f"wrote {out_dir}/table.ply, {len(seg.clusters)} object_NN.ply, summary.json", highlight=False)


@app.command()
@_guard
def knn(
    input: Path = typer.Argument(..., help="scan log (.carmen) or cloud (.ply, .pcd, .obj)"),
    k: int = typer.Option(10, "--k", help="neighbours per point"),
    method: Method = typer.Option(Method.graph, "--method", help="graph (lamina's exact proximity graph), kdtree (exact), thesis (the thesis's graph, approximate)"),
    threads: int = typer.Option(0, "--threads", help="query threads (0 = all cores)"),
    hand_eye: Optional[Path] = typer.Option(None, "--hand-eye", help="laser→tool transform for .carmen input"),
    out_file: Path = typer.Option(..., "--out", help="output .npz"),
) -> None:
    """k nearest other points of every point (in `lamina transform`'s order) → nn.npz with indices, distances (m, ascending), seconds_build, seconds_query."""
    from .neighbors import knn as run

    if out_file.suffix.lower() != ".npz":
        _fail(f"{out_file}: output must end in .npz")
    cloud = _read_input(input, hand_eye)
    res = run(cloud, k, method.value, threads)
    res.write(out_file)
    n = len(cloud)
    out.print(f"{method.value}: {n} points, k = {k}: build {res.seconds_build:.3f} s, "
              f"query {res.seconds_query:.3f} s ({1e6 * res.seconds_query / max(n, 1):.2f} µs per point) → {out_file}", highlight=False)


@app.command()
@_guard
def reconstruct(
    input: Path = typer.Argument(..., help="scan log (.carmen), cloud with its scan grid (.ply from transform/simulate), or a `lamina segment` directory"),
    out_path: Path = typer.Option(..., "--out", help="mesh file (.ply/.obj/.stl), or a directory for a segment directory's objects"),
    method: str = typer.Option("quadedge", "--method", help="mesher: quadedge (the robust viewpoint triangulation, the best on bench_mesh), scangrid, proximity (independent set + graph Voronoi + planar embedding), watertight (closed: signed distance from the rays)"),
    from_log: Optional[Path] = typer.Option(None, "--from", help="the log a segment directory came from (its objects' raw readings)"),
    hand_eye: Optional[Path] = typer.Option(None, "--hand-eye", help="laser→tool transform for .carmen input"),
    max_edge: Optional[float] = typer.Option(None, "--max-edge", help="longest triangle edge, m (default: 3 × the median grid spacing)"),
    mls: float = typer.Option(0.015, "--mls", help="first project the points by MLS over this radius, m (0: mesh the readings as they are)"),
    rerun: bool = typer.Option(False, "--rerun", help=RERUN_HELP),
    rerun_file: Optional[Path] = typer.Option(None, "--rerun-file", help=RERUN_FILE_HELP),
) -> None:
    """Mesh a scan (or every object of a segmentation): neighbouring readings become triangles (the viewpoint triangulation by default), with depth-jump and grazing-view tests; or close each object (--method watertight)."""
    from .reconstruct import METHODS, reconstruct_dir
    from .reconstruct import reconstruct as run

    if method not in METHODS:
        _fail(f"--method {method}: not one of {', '.join(METHODS)}")
    if method in ("watertight", "proximity") and max_edge is not None:
        _fail("--max-edge applies to --method scangrid and quadedge")
    kw = {} if max_edge is None else {"max_edge": max_edge}
    if input.is_dir():
        raw = None if from_log is None else _read_input(from_log, hand_eye)
        meshes = reconstruct_dir(input, out_path, raw, method, mls, **kw)
        for name, m in meshes.items():
            out.print(f"{name}: {len(m.faces)} triangles, {len(m.vertices)} vertices", highlight=False)
        out.print(f"wrote {len(meshes)} meshes to {out_path}", highlight=False)
        v = _viewer(rerun, rerun_file, "reconstruct", out_path / "lamina.rrd")
        if v is not None:
            v.meshes([(m.vertices, m.faces) for m in meshes.values()])
            _done(v)
        return
    if out_path.suffix.lower() not in (".ply", ".obj", ".stl"):
        _fail(f"{out_path}: output must end in .ply, .obj or .stl")
    m = run(_read_input(input, hand_eye), method, mls, **kw)
    m.write(out_path)
    v = _viewer(rerun, rerun_file, "reconstruct", out_path.with_suffix(".rrd"))
    if v is not None:
        v.meshes([(m.vertices, m.faces)])
        _done(v)
    i = m.info
    more = f", max edge {1000 * i['max_edge']:.1f} mm" if "max_edge" in i else ""
    out.print(f"{method}: {len(m.faces)} triangles, {len(m.vertices)} vertices{more} → {out_path}", highlight=False)


def _target(spec: str) -> tuple[str, Optional[float]]:
    if spec == "plane":
        return "plane", None
    if spec.startswith("sphere:"):
        try:
            r = float(spec.split(":", 1)[1])
        except ValueError:
            _fail(f"--target {spec}: the radius must be a number of metres, e.g. sphere:0.075")
        if not 0.0 < r < 1.0:
            _fail(f"--target {spec}: the radius must be in (0, 1) metres")
        return "sphere", r
    _fail(f"--target {spec}: give sphere:RADIUS (metres) or plane")


@app.command()
@_guard
def calibrate(
    log: Path = typer.Argument(..., help="scan log (.carmen) of the target seen from many tool poses"),
    target: str = typer.Option(..., "--target", help="sphere:RADIUS (metres, e.g. sphere:0.075) or plane (the table)"),
    initial: Optional[Path] = typer.Option(None, "--initial", help="initial hand-eye TOML; default: the thesis calibration"),
    range_offset: bool = typer.Option(False, "--range-offset", help="also estimate a range offset of the scanner"),
    huber: float = typer.Option(0.01, "--huber", help="robust loss threshold, metres"),
    band: float = typer.Option(0.05, "--band", help="band around the target that the initial guess's error fits in, metres"),
    json_out: bool = typer.Option(False, "--json", help="print the report as JSON"),
    out_file: Path = typer.Option(..., "--out", help="hand-eye TOML to write (read by every --hand-eye)"),
) -> None:
    """Calibrate the laser → tool transform from scans of a sphere of known radius or of the table plane: robust Levenberg–Marquardt, with standard deviations and an observability report of the poses."""
    import json
    import math

    from rich.table import Table

    from .calibration import calibrate as run_calibration
    from .log import ScanLog

    kind, radius = _target(target)
    res = run_calibration(ScanLog.read(log), kind, radius, _hand_eye(initial), range_offset=range_offset,
                          huber=huber, initial_band=band)
    res.write(out_file)
    r = res.report
    if json_out:
        print(json.dumps(r.to_dict(), indent=1))
        return
    m = res.hand_eye.matrix
    from ._lamina import matrix_to_zyz

    zyz = [math.degrees(a) for a in matrix_to_zyz(m[:3, :3])]
    t = Table(title=f"hand-eye: {kind}, {r.scans} scans, {r.points} points", title_justify="left")
    t.add_column("parameter")
    t.add_column("estimate", justify="right")
    t.add_column("σ", justify="right")

    def sd(x, f):
        return "unobservable" if x is None else f(x)

    for k, ax in enumerate("xyz"):
        t.add_row(f"t{ax} (mm)", f"{1e3 * m[k, 3]:.3f}", sd(r.std_translation[k], lambda v: f"{1e3 * v:.3f}"))
    for k, name in enumerate(("α", "β", "γ")):
        t.add_row(f"{name} ZYZ (°)", f"{zyz[k]:.4f}", "")
    for k, ax in enumerate("xyz"):
        t.add_row(f"rotation about tool {ax} (°)", "", sd(r.std_rotation[k], lambda v: f"{math.degrees(v):.4f}"))
    if range_offset:
        t.add_row("range offset (mm)", f"{1e3 * res.hand_eye.range_offset:.3f}",
                  sd(r.std_range_offset, lambda v: f"{1e3 * v:.3f}"))
    t.add_row("residual RMS (mm)", f"{1e3 * r.rms:.3f}", f"was {1e3 * r.initial_rms:.2f}")
    t.add_row("condition number", f"{r.condition:.1f}", "")
    out.print(t)
    for d in r.directions:
        if d.kind != "observable":
            s = "" if d.std is None else f" (σ {1e3 * d.std:.2f} mm)"
            out.print(f"[yellow]{d.kind}:[/] {d.description}{s} — {d.advice}", highlight=False, soft_wrap=True)
    out.print(f"wrote {out_file}", highlight=False)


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
    rerun: bool = typer.Option(False, "--rerun", help=RERUN_HELP),
    rerun_file: Optional[Path] = typer.Option(None, "--rerun-file", help=RERUN_FILE_HELP),
) -> None:
    """Live mode: consume scans one at a time and keep the cloud, the proximity graph, the mesh, the table plane and the objects up to date; print per-scan latency (median, p99) and whether it kept up."""
    from .live import open_source, run_live, write_live

    if rate not in ("recorded", "max"):
        _fail(f"--rate must be recorded or max, not {rate!r}")
    sc = None
    if scanner is not None:
        from .bag import read_scanner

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
    r = run_live(src, paced=paced, max_scans=max_scans, speed=speed, max_edge=max_edge, dedup=dedup, on_scan=on_scan)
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
    if out_dir is not None:
        files = write_live(r, out_dir)
        out.print(f"wrote {len(files)} files to {out_dir}", highlight=False)
    if v is not None and r.session is not None and r.final is not None:
        c = r.session.cloud()
        v.time(max(r.scans - 1, 0))
        v.cloud(r.session.points_since(state["logged"]), f"world/cloud/{state['chunk']:04d}")
        v.meshes([(r.final.vertices, r.final.faces)], root="world/mesh")
        v.objects([c.points[o] for o in r.final.objects])
        if r.final.plane is not None:
            v.plane(r.final.plane, c.points.mean(axis=0))
        _done(v)


@app.command()
@_guard
def report(
    run_dir: Path = typer.Argument(..., help="a lamina output directory (what `lamina demo`, `simulate`, `segment`, `reconstruct`, `pick` or `live --out` wrote)"),
    out_file: Optional[Path] = typer.Option(None, "--out", help="HTML file to write (default: RUN_DIR/report.html)"),
    bench: Optional[Path] = typer.Option(None, "--bench", help="bench/out directory: adds the kNN benchmark's plots"),
) -> None:
    """A self-contained HTML report (no network at view time): renders of the cloud, objects and meshes from three viewpoints, plots (stage timings, error histograms against the truth, the kNN benchmark), and the tables of summary.json, the evaluation and the picks."""
    from .report import write_report

    p = write_report(run_dir, out_file, bench)
    out.print(f"wrote {p} ({p.stat().st_size / 1e6:.1f} MB)", highlight=False)


@app.command("import")
@_guard
def import_(
    bag: Path = typer.Argument(..., help="a ROS 1 .bag file or a ROS 2 bag directory (sqlite3 or MCAP)"),
    scan_topic: str = typer.Option(..., "--scan-topic", help="the sensor_msgs/LaserScan topic"),
    base_frame: str = typer.Option(..., "--base-frame", help="the robot's base frame in the bag's tf"),
    laser_frame: Optional[str] = typer.Option(None, "--laser-frame", help="the laser's frame (default: the scans' frame_id; checked against it)"),
    flange_frame: Optional[str] = typer.Option(None, "--flange-frame", help="the flange (tool) frame the hand-eye is relative to (default: the laser frame's tf parent)"),
    out_file: Path = typer.Option(..., "--out", help="scan.carmen to write; STEM.hand_eye.toml, STEM.scanner.toml and STEM.ply go beside it"),
) -> None:
    """Import a ROS bag: LaserScan + tf/tf2 → scan.carmen (flange pose per scan), the hand-eye and scanner model, and a motion-compensated cloud (per-ray poses interpolated between the first and last ray)."""
    from .bag import import_bag

    r = import_bag(bag, scan_topic, base_frame, laser_frame, flange_frame, out_file)
    sc = r["scanner"]
    out.print(f"ROS {r['bag_version']} bag: {r['scans']} scans of {r['rays']} rays on {scan_topic} "
              f"(θ {sc.start_deg:.2f}…{sc.end_deg:.2f}° step {sc.step_deg:.3f}°), {r['points']} points; "
              f"flange '{r['flange_frame']}', laser '{r['laser_frame']}' in '{r['base_frame']}'", highlight=False)
    for k, p in r["files"].items():
        out.print(f"  {k:9s} {p}", highlight=False)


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
) -> None:
    """Pick and place in simulation: grasp, IK, RRT-Connect in the five phases of the thesis, run in MuJoCo on a Smart SiX-class arm with the PG 70. Writes trajectory.csv (time, six joints, gripper, phase: what a controller is sent) and report.json (success, placement error, slip)."""
    from .pick import pick_scene_dir

    try:
        g = [float(x) for x in goal.split(",")]
    except ValueError:
        g = []
    if len(g) != 3:
        _fail(f"--goal must be x,y,z in metres, not {goal!r}")
    try:
        import mujoco  # noqa: F401
    except ImportError:
        _fail("lamina pick needs MuJoCo: pip install 'mujoco==3.3.7' (make venv installs it)")
    r = pick_scene_dir(scene_dir, obj, g, out_dir, table_z=table_z, physics=physics, gripper=gripper,
                       friction=friction, rate=rate, seed=seed)
    rep = r.report
    verdict = "[green]success[/]" if r.success else "[red]failed[/]"
    out.print(f"object {obj:02d} → {goal}: {verdict} (lifted {rep['lifted']}, held {rep['held']}, placed {rep['placed']}); "
              f"placement error {1e3 * rep['placement_error_m']:.1f} mm, largest slip {1e3 * rep['largest_slip_in_gripper_m']:.1f} mm, "
              f"grasp score {rep['grasp']['score']:.3f}, {rep['duration_s']:.1f} s of motion", highlight=False)
    out.print(f"wrote {out_dir / 'trajectory.csv'}, {out_dir / 'report.json'}, {out_dir / 'world.xml'}", highlight=False)
    if pg70 is not None:
        from .pick import read_trajectory_csv
        from .rig.gripper import PG70, play_gripper
        from .rig.urls import parse_url

        with PG70.open(parse_url(pg70)) as gr:
            sent = play_gripper(read_trajectory_csv(out_dir / "trajectory.csv"), gr)
            st = gr.state()
        out.print(f"PG 70: {len(sent)} commands sent; now at {st['position_mm']:.1f} mm", highlight=False)
    if not r.success:
        raise typer.Exit(3)


@app.command()
@_guard
def grasps(
    input: Path = typer.Argument(..., help="a mesh (.ply/.obj/.stl; a `lamina parts` labelled.ply gives grasps per part), or a directory of object_NN.ply (each avoids the others)"),
    out_file: Optional[Path] = typer.Option(None, "--out", help="grasps.json to write"),
    gripper: Optional[Path] = typer.Option(None, "--gripper", help="gripper TOML (default: Schunk PG 70; see --print-gripper)"),
    friction: float = typer.Option(0.4, "--friction", help="Coulomb friction coefficient μ"),
    table_z: Optional[float] = typer.Option(None, "--table-z", help="height of the table plane (base z, m); default: from a segment summary.json in the directory, else none"),
    per_part: int = typer.Option(10, "--per-part", min=1, help="grasps kept per part"),
    density: float = typer.Option(500.0, "--density", help="object density, kg/m³ (for its weight)"),
    seed: int = typer.Option(0, "--seed", help="sampling seed"),
    print_gripper: bool = typer.Option(False, "--print-gripper", help="print the default gripper file and exit"),
    rerun: bool = typer.Option(False, "--rerun", help=RERUN_HELP),
    rerun_file: Optional[Path] = typer.Option(None, "--rerun-file", help=RERUN_FILE_HELP),
) -> None:
    """Grasps for a parallel-jaw gripper: antipodal contacts within the friction cone, collision-free fingers and palm (object, other objects, table), ranked per part. Writes grasps.json (TCP pose in base coordinates, opening, part, score)."""
    from .grasping import DEFAULT_GRIPPER, grasps_for_dir, plan_grasps, write_json

    if print_gripper:
        print(DEFAULT_GRIPPER, end="")
        return
    if out_file is None:
        _fail("--out grasps.json is required")
    kw = dict(friction=friction, per_part=per_part, density=density, seed=seed)
    if input.is_dir():
        res = grasps_for_dir(input, gripper, table_z, **kw)
    else:
        if not input.exists():
            raise FileNotFoundError(2, "no such file", str(input))
        mesh: Path | tuple = input
        labels = None
        if input.suffix == ".ply" and b"comment lamina parts" in input.read_bytes()[:200]:
            from .parts import read_labelled_ply

            v, f, labels = read_labelled_ply(input)
            mesh = (v, f)
        r = plan_grasps(mesh, labels, (), gripper, table_z, **kw).to_dict()
        res = {"table_z": table_z, "gripper": r.pop("gripper"), "objects": [{"file": input.name, **r}]}
    write_json(res, out_file)
    vw = _viewer(rerun, rerun_file, "grasps", out_file.with_suffix(".rrd"))
    if vw is not None:
        gtext = Path(gripper).read_text() if gripper else None
        vw.grasps([gr for o in res["objects"] for gr in o["grasps"][:3]],
                  lambda opening: _lamina.gripper_boxes(opening, 0.0, gtext))
        _done(vw)
    for o in res["objects"]:
        g = o["grasps"]
        best = f"best score {g[0]['score']:.3f}, opening {1e3 * g[0]['opening']:.1f} mm" if g else "no grasp"
        out.print(f"{o['file']}: {len(g)} grasps ({o['antipodal']} antipodal pairs, {o['collision_free']} collision-free), "
                  f"mass {o['mass']:.3f} kg, {best}", highlight=False)
    out.print(f"wrote {out_file}", highlight=False)


@app.command()
@_guard
def classify(
    input: Optional[Path] = typer.Argument(None, help="a closed mesh, or a directory of object_NN.ply"),
    db: Path = typer.Option(..., "--db", help="class database (JSON); made by --build-db"),
    build_db: bool = typer.Option(False, "--build-db", help="build --db from the built-in objects (simulated noisy scans, 4 poses each) and exit"),
    json_out: bool = typer.Option(False, "--json", help="print the results as JSON"),
) -> None:
    """Recognise objects: nearest example in a database of shape descriptors (geodesic-integral histogram, D2 shape distribution, size), with a score."""
    import json

    from .classify import Database, builtin_database
    from .classify import classify as run_classify

    if build_db:
        t0 = time.perf_counter()
        d = builtin_database()
        d.save(db)
        out.print(f"wrote {db}: {len(d.examples)} examples of {', '.join(d.labels())} ({time.perf_counter() - t0:.1f} s)",
                  highlight=False)
        return
    if input is None:
        _fail("give a mesh or a directory to classify (or --build-db)")
    if not db.exists():
        raise FileNotFoundError(2, "no such file", str(db))
    d = Database.load(db)
    files = sorted(input.glob("object_*.ply")) if input.is_dir() else [input]
    if input.is_dir() and not files:
        raise FileNotFoundError(f"{input}: no object_NN.ply meshes")
    results = []
    for f in files:
        if not f.exists():
            raise FileNotFoundError(2, "no such file", str(f))
        v, fc = lamina_read_mesh(str(f))
        r = run_classify(v, fc, d)
        results.append({"file": f.name, **r})
    if json_out:
        print(json.dumps(results, indent=1))
        return
    for r in results:
        out.print(f"{r['file']}: {r['label']} (score {r['score']:.3f}, distance {r['distance']:.3f})", highlight=False)


@app.command()
@_guard
def parts(
    mesh: Path = typer.Argument(..., help="a closed mesh (.ply/.obj/.stl)"),
    out_dir: Path = typer.Option(..., "--out", help="output directory"),
    levels: int = typer.Option(16, "--levels", min=2, max=1000, help="bands of the geodesic integral μ"),
    min_area: float = typer.Option(0.03, "--min-area", help="parts below this fraction of the area are merged"),
    rerun: bool = typer.Option(False, "--rerun", help=RERUN_HELP),
    rerun_file: Optional[Path] = typer.Option(None, "--rerun-file", help=RERUN_FILE_HELP),
) -> None:
    """Split a mesh into parts by the Reeb graph of its geodesic integral μ (Hilaga et al.): writes labelled.ply (a part per face), part_NN.ply and reeb.json. Started: it over-segments noisy meshes (docs/parts.md)."""
    from .parts import segment_parts, write_parts

    if not mesh.exists():
        raise FileNotFoundError(2, "no such file", str(mesh))
    v, f = lamina_read_mesh(str(mesh))
    r = segment_parts(v, f, levels=levels, min_area=min_area)
    files = write_parts(v, f, r, out_dir)
    vw = _viewer(rerun, rerun_file, "parts", out_dir / "lamina.rrd")
    if vw is not None:
        vw.parts(v, f, r.face_part)
        _done(vw)
    out.print(f"{mesh}: {r.parts} parts, Reeb graph of {len(r.nodes)} nodes and {len(r.arcs)} arcs; "
              f"wrote {files['labelled']}, {len(files['parts'])} part_NN.ply, {files['graph']}", highlight=False)


@app.command("eval")
@_guard
def eval_(
    mesh: Path = typer.Argument(..., help="mesh to evaluate (.ply, .obj, .stl)"),
    truth: Path = typer.Option(..., "--truth", help="ground truth: a mesh, or a dense point sample (.ply/.pcd/.obj points)"),
    samples: int = typer.Option(100_000, "--samples", help="area-weighted samples on each mesh"),
    seed: int = typer.Option(0, "--seed", help="sampling seed"),
    json_out: bool = typer.Option(False, "--json", help="print the metrics as JSON"),
) -> None:
    """Compare a mesh with the truth: accuracy, completeness, Chamfer-L1, Hausdorff, F@1/2/5 mm, normal consistency, and topology (manifold, boundary loops, components, watertight, oriented, self-intersections, genus)."""
    import json

    from rich.table import Table

    from .evaluation import DISTANCES, evaluate

    r = evaluate(mesh, truth, samples=samples, seed=seed)
    if json_out:
        print(json.dumps(r, indent=1))
        return
    t = Table(title=f"{mesh} vs {truth} ({r['truth']}, diagonal {r['diagonal']:.4f} m)", title_justify="left")
    t.add_column("metric")
    t.add_column("value", justify="right")
    t.add_column("/ diagonal", justify="right")
    for k in DISTANCES:
        t.add_row(k, f"{1000 * r[k]:.3f} mm", f"{r['relative'][k]:.2e}")
    for f in r["fscore"]:
        t.add_row(f"F@{1000 * f['tau']:g}mm", f"{f['f']:.4f}", f"P {f['precision']:.3f} R {f['recall']:.3f}")
    nc = r["normal_consistency"]
    t.add_row("normal consistency", "—" if nc is None else f"{nc:.4f}", "")
    for k, v in r["topology"].items():
        t.add_row(k.replace("_", " "), str(v), "")
    out.print(t)


@app.command()
@_guard
def demo(
    out_dir: Path = typer.Option(Path("lamina-demo"), "--out", help="output directory"),
    seed: int = typer.Option(0, help="noise seed"),
    hand_eye: Optional[Path] = typer.Option(None, "--hand-eye", help="laser→tool transform (TOML); default: the thesis calibration"),
) -> None:
    """Acquire the jug from an emulated LMS4000 and UR arm (real protocols, jitter), then simulate the built-in tabletop (five objects on a table) with LMS400 noise and run the chain: segment, mesh, close, classify, parts, grasps, pick."""
    from .cli_rig import demo_acquire
    from .segmentation import segment as run

    demo_acquire(Path(out_dir))
    t0 = time.perf_counter()
    res = _simulate("builtin:tabletop", None, Noise.lms400, seed, hand_eye, 1, 0.002, 1.0)
    files = res.write(out_dir)
    out.print(f"[bold]lamina demo[/]: built-in tabletop, {len(res.log)} scans of {res.log.ranges.shape[1]} rays, "
              f"{len(res.cloud)} points, {time.perf_counter() - t0:.2f} s")
    for k, p in files.items():
        out.print(f"  {k:13s} {p}", highlight=False)
    seg = run(res.cloud, input_name=str(files["log"]))
    seg.write(Path(out_dir) / "segment")
    _print_segmentation(seg)
    out.print(f"segmentation written to {Path(out_dir) / 'segment'}", highlight=False)
    _demo_meshes(res, Path(out_dir))
    _demo_grasps(res, Path(out_dir))


# free spots of the built-in tabletop's table, one goal per object (base frame, m)
DEMO_GOALS = [(-0.45, 0.6, 0.0), (0.5, 0.8, 0.0), (0.0, 0.6, 0.0), (0.45, 0.6, 0.0), (-0.5, 0.85, 0.0)]


def _demo_grasps(res, out_dir: Path) -> None:
    """Each object closed (watertight), classified against the built-in database, split
    into parts, given grasps for the PG 70 that avoid the other objects and the table, and
    picked (each from the scene as scanned) to a free spot of the table in MuJoCo: one
    line per object."""
    from .classify import builtin_database, classify
    from .grasping import grasps_for_meshes, write_json
    from .parts import segment_parts
    from .reconstruct import reconstruct_dir

    t0 = time.perf_counter()
    closed = reconstruct_dir(out_dir / "segment", out_dir / "closed", res.cloud, method="watertight", floor=0.0)
    r = grasps_for_meshes({n: (m.vertices, m.faces) for n, m in closed.items()}, table_z=0.0, per_part=5)
    write_json(r, out_dir / "grasps.json")
    db = builtin_database()
    db.save(out_dir / "classes.json")
    try:
        import mujoco  # noqa: F401

        from .pick import pick_scene_dir
    except ImportError:
        pick_scene_dir = None  # type: ignore[assignment]
    for k, (o, (name, m)) in enumerate(zip(r["objects"], closed.items())):
        g = o["grasps"]
        c = classify(m.vertices, m.faces, db)
        n_parts = segment_parts(m.vertices, m.faces).parts
        best = f"best grasp {g[0]['score']:.3f}" if g else "no grasp"
        nn = int(name[7:9])
        goal = DEMO_GOALS[k % len(DEMO_GOALS)]
        if pick_scene_dir is None:
            picked = "pick: needs MuJoCo (pip install mujoco==3.3.7)"
        else:
            try:
                p = pick_scene_dir(out_dir, nn, goal, out_dir / "pick" / f"object_{nn:02d}", table_z=0.0)
                rep = p.report
                picked = (f"pick to ({goal[0]:+.2f}, {goal[1]:.2f}): {'success' if p.success else 'failed'} "
                          f"({1e3 * rep['release_error_m']:.0f} mm at release{'' if rep['stays_put'] else ', then it topples'})")
            except (ValueError, LaminaError) as e:
                why = str(e).split(": ", 1)[-1] if str(e).startswith("object ") else str(e)
                picked = f"pick: failed ({why[:90]})"
        out.print(f"  object {name[7:9]} ({res.object_under(m.vertices)[0]}): class {c['label']} ({c['score']:.2f}), "
                  f"{n_parts} parts, {len(g)} grasps, {best}, {o['mass']:.3f} kg; {picked}", highlight=False)
    out.print(f"closed meshes in {out_dir / 'closed'}, grasps for the {r['gripper']} in {out_dir / 'grasps.json'}, "
              f"classes from {out_dir / 'classes.json'}, picks (trajectory.csv, report.json) in {out_dir / 'pick'} "
              f"({time.perf_counter() - t0:.1f} s)", highlight=False)


def _demo_meshes(res, out_dir: Path) -> None:
    """Each segmented object → a mesh (the default mesher, from its raw readings), scored against
    the scene object it lies on."""
    from rich.table import Table

    from .evaluation import evaluate
    from .reconstruct import reconstruct_dir

    meshes = reconstruct_dir(out_dir / "segment", out_dir / "meshes", res.cloud)
    t = Table(title="meshes (viewpoint triangulation) against the scene's ground truth", title_justify="left")
    for c in ("NN", "object", "tris", "CD mm", "acc mm", "F@2mm", "F@5mm", "manifold", "oriented", "closed"):
        t.add_column(c, justify="left" if c in ("NN", "object") else "right")
    for name, m in meshes.items():
        obj, tv, tf = res.object_under(m.vertices)
        r = evaluate((m.vertices, m.faces), (tv, tf), samples=20_000)
        tp = r["topology"]
        t.add_row(name[7:9], obj, str(len(m.faces)), f"{1000 * r['chamfer_l1']:.2f}", f"{1000 * r['accuracy']:.2f}",
                  f"{r['fscore'][1]['f']:.3f}", f"{r['fscore'][2]['f']:.3f}", str(tp["edge_manifold"]), str(tp["oriented"]),
                  str(tp["watertight"]))
    out.print(t)
    out.print(f"meshes written to {out_dir / 'meshes'}; CD = Chamfer-L1 (it counts the surface the scanner never saw), "
              "acc = mean distance of the mesh to the truth, manifold = edge-manifold, closed = watertight", highlight=False)


def main() -> None:
    try:
        app()
    except SystemExit:
        raise
    except Exception as e:  # a bug: still one line, non-zero exit
        print(f"lamina: internal error: {type(e).__name__}: {e}", file=sys.stderr)
        sys.exit(1)


from .cli_rig import register as _register_rig  # noqa: E402

_register_rig(app)   # acquire, emulate, path export, gripper

if __name__ == "__main__":
    main()
