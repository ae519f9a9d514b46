"""`lamina report DIR`: one self-contained HTML page (nothing fetched at view time) of
what a lamina run left in DIR — renders of the cloud, the objects, the meshes and the
closed meshes from three viewpoints (PNG, drawn here by a small z-buffered splat
renderer), plots (inline SVG: per-stage timings of the segmentation, the distribution of
each mesh's distance to the scene's truth, the kNN benchmark when its results are at
hand), and the tables of summary.json, the evaluation and the picks.

Must not: recompute the pipeline (it reads what DIR holds; the error histograms sample
the meshes and the truth it finds there).
"""

from __future__ import annotations

import base64
import html
import json
import os
import struct
import zlib
from pathlib import Path

import numpy as np

from . import _lamina
from ._errors import InvalidInputError
from .workspace import Workspace, object_files, write_text_atomic

__all__ = ["png_bytes", "render", "write_report"]

VIEWS = {"front": (np.radians(-90), np.radians(25)), "side": (np.radians(0), np.radians(25)),
         "above": (np.radians(-90), np.radians(80))}


def png_bytes(rgb: np.ndarray) -> bytes:
    """An H × W × 3 uint8 image as PNG (filter 0 rows, zlib)."""
    h, w, _ = rgb.shape
    raw = b"".join(b"\x00" + rgb[y].tobytes() for y in range(h))

    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))


def _rot(azim: float, elev: float) -> np.ndarray:
    """Camera rows (right, up, toward the camera) for a camera at azimuth ``azim`` and
    elevation ``elev`` looking at the origin, z up."""
    eye = np.array([np.cos(elev) * np.cos(azim), np.cos(elev) * np.sin(azim), np.sin(elev)])
    right = np.cross(-eye, [0.0, 0.0, 1.0])
    right = right / np.linalg.norm(right) if np.linalg.norm(right) > 1e-9 else np.array([1.0, 0.0, 0.0])
    up = np.cross(right, -eye)
    return np.array([right, up, eye])


def render(points: np.ndarray, colors: np.ndarray, view: str = "front", size=(360, 270),
           normals: np.ndarray | None = None, radius: int = 1) -> np.ndarray:
    """Orthographic splats of ``points`` (n × 3) in ``colors`` (n × 3, 0–1) seen from
    ``view`` (front, side, above), nearest first per pixel; shaded by ``normals`` if given."""
    w, h = size
    img = np.full((h, w, 3), 255, dtype=np.uint8)
    ok = np.all(np.isfinite(points), axis=1)
    p, c = points[ok], colors[ok]
    if len(p) == 0:
        return img
    r = _rot(*VIEWS[view])
    q = (p - p.mean(0)) @ r.T
    span = max(np.ptp(q[:, 0]) / (w - 8), np.ptp(q[:, 1]) / (h - 8), 1e-12)
    x = ((q[:, 0] - q[:, 0].min()) / span + 4 + (w - 8 - np.ptp(q[:, 0]) / span) / 2).astype(int)
    y = (h - 1 - ((q[:, 1] - q[:, 1].min()) / span + 4 + (h - 8 - np.ptp(q[:, 1]) / span) / 2)).astype(int)
    if normals is not None:
        n = normals[ok] @ r.T
        shade = 0.35 + 0.65 * np.abs(n[:, 2]) / np.maximum(np.linalg.norm(n, axis=1), 1e-12)
        c = c * shade[:, None]
    order = np.argsort(q[:, 2])  # farthest first: the nearest is written last and wins
    rgb = (np.clip(c[order], 0, 1) * 255).astype(np.uint8)
    for dx in range(-radius + 1, radius):
        for dy in range(-radius + 1, radius):
            img[np.clip(y[order] + dy, 0, h - 1), np.clip(x[order] + dx, 0, w - 1)] = rgb
    return img


PALETTE = np.array([[0.90, 0.35, 0.20], [0.20, 0.55, 0.85], [0.30, 0.70, 0.35], [0.85, 0.65, 0.15],
                    [0.60, 0.35, 0.75], [0.15, 0.70, 0.70], [0.80, 0.30, 0.55], [0.45, 0.45, 0.45]])


def _height_colors(p):
    z = p[:, 2]
    t = (z - np.nanmin(z)) / max(np.nanmax(z) - np.nanmin(z), 1e-12)
    return np.stack([0.2 + 0.7 * t, 0.35 + 0.3 * (1 - abs(2 * t - 1)), 0.9 - 0.7 * t], axis=1)


def _dense(v, f, n=60000, seed=0):
    """Points sampled on a mesh by area, with their faces' normals (to splat it closed)."""
    from .evaluation import sample_surface

    try:
        return sample_surface(v, f, n, seed)
    except ValueError:  # no area: its vertices, unshaded
        return v, np.zeros_like(v)


def _img(rgb, alt):
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{base64.b64encode(png_bytes(rgb)).decode()}">'


def _svg_bars(title, labels, values, unit, width=520):
    if not values:
        return ""
    h = 22 * len(values) + 40
    vmax = max(max(values), 1e-12)
    rows = "".join(
        f'<text x="4" y="{34 + 22 * i}" font-size="12">{html.escape(str(lb))}</text>'
        f'<rect x="150" y="{22 + 22 * i}" width="{(width - 260) * v / vmax:.1f}" height="16" fill="#3a7bd5"/>'
        f'<text x="{156 + (width - 260) * v / vmax:.1f}" y="{34 + 22 * i}" font-size="12">{v:.3g} {unit}</text>'
        for i, (lb, v) in enumerate(zip(labels, values)))
    return (f'<figure><svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{h}">'
            f'<text x="4" y="14" font-size="13" font-weight="bold">{html.escape(title)}</text>{rows}</svg></figure>')


def _svg_hist(title, data: dict, unit="mm", bins=30, width=520, height=220):
    """Overlaid histograms (step lines) of several samples."""
    allv = np.concatenate([v for v in data.values() if len(v)]) if data else np.array([])
    if allv.size == 0:
        return ""
    hi = float(np.percentile(allv, 99)) or 1.0
    edges = np.linspace(0, hi, bins + 1)
    paths = []
    legend = []
    ymax = max(np.histogram(v, edges)[0].max() / max(len(v), 1) for v in data.values() if len(v))
    for k, (name, v) in enumerate(data.items()):
        if not len(v):
            continue
        hist = np.histogram(np.clip(v, 0, hi), edges)[0] / len(v)
        col = "#%02x%02x%02x" % tuple((PALETTE[k % len(PALETTE)] * 255).astype(int))
        pts = " ".join(f"{40 + (width - 60) * i / bins:.1f},{height - 30 - (height - 60) * hh / ymax:.1f} "
                       f"{40 + (width - 60) * (i + 1) / bins:.1f},{height - 30 - (height - 60) * hh / ymax:.1f}"
                       for i, hh in enumerate(hist))
        paths.append(f'<polyline fill="none" stroke="{col}" stroke-width="1.6" points="{pts}"/>')
        legend.append(f'<text x="{width - 150}" y="{30 + 14 * k}" font-size="11" fill="{col}">{html.escape(name)}</text>')
    axis = (f'<line x1="40" y1="{height - 30}" x2="{width - 20}" y2="{height - 30}" stroke="#000"/>'
            f'<text x="40" y="{height - 12}" font-size="11">0</text>'
            f'<text x="{width - 60}" y="{height - 12}" font-size="11">{hi:.3g} {unit}</text>')
    return (f'<figure><svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}">'
            f'<text x="4" y="14" font-size="13" font-weight="bold">{html.escape(title)}</text>'
            f'{axis}{"".join(paths)}{"".join(legend)}</svg></figure>')


def _table(rows: list[dict], cols: list[str] | None = None) -> str:
    if not rows:
        return ""
    cols = cols or list(rows[0].keys())

    def fmt(x):
        if isinstance(x, float):
            return f"{x:.4g}"
        if isinstance(x, (list, dict)):
            return html.escape(json.dumps(x)[:80])
        return html.escape(str(x))
    head = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
    body = "".join("<tr>" + "".join(f"<td>{fmt(r.get(c, ''))}</td>" for c in cols) + "</tr>" for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def _truth_for(truths: list, v: np.ndarray):
    """The scene object (name, (V, F)) of ``truths`` nearest in x, y to the mesh."""
    if not truths:
        return None, None
    c = v.mean(0)[:2]
    return min(truths, key=lambda t: np.linalg.norm(t[1][0].mean(0)[:2] - c))


def write_report(d: str | os.PathLike, out: str | os.PathLike | None = None, bench: str | os.PathLike | None = None) -> Path:
    """Writes DIR/report.html (or ``out``) and returns its path."""
    from .cloud import Cloud

    ws = Workspace(d)
    d = ws.root
    if not d.is_dir():
        raise FileNotFoundError(2, "no such directory", str(d))
    out = Path(out) if out else ws.report
    parts = [f"<h1>lamina report: {html.escape(str(d))}</h1>"]
    found = 0
    # the cloud
    cloud_file = next((p for p in (ws.cloud_ply, ws.cloud_ply.with_suffix(".pcd")) if p.exists()), None)
    if cloud_file:
        c = Cloud.read(cloud_file)
        p = c.points
        if len(p) > 400_000:
            p = p[np.random.default_rng(0).choice(len(p), 400_000, replace=False)]
        parts.append(f"<h2>Cloud ({len(c)} points)</h2>" + "".join(
            _img(render(p, _height_colors(p), v), f"cloud, {v}") for v in VIEWS))
        found += 1
    # the segmented objects
    objs = object_files(ws.segment)
    if objs:
        pts, cols = [], []
        for k, f in enumerate(objs):
            q = Cloud.read(f.path).points
            pts.append(q)
            cols.append(np.tile(PALETTE[k % len(PALETTE)], (len(q), 1)))
        P, C = np.vstack(pts), np.vstack(cols)
        parts.append(f"<h2>Objects ({len(objs)})</h2>" + "".join(_img(render(P, C, v), f"objects, {v}") for v in VIEWS))
        found += 1
    # summary tables
    for sf in (ws.segment / "summary.json", d / "summary.json"):
        if sf.exists():
            s = json.loads(sf.read_text())
            parts.append(f"<h2>{html.escape(str(sf.relative_to(d)))}</h2>")
            if "stages" in s:
                parts.append(_table(s["stages"]))
                parts.append(_svg_bars("segmentation: seconds per stage", [x["name"] for x in s["stages"]],
                                       [float(x.get("seconds", 0.0)) for x in s["stages"]], "s"))
            if "clusters" in s and isinstance(s["clusters"], list) and s["clusters"] and isinstance(s["clusters"][0], dict):
                parts.append(_table(s["clusters"]))
            flat = {k: v for k, v in s.items() if not isinstance(v, (list, dict))}
            if flat:
                parts.append(_table([flat]))
            found += 1
    # meshes: renders, evaluation against the truth (truth/NN_name.ply), error histograms
    truths = [(p.stem, _lamina.read_mesh(os.fspath(p))) for p in ws.truth_files()]
    for folder, title in ((ws.meshes, "Meshes"), (ws.closed, "Closed meshes")):
        sub = folder.name
        meshes = [o.path for o in object_files(folder)]
        if not meshes:
            continue
        parts.append(f"<h2>{title}</h2>")
        evals, hist = [], {}
        for k, mf in enumerate(meshes):
            v, fc = _lamina.read_mesh(os.fspath(mf))
            if len(fc) == 0:
                continue
            sp, sn = _dense(v, fc, seed=k)
            col = np.tile(PALETTE[k % len(PALETTE)], (len(sp), 1))
            parts.append(f"<h3>{html.escape(mf.name)} ({len(fc)} triangles)</h3>" + "".join(
                _img(render(sp, col, vw, normals=sn, radius=2), f"{sub}/{mf.name}, {vw}") for vw in VIEWS))
            name, truth = _truth_for(truths, v)
            if truth is not None:
                from .evaluation import evaluate

                e = evaluate((v, fc), truth, samples=20_000)
                evals.append({"mesh": mf.name, "truth": name, "chamfer_mm": 1e3 * e["chamfer_l1"],
                              "accuracy_mm": 1e3 * e["accuracy"], "completeness_mm": 1e3 * e["completeness"],
                              "F@2mm": e["fscore"][1]["f"], "watertight": e["topology"]["watertight"]})
                tp, _ = _dense(truth[0], truth[1], n=50_000, seed=99)
                idx, dist = _lamina.knn(np.ascontiguousarray(tp), 1, np.ascontiguousarray(sp[:20_000]))
                hist[mf.name] = 1e3 * np.asarray(dist)[:, 0]
        if evals:
            parts.append(_table(evals))
            parts.append(_svg_hist(f"{title}: distance of the mesh to the truth", hist))
        found += 1
    # parts: each closed object's (parts/object_NN/), or a `lamina parts` folder's mesh
    from .parts import part_areas, part_labels, read_labelled_ply

    labelled: list[tuple[str, Path, int | None]] = []
    if ws.parts.is_dir():
        labelled = [(f.name, f.path, f.number) for f in object_files(ws.closed)]
    if (d / "labelled.ply").exists():
        labelled.append(("labelled.ply", d / "labelled.ply", None))
    shown = []
    for k, (name, path, number) in enumerate(labelled):
        if number is not None:
            v, fc = _lamina.read_mesh(os.fspath(path))
            lab = part_labels(ws.closed, number, len(fc))
            if lab is None:
                continue
        else:
            v, fc, lab = read_labelled_ply(path)
        areas = part_areas(v, fc, lab)
        sp, sn = _dense(v, fc, seed=k)
        cen = np.ascontiguousarray(v[fc].mean(axis=1))
        idx, _ = _lamina.knn(cen, 1, np.ascontiguousarray(sp))
        col = PALETTE[lab[np.asarray(idx)[:, 0]] % len(PALETTE)]
        legend = ", ".join(f"{p}: {1e4 * a:.1f} cm²" for p, a in enumerate(areas))
        shown.append(f"<h3>{html.escape(name)}: {len(areas)} parts ({html.escape(legend)})</h3>" + "".join(
            _img(render(sp, col, vw, normals=sn, radius=2), f"parts of {name}, {vw}") for vw in VIEWS))
    if shown:
        parts.append("<h2>Parts</h2>" + "".join(shown))
        found += 1
    # picks
    picks = ws.pick_reports()
    if picks:
        rows = []
        for pr in picks:
            r = json.loads(pr.read_text())
            rows.append({"object": pr.parent.name, "success": r["success"], "stays_put": r.get("stays_put"),
                         "release_error_mm": 1e3 * r.get("release_error_m", float("nan")),
                         "grasp_score": r["grasp"]["score"], "duration_s": r["duration_s"]})
        parts.append("<h2>Pick and place</h2>" + _table(rows))
        found += 1
    # the kNN benchmark, if its results are at hand
    bench = Path(bench) if bench else None
    kf = bench / "knn.json" if bench else None
    if kf and kf.exists():
        k = json.loads(kf.read_text())
        rows = [r for r in k["rows"] if "graph" in r]
        parts.append("<h2>kNN benchmark (bench/out/knn.json)</h2>")
        parts.append(_svg_bars("proximity graph: µs per query", [r["experiment"] for r in rows],
                               [r["graph"]["query_us"] for r in rows], "µs"))
        kiddo = [r for r in rows if "kiddo" in r]
        parts.append(_svg_bars("kiddo: µs per query", [r["experiment"] for r in kiddo],
                               [r["kiddo"]["query_us"] for r in kiddo], "µs"))
        found += 1
    if not found:
        raise InvalidInputError(f"{d}: nothing to report (no cloud.ply, segment/, meshes/, closed/, parts/, "
                                "labelled.ply, pick/ or summary.json)")
    page = ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>lamina report</title><style>"
            "body{font-family:sans-serif;margin:2em;max-width:1200px}img{margin:4px;border:1px solid #ccc}"
            "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:2px 6px;font-size:13px}"
            "figure{display:inline-block;margin:6px}</style></head><body>" + "\n".join(parts)
            + "<script>window.addEventListener('load',()=>{const i=[...document.images];"
              "document.body.dataset.images=i.length;"
              "document.body.dataset.imagesOk=i.every(x=>x.complete&&x.naturalWidth>0)?'yes':'no';});</script>"
            + "</body></html>")
    write_text_atomic(out, page)
    return out
