"""Parts benchmark (issue 16): composite objects whose true parts are known by
construction — the built-in objects (each built of primitives: the T, the small table,
the doll, the jug as a mug) and composites of our own (a snowman, an L-bracket, a stool,
a spray bottle, a dumbbell, at two sizes and poses) — each scanned from four sides with
LMS400 noise, closed by the watertight closing, split by `lamina.parts`.

Per scan: the closing's components; the parts holding ≥ 3 % of the area against the
construction's primitive count; the fraction of the area in the part matched to its
true primitive (the best one-to-one matching of parts to primitives by shared area; a
face's true primitive is the nearest outer-surface sample of the construction). Per
object, two scans (other yaw and noise seed): the same significant part count, and the
matched parts' areas within 10 %. Also the time of `segment_parts` per closing.

The four passes look at each object from four sides, 40° from the vertical at the ends
of each pass (half-length 0.9 m, aim ratio 0.15); the table and the stool, whose legs
stand under a top, from low sweeps, 58° (half-length 1.5 m, aim ratio 0.05). With
`--thesis`, the thesis sweep instead (aim ratio 0.5, at most about 15° from the
vertical: vertical faces seen grazing), the table and the stool at 40° — the setup of
the runs before 2026-12-22 (bench/out/parts_thesis.json).

    .venv/bin/python bench/bench_parts.py            # ~8 min; bench/out/parts.json
    .venv/bin/python bench/bench_parts.py --thesis   # bench/out/parts_thesis.json
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "python"))
sys.path.insert(0, str(HERE))
import lamina  # noqa: E402
from common import machine  # noqa: E402
from lamina.parts import segment_parts  # noqa: E402
from lamina.reconstruct import watertight  # noqa: E402

SIGNIFICANT = 0.03


# --- primitives (closed, outward, in metres) ---------------------------------------
def box(lo, hi):
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    v = np.array([[lo[0] if i & 1 == 0 else hi[0], lo[1] if i & 2 == 0 else hi[1], lo[2] if i & 4 == 0 else hi[2]]
                  for i in range(8)])
    f = np.array([[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
                  [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]])
    return _subdivide(v, f, 3)


def _subdivide(v, f, times):
    """Each triangle into four, ``times`` times (midpoints shared through unique edges)."""
    for _ in range(times):
        e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
        uniq, inv = np.unique(e, axis=0, return_inverse=True)
        mids = len(v) + inv.reshape(3, -1).T  # per face: mid of (0,1), (1,2), (2,0)
        v = np.vstack([v, (v[uniq[:, 0]] + v[uniq[:, 1]]) / 2])
        ab, bc, ca = mids[:, 0], mids[:, 1], mids[:, 2]
        f = np.vstack([np.c_[f[:, 0], ab, ca], np.c_[ab, f[:, 1], bc], np.c_[ca, bc, f[:, 2]], np.c_[ab, bc, ca]])
    return v, f


def revolve(profile, seg=48, axis="z"):
    """A closed surface of revolution about z through the origin from (r, z) points,
    bottom pole first, top pole last."""
    inner = profile[1:-1]
    v = [[0.0, 0.0, profile[0][1]]]
    for r, z in inner:
        for j in range(seg):
            a = 2 * np.pi * j / seg
            v.append([r * np.cos(a), r * np.sin(a), z])
    top = len(v)
    v.append([0.0, 0.0, profile[-1][1]])
    ring = lambda i, j: 1 + i * seg + j % seg  # noqa: E731
    f = [[0, ring(0, j + 1), ring(0, j)] for j in range(seg)]
    for i in range(len(inner) - 1):
        for j in range(seg):
            a, b, c, d = ring(i, j), ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j)
            f += [[a, b, c], [a, c, d]]
    f += [[top, ring(len(inner) - 1, j), ring(len(inner) - 1, j + 1)] for j in range(seg)]
    return np.array(v), np.array(f)


def sphere(c, r):
    prof = [(r * np.cos(a), r * np.sin(a)) for a in np.linspace(-np.pi / 2, np.pi / 2, 25)]
    prof[0], prof[-1] = (0.0, -r), (0.0, r)
    v, f = revolve(prof)
    return v + np.asarray(c), f


def cylinder(c, r, h, axis=2):
    prof = [(0.0, 0.0)] + [(r, z) for z in np.linspace(0, h, 9)] + [(0.0, h)]
    v, f = revolve(prof)
    if axis != 2:  # z → axis (a right-handed cyclic permutation keeps the orientation)
        v = np.roll(v, axis + 1, axis=1)
    return v + np.asarray(c), f


def composite(parts):
    vs, fs, n = [], [], 0
    for v, f in parts:
        vs.append(v)
        fs.append(f + n)
        n += len(v)
    return np.vstack(vs), np.vstack(fs)


def snowman(s=1.0):
    return [sphere([0, 0, 0.05 * s], 0.05 * s), sphere([0, 0, 0.125 * s], 0.032 * s)]


def l_bracket(s=1.0):
    return [box([-0.08 * s, -0.02 * s, 0], [0.08 * s, 0.02 * s, 0.03 * s]),
            box([0.05 * s, -0.02 * s, 0.0295 * s], [0.08 * s, 0.02 * s, 0.15 * s])]


def stool(s=1.0):
    seat = cylinder([0, 0, 0.12 * s], 0.07 * s, 0.025 * s)
    legs = [box([x * s - 0.009 * s, y * s - 0.009 * s, 0], [x * s + 0.009 * s, y * s + 0.009 * s, 0.1205 * s])
            for x, y in ((0.045, 0.0), (-0.0225, 0.039), (-0.0225, -0.039))]
    return [seat, *legs]


def spray_bottle(s=1.0):
    return [cylinder([0, 0, 0], 0.035 * s, 0.14 * s),
            box([-0.02 * s, -0.02 * s, 0.1395 * s], [0.02 * s, 0.03 * s, 0.19 * s]),
            cylinder([0, 0.0295 * s, 0.175 * s], 0.007 * s, 0.04 * s, axis=1)]


def dumbbell(s=1.0):
    return [sphere([-0.07 * s, 0, 0.035 * s], 0.035 * s), sphere([0.07 * s, 0, 0.035 * s], 0.035 * s),
            cylinder([-0.045 * s, 0, 0.035 * s], 0.012 * s, 0.09 * s, axis=0)]


OWN = {"snowman": snowman, "l-bracket": l_bracket, "stool": stool, "spray bottle": spray_bottle,
       "dumbbell": dumbbell}
BUILTIN = {"t": 2, "table": 5, "doll": 6, "jug": 2}
LOW = {"table", "stool"}  # legs under a top: seen from low sweeps
#: sweep parameters per setup: (everything else, the LOW objects)
SWEEPS = {
    "sides": ({"half_length": 0.9, "aim_ratio": 0.15}, {"half_length": 1.5, "aim_ratio": 0.05}),
    "thesis": ({}, {"half_length": 0.9, "aim_ratio": 0.15}),
}


def write_obj(path: Path, v, f) -> None:
    with open(path, "w") as fh:
        fh.writelines(f"v {a:.6f} {b:.6f} {c:.6f}\n" for a, b, c in v)
        fh.writelines(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in f)


def primitives(v, f):
    """The construction's primitives: the connected components of its mesh."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]]])
    _, lab = connected_components(coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(len(v), len(v))),
                                  directed=False)
    fl = lab[f[:, 0]]
    return [(v, f[fl == k]) for k in np.unique(fl)]


def winding(points, v, f):
    """The generalized winding number of a closed mesh at each point (1 inside, 0 out)."""
    out = np.zeros(len(points))
    a0, b0, c0 = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    for s in range(0, len(points), 512):
        p = points[s:s + 512, None, :]
        a, b, c = a0[None] - p, b0[None] - p, c0[None] - p
        la, lb, lc = (np.linalg.norm(x, axis=2) for x in (a, b, c))
        det = np.einsum("ijk,ijk->ij", a, np.cross(b, c))
        den = la * lb * lc + np.einsum("ijk,ijk->ij", a, b) * lc + np.einsum("ijk,ijk->ij", b, c) * la \
            + np.einsum("ijk,ijk->ij", c, a) * lb
        out[s:s + 512] = np.arctan2(det, den).sum(axis=1) / (2 * np.pi)
    return out


def truth_labeller(prims):
    """Labels points by their nearest outer-surface sample of the construction."""
    from scipy.spatial import cKDTree
    pts, lab = [], []
    for k, (v, f) in enumerate(prims):
        s = lamina._lamina.mesh_sample_surface(np.ascontiguousarray(v), np.ascontiguousarray(f, dtype=np.uint32),
                                               6000, k)[0]
        inside = np.zeros(len(s), bool)
        for j, (v2, f2) in enumerate(prims):
            if j != k:
                inside |= winding(s, v2, f2) > 0.5
        pts.append(s[~inside])
        lab.append(np.full((~inside).sum(), k))
    tree, lab = cKDTree(np.vstack(pts)), np.concatenate(lab)
    return lambda q: lab[tree.query(q)[1]]


def score(v, f, part, prims):
    from scipy.optimize import linear_sum_assignment
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    truth = truth_labeller(prims)((a + b + c) / 3)
    parts = np.unique(part)
    share = np.array([[area[(part == p) & (truth == t)].sum() for t in range(len(prims))] for p in parts])
    rows, cols = linear_sum_assignment(-share)
    part_area = share.sum(axis=1)
    return {"significant": int((part_area >= SIGNIFICANT * area.sum()).sum()), "parts": int(len(parts)),
            "matched": float(share[rows, cols].sum() / area.sum()),
            "matched_area": {int(cols[i]): float(share[rows[i], cols[i]]) for i in range(len(rows))}}


def components(v, f) -> int:
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]]])
    _, lab = connected_components(coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(len(v), len(v))),
                                  directed=False)
    return len(np.unique(lab[np.unique(f)]))


def scan(scene_path: Path, low: bool, seed: int, setup: str = "sides"):
    scene = lamina.load_scene(str(scene_path))
    kw = SWEEPS[setup][1 if low else 0]
    traj = lamina.sim.sweep(scene, passes=4, spacing=0.002, **kw)
    res = lamina.simulate(scene, traj, seed=seed)
    return scene, watertight(res.cloud, floor=0.0)


def run_one(name, scene_path, low, seed, setup):
    scene, w = scan(scene_path, low, seed, setup)
    _, tv, tf = scene.objects()[0]
    prims = primitives(tv, tf)
    t0 = time.perf_counter()
    r = segment_parts(w.vertices, w.faces)
    secs = time.perf_counter() - t0
    s = score(w.vertices, w.faces, np.asarray(r.face_part), prims)
    return {"object": name, "seed": seed, "true_parts": len(prims), "faces": int(len(w.faces)),
            "components": components(w.vertices, w.faces), "seconds": secs,
            "threshold": r.persistence_threshold, **s}


def main() -> None:
    if sys.argv[1:] not in ([], ["--thesis"]):
        raise SystemExit("usage: bench_parts.py [--thesis]")
    setup = "thesis" if sys.argv[1:] else "sides"
    print(f"machine: {machine()}; sweeps: {setup}\n", flush=True)
    rows = []
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        cases = []
        for name in BUILTIN:
            for k, (yaw, seed) in enumerate(((0, 1), (70, 2))):
                p = d / f"{name}_{k}.toml"
                p.write_text(f'[[object]]\nbuiltin = "{name}"\nposition = [0.0, 0.9]\nrotation_zyz_deg = [{yaw}, 0, 0]\n')
                cases.append((name, p, name in LOW, seed))
        for name, make in OWN.items():
            for size in (1.0, 1.4):
                v, f = composite(make(size))
                obj = d / f"{name.replace(' ', '_')}_{size}.obj"
                write_obj(obj, v, f)
                for k, (yaw, seed) in enumerate(((0, 1), (70, 2))):
                    p = d / f"{obj.stem}_{k}.toml"
                    p.write_text(f'[[object]]\nmesh = "{obj}"\nposition = [0.0, 0.9]\nrotation_zyz_deg = [{yaw}, 0, 0]\n')
                    cases.append((f"{name} ×{size}", p, name in LOW, seed))
        print("| object | seed | faces | components | true parts | parts ≥ 3 % | all parts | matched area | threshold | s |")
        print("|---|---|---|---|---|---|---|---|---|---|", flush=True)
        for name, p, low, seed in cases:
            r = run_one(name, p, low, seed, setup)
            rows.append(r)
            print(f"| {name} | {seed} | {r['faces']} | {r['components']} | {r['true_parts']} | {r['significant']} | "
                  f"{r['parts']} | {r['matched']:.2f} | {r['threshold']:.2f} | {r['seconds']:.2f} |", flush=True)
    (HERE / "out").mkdir(exist_ok=True)
    out = "parts.json" if setup == "sides" else "parts_thesis.json"
    (HERE / "out" / out).write_text(json.dumps({"machine": machine(), "sweeps": setup, "rows": rows}, indent=1))
    print("\n" + summary(rows))


def summary(rows) -> str:
    right = sum(r["significant"] == r["true_parts"] for r in rows)
    good = sum(r["matched"] >= 0.85 for r in rows)
    one = sum(r["components"] == 1 for r in rows)
    by = {}
    for r in rows:
        by.setdefault(r["object"], []).append(r)
    same = 0
    for rs in by.values():
        a, b = rs[0], rs[1]
        ok = a["significant"] == b["significant"] and all(
            k in b["matched_area"] and abs(a["matched_area"][k] - b["matched_area"][k]) <= 0.1 * max(a["matched_area"][k], 1e-12)
            for k in a["matched_area"])
        same += ok
    per_face = np.median([r["seconds"] / r["faces"] for r in rows])
    return (f"right number of significant parts: {right} of {len(rows)} scans; ≥ 85 % of the area matched: {good} of "
            f"{len(rows)}; one component: {one} of {len(rows)}; parts correspond across the two scans of an object: "
            f"{same} of {len(by)}; segment_parts {1e6 * per_face:.1f} µs per face (median; "
            f"{20000 * per_face:.2f} s for 20 000 faces)")


if __name__ == "__main__":
    main()
