"""The tables of docs/benchmarks.md, rendered from the benchmarks' raw results.

Every benchmark writes ``bench/out/NAME.json``; this module turns those files into the
Markdown tables of the docs, so the docs cannot drift from the numbers. In the docs a
table sits between two markers::

    <!-- table: knn -->
    | … the table … |
    <!-- /table -->

``python bench/tables.py`` rewrites every marked table whose JSON is present (the
criterion kernels' table is gathered first from ``target/criterion`` into
``bench/out/kernels.json``); ``--check`` changes nothing and exits 1 if a table differs
from what its JSON gives. The benchmarks print the same tables (``render``) when they
finish. Only the standard library here: it runs without the peers installed.
"""

from __future__ import annotations

import json
import re
import statistics
import sys
from collections.abc import Callable
from pathlib import Path

HERE = Path(__file__).resolve().parent
OUT = HERE / "out"
DOCS = HERE.parent / "docs" / "benchmarks.md"
CRITERION = HERE.parent / "target" / "criterion"

MARK = re.compile(r"(<!-- table: ([a-z_.0-9]+) -->\n)(.*?)(<!-- /table -->)", re.S)


_PIPE = re.compile(r"(?<!\\)\|")


def _md(head: list[str], rows: list[list[str]]) -> str:
    """A Markdown table; a bare ``|`` inside a cell is escaped."""
    def line(cells: list[str]) -> str:
        return "| " + " | ".join(_PIPE.sub(r"\\|", c) for c in cells) + " |"

    return "\n".join([line(head), "|" + "---|" * len(head)] + [line(r) for r in rows])


def _bold(ratio: float, at: float = 2.0) -> str:
    return f"**{ratio:.2f}×**" if ratio >= at else f"{ratio:.2f}×"


def _secs(x: float) -> str:
    return f"{x:.4f}" if x < 1 else f"{x:.3f}"


def _mean(xs) -> float:
    return statistics.fmean(xs)


# ---- kernels: criterion's estimates --------------------------------------------------

KERNELS = [  # criterion's function id (its start) → the row's name; the rest of the id follows
    ("transform_log", "`scan::transform_log` (log → cloud)"),
    ("kdtree build", "`KdTree::build`"),
    ("kdtree knn_all k=10", "kd-tree `knn_all`, k = 10"),
    ("graph build", "`ProximityGraph::from_cloud` (scan by scan)"),
    ("graph knn_every k=10", "graph `knn_every`, k = 10 (a read of the lists)"),
    ("voxel_grid 5 mm", "`filter::voxel_grid`, 5 mm"),
    ("scan_grid_mesh", "`mesh::scan_grid_mesh`"),
    ("mass_properties", "`TriMesh::mass_properties`"),
    ("union-find", "`UnionFind`"),
]


def collect_kernels() -> dict | None:
    """criterion's last run of ``crates/lamina/benches/kernels.rs``
    (``target/criterion/…/new/estimates.json``) → ``bench/out/kernels.json``."""
    if not CRITERION.is_dir():
        return None
    rows = []
    for est in sorted(CRITERION.glob("**/new/estimates.json")):
        meta = est.parent / "benchmark.json"
        if not meta.exists():
            continue
        b = json.loads(meta.read_text())
        e = json.loads(est.read_text())["median"]
        rows.append({"group": b.get("group_id", ""), "function": b.get("function_id") or b.get("group_id", ""),
                     "median_ns": e["point_estimate"], "low_ns": e["confidence_interval"]["lower_bound"],
                     "high_ns": e["confidence_interval"]["upper_bound"]})
    if not rows:
        return None
    res = {"rows": rows}
    OUT.mkdir(exist_ok=True)
    (OUT / "kernels.json").write_text(json.dumps(res, indent=1))
    return res


def _time(ns: float) -> str:
    for unit, k in (("s", 1e9), ("ms", 1e6), ("µs", 1e3)):
        if ns >= k:
            v = ns / k
            return f"{v:.2f} {unit}" if v < 10 else f"{v:.1f} {unit}"
    return f"{ns:.0f} ns"


def kernels(res: dict) -> dict[str, str]:
    rows = []
    for start, name in KERNELS:
        for r in res["rows"]:
            fn = r["function"] or r["group"]
            if fn.startswith(start):
                rest = fn[len(start):].lstrip(", ")
                rows.append([name + (f", {rest}" if rest else ""), _time(r["median_ns"]),
                             f"{_time(r['low_ns'])} – {_time(r['high_ns'])}"])
    return {"kernels": _md(["kernel", "median", "interval"], rows)}


# ---- the Python benches --------------------------------------------------------------

def foundation(res: dict) -> dict[str, str]:
    t = res["transform"]
    m = re.search(r"(\d+) cores", res.get("machine", ""))
    cores = m.group(1) if m else "all"
    transform = _md(["implementation", "Mpoints/s", "vs numpy"], [
        ["numpy einsum", f"{t['numpy_points_per_s'] / 1e6:.1f}", "1.0×"],
        ["lamina, 1 core", f"{t['lamina_1core_points_per_s'] / 1e6:.1f}", _bold(t["ratio_1core_vs_numpy"], 5.0)],
        [f"lamina, all ({cores}) cores", f"{t['lamina_allcores_points_per_s'] / 1e6:.1f}",
         f"{t['ratio_allcores_vs_numpy']:.1f}×"]])
    rows = []
    for name, r in res["raycast"]["sets"].items():
        e1, ea = r.get("embree_1core_rays_per_s"), r.get("embree_allcores_rays_per_s")
        f = lambda x: "n/a" if not x else f"{x / 1e6:.2f}"  # noqa: E731
        rows.append([name, f"{r['hit_fraction']:.2f}", f(r["lamina_1core_rays_per_s"]), f(e1),
                     f"**{r['embree_over_lamina_1core']:.2f}×**" if e1 else "n/a", f(r["lamina_allcores_rays_per_s"]),
                     f(ea)])
    raycast = _md(["rays", "hit fraction", "lamina 1 core (Mrays/s)", "Embree 1 core", "Embree / lamina",
                   f"lamina, {cores} cores", f"Embree, {cores} cores"], rows)
    return {"foundation.transform": transform, "foundation.raycast": raycast}


def _results(lam: str, o3d: str) -> str:
    """The results column: both, or one said once when they agree (or Open3D has none)."""
    if not o3d:
        return lam
    if lam == o3d:
        head, _, _ = lam.partition(", largest")
        return f"{head} both" + (", same sizes" if head != lam else "")
    return f"{lam} / {o3d}"


def pipeline(res: dict) -> dict[str, str]:
    out = {}
    by = {}
    for r in res["results"]:
        by.setdefault(r["dataset"], []).append(r)
    for ds, runs in by.items():
        runs = sorted(runs, key=lambda r: r["threads"])
        one, many = runs[0], runs[-1]
        rows = []
        for a, b in zip(one["rows"], many["rows"]):
            rows.append([a["step"], a["params"], f"{_secs(a['lamina_s'])} / {_secs(a['open3d_s'])}", _bold(a["speedup"]),
                         f"{_secs(b['lamina_s'])} / {_secs(b['open3d_s'])}", _bold(b["speedup"]),
                         _results(str(a["lamina"]), str(a["open3d"]))])
        out[f"pipeline.{ds}"] = _md(["step", "parameters", "1 core: lamina / Open3D (s)", "speed-up",
                                     f"{many['threads']} cores: lamina / Open3D (s)", "speed-up",
                                     "results (lamina / Open3D)"], rows)
    return out


def knn(res: dict) -> dict[str, str]:
    rows = []
    for r in res["rows"]:
        g, t, k, s, o = r["graph"], r["thesis"], r["kiddo"], r["scipy"], r["open3d"]
        rows.append([r["experiment"], str(r["points"]), f"{100 * g['recall']:.2f}% ({100 * g['worst']:.0f}%)",
                     f"{g['query_us']:.2f}", f"{100 * t['recall']:.1f}% ({100 * t['worst']:.0f}%)", f"{t['query_us']:.2f}",
                     f"{k['query_us']:.2f}", f"{s['query_us']:.2f}", f"{o['query_us']:.2f}",
                     f"{g['query_us'] / k['query_us']:.2f}", f"{g['insert_us']:.2f}",
                     f"{1e6 * k['build_s'] / r['points']:.2f}", f"{g['bytes_per_point']:.1f}"])
    return {"knn": _md(["experiment", "points", "graph recall (worst)", "graph µs", "thesis recall (worst)", "thesis µs",
                        "kiddo µs", "scipy µs", "Open3D µs", "graph / kiddo", "graph insert µs/pt",
                        "kiddo build µs/pt", "graph B/pt"], rows)}


MESHERS = ["lamina scan-grid", "lamina quad-edge", "lamina proximity", "lamina watertight", "Open3D Poisson d8",
           "Open3D Poisson d10", "Open3D ball pivoting"]


def mesh(res: dict) -> dict[str, str]:
    runs: dict = {}
    for r in res["rows"]:
        runs.setdefault((r["object"], r["passes"], r["points"]), {})[r["method"]] = r

    def f2(r):
        return r["metrics"]["fscore"][1]["f"] if r and r["metrics"] else 0.0

    def cd(r):
        return f"{1000 * r['metrics']['chamfer_l1']:.1f}" if r and r["metrics"] else "–"

    rows = []
    for (obj, passes, n), m in runs.items():
        got = [m.get(k) for k in MESHERS]
        secs = [m.get(k, {}).get("seconds", float("nan")) for k in MESHERS[:4] + MESHERS[5:]]
        rows.append([obj, str(passes), str(n), " / ".join(f"{f2(r):.3f}" for r in got), " / ".join(cd(r) for r in got),
                     " / ".join(f"{x:.3f}" for x in secs)])
    return {"mesh": _md(["object", "sweeps", "points",
                         "F@2mm: scan-grid / quad-edge / proximity / watertight / Poisson d8 / d10 / BPA",
                         "Chamfer-L1 mm: same order", "s: scan-grid / quad-edge / proximity / watertight / d10 / BPA"],
                        rows)}


def _calib_rows(rows: list[dict], key: str) -> list[list[str]]:
    groups: dict = {}
    for r in rows:
        groups.setdefault((r["target"], r[key]), []).append(r)
    out = []
    for (target, k), g in groups.items():
        dt, dr = [r["dt_mm"] for r in g], [r["dr_deg"] for r in g]
        out.append([target, f"{k}", f"{_mean([r['points'] for r in g]):.0f}", f"{_mean(dt):.3f} / {max(dt):.3f}",
                    f"{_mean(dr):.4f} / {max(dr):.4f}", f"{_mean([r['sigma_t_mm'] for r in g]):.3f}",
                    f"{_mean([r['sigma_r_deg'] for r in g]):.4f}", f"{_mean([r['rms_mm'] for r in g]):.2f}",
                    f"{_mean([r['weak'] for r in g]):.1f}", f"{_mean([r['seconds'] for r in g]):.2f}"])
    return out


def calib(res: dict) -> dict[str, str]:
    head = ["target", "{}", "points", "\\|Δt\\| mm mean / worst", "angle ° mean / worst", "σ_t mm", "σ_r °", "RMS mm",
            "weak dirs", "s"]
    out = {"calib.scans": _md([h.format("scans") for h in head], _calib_rows(res["scans"], "scans")),
           "calib.noise": _md([h.format("noise × LMS400 (3000 scans)") for h in head],
                              _calib_rows(res["noise"], "noise"))}
    if "absolute_orientation" in res:
        out["calib.absolute"] = _md(["n", "method", "rotation error (°)", "ms (best of 5)"], [
            [str(r["n"]), r["method"], f"{r['rotation_error_deg']:.2e}", f"{r['ms']:.2f}"]
            for r in res["absolute_orientation"]])
    return out


def _confusion(conf: dict) -> str:
    labels = list(conf)
    return _md(["truth \\ class", *labels], [[a, *(str(conf[a][b]) for b in labels)] for a in labels])


def classify(res: dict) -> dict[str, str]:
    def acc(key):
        return f"{res[key]['accuracy']:.3f}" if key in res else ""

    out = {"classify.full": _confusion(res["full"]["confusion"]),
           "classify.tabletop": _confusion(res["tabletop"]["confusion"]),
           "classify.accuracy": _md(
               ["descriptor", "held-aside scans alone", "tabletop objects", "held-aside cluttered tables"], [
                   ["full", acc("full"), acc("tabletop"), acc("clutter")],
                   ["full, database of objects alone only", "", acc("tabletop_alone"), acc("clutter_alone")],
                   *[[f"without {d}", acc(d), acc(f"tabletop_without_{d}"), acc(f"clutter_without_{d}")]
                     for d in ("size", "mu", "d2", "parts") if d in res]])}
    if "clutter" in res:
        out["classify.clutter"] = _confusion(res["clutter"]["confusion"])
    return out


def parts(res: dict) -> dict[str, str]:
    import bench_parts

    rows = res["rows"]
    return {"parts": _md(["object", "seed", "faces", "components", "true parts", "parts ≥ 3 %", "all parts",
                          "matched area", "threshold", "s"],
                         [[r["object"], str(r["seed"]), str(r["faces"]), str(r["components"]), str(r["true_parts"]),
                           str(r["significant"]), str(r["parts"]), f"{r['matched']:.2f}", f"{r['threshold']:.2f}",
                           f"{r['seconds']:.2f}"] for r in rows]),
            "parts.summary": bench_parts.summary(rows)}


def parts_thesis(res: dict) -> dict[str, str]:
    import bench_parts

    return {"parts_thesis.summary": bench_parts.summary(res["rows"])}


def active(res: dict) -> dict[str, str]:
    import bench_active

    rows = res["rows"]
    return {"active": bench_active.table(rows), "active.summary": bench_active.summary(rows)}


def pick(res: dict) -> dict[str, str]:
    names = {"reconstructed": "the reconstruction", "truth": "the true objects"}
    srows = []
    for physics, s in res["summary"].items():
        per = s["per_object"]
        srows.append([names.get(physics, physics), f"**{s['successes']}/{s['picks']} = {100 * s['rate']:.0f} %**",
                      ", ".join(f"**{v}**" if v == 0 else str(v) for v in per.values()),
                      f"{s['stays_put']}/{s['picks']}"])
    objs = ", ".join("T" if n == "t" else n for n in next(iter(res["summary"].values()))["per_object"])
    summary = _md(["physics on", "success (target ≥ 90 %)", f"per object ({objs})", "still in place at rest"], srows)

    def f(x):
        return "—" if x is None else f"{x:.1f}"

    rows = []
    for r in res["rows"]:
        g = r["goal"]
        rows.append([r["object"], f"{g[0]:+.2f}, {g[1]:.2f}", r["physics"], "yes" if r["success"] else "**no**",
                     f(r["release_error_mm"]), f(r["tilt_deg"]), f(r["slip_mm"]), f(r["error_mm"]),
                     "yes" if r["stays"] else "no", r["why"]])
    return {"pick.summary": summary,
            "pick.rows": _md(["object", "goal (x, y)", "physics", "success", "at release mm", "tilt °", "slip mm",
                              "at rest mm", "stays", "note"], rows)}


def live(res: dict) -> dict[str, str]:
    rows = [[str(r["v"]), r["stages"], f"{r['median_ms']:.3f}", f"{r['p99_ms']:.3f}", f"{r['mean_ms']:.3f}",
             f"{100 * r['core_share_500hz']:.1f} %", f"{r['mpts_per_s']:.2f}"] for r in res["rows"]]
    out = {"live": _md(["v", "stages", "per scan median ms", "p99 ms", "mean ms", "share of one core at 500 Hz",
                        "M points/s"], rows)}
    if "offline" in res and "paced" in res:
        o, p = res["offline"], res["paced"]
        out["live.offline"] = (
            f"Offline on the same scans (transform + graph + scan-grid mesh, one thread): {o['total_s']:.2f} s = "
            f"{o['mpts_per_s']:.2f} M points/s; the live mesh equals the offline one: **{o['mesh_equal']}**. The "
            f"simulator paced in real time (190 Hz, {p['scans']} scans): latency median {p['latency_ms_median']:.2f} ms, "
            f"p99 {p['latency_ms_p99']:.2f} ms, fell behind on {p['fell_behind_scans']} scans.")
    return out


def rig(res: dict) -> dict[str, str]:
    rows = []
    for t in res["timing"]:
        what = f"{t['speed_m_s']:.1f} m/s"
        if t["minimum_latencies_given"]:
            what += ", minimum latencies given (`?latency_ms=`)"
        if t["encoder_sync"]:
            what += ", encoder on the scanner (`?encoder_sync=x,10`, two passes), nothing given"
        fit = f"{t['clock_fit']['median_mm']:.3f} / {t['clock_fit']['p99_mm']:.3f} mm"
        if t["encoder_sync"]:
            fit = f"**{fit}** (offset found {t['encoder_offset_ms']:+.2f} ms)"
        sl, al = t["scanner_latency_ms"], t["arm_latency_ms"]
        rows.append([what, f"{sl[0]:.1f}–{sl[1]:.1f} ms", f"{al[0]:.1f}–{al[1]:.1f} ms", fit,
                     f"{100 * t['clock_fit']['within_1mm']:.0f} %",
                     f"{t['naive']['median_mm']:.3f} / {t['naive']['p99_mm']:.3f} mm",
                     f"{100 * t['naive']['within_1mm']:.1f} %"])
    out = {"rig.timing": _md(["speed", "scanner latency", "arm latency", "clock fit: median / p99", "≤ 1 mm",
                              "naive: median / p99", "≤ 1 mm"], rows)}
    if "load" in res:
        r = res["load"]
        mem = r["peak_rss_mb_each_minute"]
        lat = r["latency_ms"]
        out["rig.load"] = _md(["what", "measured", "target"], [
            ["telegrams dropped by lamina (counter gaps)",
             f"**{r['telegrams_lost']}** ({r['telegrams_corrupt']} corrupt, {r['reconnects']} reconnects)",
             "nothing dropped — " + ("**met**" if r["telegrams_lost"] == 0 else "**not met**")],
            ["CPU, decode + sync + cloud",
             f"**{r['decode_sync_cloud_cpu_percent_of_one_core']:.1f} %** of one core (decode "
             f"{r['decode_cpu_percent_of_one_core']:.1f} %, sync + cloud {r['assembler_cpu_percent_of_one_core']:.1f} %)",
             "≤ 10 % — " + ("**met**" if r["decode_sync_cloud_cpu_percent_of_one_core"] <= 10 else "**not met**")],
            ["CPU, the whole process (sockets, threads, raw capture too)",
             f"{r['process_cpu_percent_of_one_core']:.1f} % of one core", ""],
            ["latency, telegram arrival → points", f"**p50 {lat['p50']:.2f} ms, p99 {lat['p99']:.2f} ms** (max "
             f"{lat['max']:.0f} ms)", "p99 ≤ 5 ms — " + ("**met**" if lat["p99"] <= 5 else "**not met**")],
            ["peak memory, each minute", ", ".join(f"{m:.0f}" for m in mem) + " MB",
             "bounded — " + ("**met**" if mem and max(mem) <= 1.2 * mem[0] else "**not met**")],
            ["scanner drift fitted on the last 20 s",
             "—" if r["drift_ppm_last_window"] is None else f"{r['drift_ppm_last_window']:+.1f} ppm", ""],
            ["scans, points", f"{r['scans_decoded']} scans, {r['points'] / 1e6:.0f} M points, raw capture "
             f"{r['raw_mb'] / 1e3:.1f} GB", ""]])
    return out


def pcl(res: dict) -> dict[str, str]:
    rows = [[f"{r['dataset']} ({r['points']})", r["step"], r["params"], f"{r['lamina_s']:.4f}", f"{r['pcl_s']:.4f}",
             _bold(r["speedup"]), str(r["lamina"]), str(r["pcl"])] for r in res["rows"]]
    return {"pcl": _md(["dataset", "step", "parameters", "lamina 1 core (s)", "PCL 1.13 (s)", "PCL / lamina",
                        "lamina result", "PCL result"], rows)}


def batch(res: dict) -> dict[str, str]:
    loop = res["runs"]["sequential loop"]["seconds"]
    one = res["runs"].get("ray --workers 1", {}).get("seconds")
    rows = []
    for name, r in res["runs"].items():
        up = loop / r["seconds"]
        rows.append([name, f"{r['seconds']:.1f}", str(r["tasks"]), _bold(up, 1.7),
                     f"{one / r['seconds']:.2f}×" if one and name.startswith("ray") else "—",
                     {True: "yes", False: "**no**"}.get(r.get("same_files"), "(the reference)"),
                     f"{r['to_tasks_mb_per_log']:.1f} / {r['from_tasks_mb_per_log']:.1f}" if r["tasks"] else "—"])
    st = res["seconds_per_log_by_stage"]
    text = (f"Per log: a {res['sizes']['log_mb']:.1f} MB log in, {res['sizes']['outputs_mb']:.1f} MB of files out; "
            f"task time {sum(st.values()):.1f} s on one core ({', '.join(f'{k} {v:.2f} s' for k, v in st.items())}). "
            f"Ray's cost per task: {1e3 * res['ray_overhead_per_task_s']:.0f} ms of the one-worker batch's time "
            f"spent in no task (scheduling, the object store, the driver writing and hashing the files), "
            f"{1e3 * res['ray_vs_loop_per_task_s']:+.0f} ms per task against the plain loop's time; an empty task's "
            f"round trip {1e3 * res['ray_empty_task_s']:.2f} ms.")
    return {"batch": _md(["run", "seconds", "tasks", "speed-up over the loop (target ≥ 1.7× on 2)",
                          "over Ray on 1 worker", "same files as the loop", "MB to / from tasks per log"], rows),
            "batch.text": text}


RENDER: dict[str, Callable[[dict], dict[str, str]]] = {
    "kernels": kernels, "foundation": foundation, "pipeline": pipeline, "knn": knn, "mesh": mesh, "calib": calib,
    "classify": classify, "parts": parts, "parts_thesis": parts_thesis, "pick": pick, "live": live, "rig": rig, "active": active,
    "batch": batch, "pcl": pcl,
}


def render(bench: str, res: dict) -> dict[str, str]:
    """The tables of one benchmark's results (name → Markdown)."""
    return RENDER[bench](res)


def tables(collect: bool = True) -> tuple[dict[str, str], list[str]]:
    """Every table the JSON files at hand give, and the benchmarks without results;
    ``collect`` first gathers criterion's last run into kernels.json."""
    if collect:
        collect_kernels()
    got, missing = {}, []
    for bench in RENDER:
        p = OUT / f"{bench}.json"
        if not p.exists():
            missing.append(bench)
            continue
        got.update(render(bench, json.loads(p.read_text())))
    return got, missing


def main(argv: list[str]) -> int:
    check = "--check" in argv
    got, missing = tables(collect=not check)
    text = DOCS.read_text()
    stale, unknown, seen = [], [], set()

    def sub(m: re.Match) -> str:
        name = m.group(2)
        seen.add(name)
        if name not in got:
            if name.split(".")[0] not in missing:
                unknown.append(name)
            return m.group(0)
        new = got[name] + "\n"
        if new != m.group(3):
            stale.append(name)
        return m.group(1) + new + m.group(4)

    new_text = MARK.sub(sub, text)
    for name in unknown:
        print(f"docs/benchmarks.md: table '{name}' has no renderer output", file=sys.stderr)
    for bench in missing:
        print(f"note: no bench/out/{bench}.json: its tables are left as they are", file=sys.stderr)
    unplaced = sorted(set(got) - seen)
    if unplaced:
        print(f"note: tables with no place in docs/benchmarks.md: {', '.join(unplaced)}", file=sys.stderr)
    if check:
        for name in stale:
            print(f"docs/benchmarks.md: table '{name}' differs from bench/out", file=sys.stderr)
        return 1 if stale or unknown else 0
    if new_text != text:
        DOCS.write_text(new_text)
    print(f"docs/benchmarks.md: {len(stale)} tables updated ({', '.join(stale) or 'none'})")
    return 1 if unknown else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))


