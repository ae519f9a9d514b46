"""Object classes from closed meshes (issue 7, part 2): shape descriptors, a database
built from labelled examples, and nearest-neighbour classification with a score.

The descriptor of a mesh (docs/classification.md): the histogram of the geodesic
integral μ over the surface (Hilaga's invariant, from the core's Reeb-graph module —
the distribution of μ, not the Reeb graph's topology), Osada's D2 shape distribution
(distances between random surface points, normalised by their maximum), and the sorted
principal extents, area and volume (the objects' physical size, which a calibrated
scanner measures). Descriptors are compared by L1 distance on the histograms plus a
weighted relative distance on the sizes; a query takes the class of its nearest example,
with a score in (0, 1]: 1 − d_best / d_other (the margin to the nearest example of another
class).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from . import _lamina
from ._errors import InvalidInputError
from .workspace import write_text_atomic

__all__ = ["descriptor", "distance", "graph_distance", "Database", "classify", "clutter_layout", "scan_clutter"]

MU_BINS = 16
D2_BINS = 32
D2_PAIRS = 20_000
#: the class database's file format, and the version of :func:`descriptor` (raise it
#: whenever a change to it moves the numbers: a database of other descriptors is refused)
DB_FORMAT = 1
DESCRIPTOR_VERSION = 1


def _sample(v: np.ndarray, f: np.ndarray, n: int, seed: int) -> np.ndarray:
    """``n`` points by area: the core's sampler (``TriMesh::sample_surface``)."""
    return _lamina.mesh_sample_surface(v, f, n, seed)[0]


def descriptor(vertices, faces, seed: int = 0) -> dict:
    """The descriptor of a closed mesh: ``mu`` (16-bin area-weighted histogram of μ),
    ``d2`` (32 bins), ``size`` (sorted principal extents, m; area, m²; volume, m³)."""
    v = np.ascontiguousarray(vertices, dtype=np.float64)
    f = np.ascontiguousarray(faces, dtype=np.uint32)
    if len(f) == 0:
        raise InvalidInputError("descriptor: the mesh has no faces")
    r = _lamina.segment_parts(v, f, bases=48, levels=8, min_area=0.03)
    mu = np.asarray(r.mu)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    fmu = mu[f].mean(axis=1)
    h_mu, _ = np.histogram(fmu, bins=MU_BINS, range=(0.0, 1.0), weights=area)
    # the parts graph's nodes: per part its share of the area and of μ's extent (the
    # length of the arc it is, Hilaga's second attribute)
    fp = np.asarray(r.face_part)
    nodes = []
    for k in range(r.parts):
        sel = fp == k
        if sel.any():
            nodes.append([float(area[sel].sum()), float(fmu[sel].max() - fmu[sel].min())])
    na = np.array(nodes) if nodes else np.zeros((0, 2))
    if len(na):
        na = na / np.maximum(na.sum(axis=0), 1e-12)
    # three independent draws: the two ends of the D2 pairs, and the points for the extents
    p, q = _sample(v, f, D2_PAIRS, 3 * seed), _sample(v, f, D2_PAIRS, 3 * seed + 1)
    d = np.linalg.norm(p - q, axis=1)
    h_d2, _ = np.histogram(d / d.max(), bins=D2_BINS, range=(0.0, 1.0))
    pts = _sample(v, f, 5000, 3 * seed + 2)
    ev = np.linalg.eigvalsh(np.cov((pts - pts.mean(0)).T))
    ext = np.sort(4.0 * np.sqrt(np.maximum(ev, 0.0)))[::-1]
    vol = abs(_lamina.mesh_mass_properties(v, f)[0])
    return {"mu": (h_mu / h_mu.sum()).tolist(), "d2": (h_d2 / h_d2.sum()).tolist(),
            "size": [*ext.tolist(), float(area.sum()), vol], "parts": na.tolist()}


def graph_distance(x: list, y: list) -> float:
    """1 − the similarity of two parts graphs by Hilaga's node matching: parts paired
    greedily, most similar first, a pair scoring ½ min(area shares) + ½ min(μ-extent
    shares); in [0, 1], 0 for graphs alike. (Hilaga's matching also walks the graph's
    topology, pairing only neighbours of matched nodes; this pairs the nodes alone.)"""
    a, b = np.asarray(x, float).reshape(-1, 2), np.asarray(y, float).reshape(-1, 2)
    if len(a) == 0 or len(b) == 0:
        return 1.0
    sim = 0.5 * np.minimum(a[:, None, 0], b[None, :, 0]) + 0.5 * np.minimum(a[:, None, 1], b[None, :, 1])
    total = 0.0
    for _ in range(min(len(a), len(b))):
        i, j = np.unravel_index(int(np.argmax(sim)), sim.shape)
        total += float(sim[i, j])
        sim[i, :], sim[:, j] = -1.0, -1.0
    return float(max(0.0, 1.0 - total))


def distance(x: dict, y: dict) -> float:
    """L1 between the histograms (each in [0, 2]) plus the parts graphs' distance
    (:func:`graph_distance`, in [0, 1]; left out when either has no ``parts``) plus the
    mean relative difference of the size features (log ratio of extents, area and the
    cube root of volume)."""
    h = np.abs(np.subtract(x["mu"], y["mu"])).sum() + np.abs(np.subtract(x["d2"], y["d2"])).sum()
    if "parts" in x and "parts" in y:
        h += graph_distance(x["parts"], y["parts"])
    sx, sy = np.array(x["size"], float), np.array(y["size"], float)
    sx[4], sy[4] = np.cbrt(sx[4]), np.cbrt(sy[4])
    sx[3], sy[3] = np.sqrt(sx[3]), np.sqrt(sy[3])
    s = np.abs(np.log(np.maximum(sx, 1e-9) / np.maximum(sy, 1e-9))).mean()
    return float(h + 2.0 * s)


class Database:
    """Labelled descriptors; JSON on disk (``{"format", "descriptor_version", "lamina",
    "examples": [{"label", "descriptor", "source"}]}``). A file of another format or
    descriptor version is refused, naming the command that rebuilds it."""

    def __init__(self, examples: list[dict] | None = None):
        self.examples = examples or []

    def add(self, label: str, vertices, faces, source: str = "", seed: int = 0) -> None:
        self.examples.append({"label": label, "descriptor": descriptor(vertices, faces, seed), "source": source})

    def labels(self) -> list[str]:
        return sorted({e["label"] for e in self.examples})

    def save(self, path: str | os.PathLike) -> None:
        from . import __version__

        write_text_atomic(path, json.dumps({"format": DB_FORMAT, "descriptor_version": DESCRIPTOR_VERSION,
                                            "lamina": __version__, "examples": self.examples}, indent=1))

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Database":
        try:
            d = json.loads(Path(path).read_text())
            if not isinstance(d, dict):
                raise TypeError("not an object")
            made = (d.get("format"), d.get("descriptor_version"))
            if "examples" in d and made != (DB_FORMAT, DESCRIPTOR_VERSION):
                by = f"lamina {d['lamina']}" if isinstance(d.get("lamina"), str) else "an older lamina"
                raise InvalidInputError(
                    f"{path}: a class database of format {made[0]}, descriptor version {made[1]} (made by {by}); "
                    f"this lamina reads format {DB_FORMAT}, descriptor version {DESCRIPTOR_VERSION}: rebuild it with "
                    f"`lamina classify --db {path} --build-db`")
            ex = d["examples"]
            for e in ex:
                if not {"label", "descriptor"} <= set(e) or not {"mu", "d2", "size"} <= set(e["descriptor"]):
                    raise KeyError("label/descriptor")
        except (json.JSONDecodeError, KeyError, TypeError) as e:
            raise InvalidInputError(f"{path}: not a lamina class database ({e})") from None
        return cls(ex)


def classify(vertices, faces=None, db: Database | None = None, seed: int = 0) -> dict:
    """``{"label", "score", "distance", "nearest": [(label, distance), ...]}`` for a mesh:
    ``(vertices, faces, db)``, or ``(mesh, db=db)`` with any mesh of :mod:`lamina.interop`."""
    from .interop import mesh_arrays

    if isinstance(faces, Database):
        db, faces = faces, None
    if db is None:
        raise InvalidInputError("classify needs a class database (db=…)")
    vertices, faces = mesh_arrays(vertices, faces)
    if len(db.labels()) < 1:
        raise InvalidInputError("the class database is empty")
    q = descriptor(vertices, faces, seed)
    ds = sorted(((distance(q, e["descriptor"]), e["label"]) for e in db.examples))
    best_d, best = ds[0]
    other = next((d for d, lab in ds if lab != best), None)
    score = 1.0 if other is None or other == 0 else max(0.0, 1.0 - best_d / other)
    return {"label": best, "score": score, "distance": best_d, "nearest": [(lab, d) for d, lab in ds[:5]]}


BUILTIN_CLASSES = ("doll", "jug", "horse", "table", "t")
# the poses the built-in database is made from: (yaw °, noise seed, passes)
TRAIN_POSES = ((0, 1, 1), (90, 2, 2), (180, 3, 1), (270, 4, 2))


def scan_builtin(name: str, yaw: float, seed: int, passes: int, workdir: str | os.PathLike):
    """A noisy simulated scan of one built-in object (alone on the table, turned by
    ``yaw``), its readings above the table smoothed and closed: the mesh a robot would
    classify (``(V, F)``)."""
    from .cloud import Cloud
    from .reconstruct import smooth, watertight
    from .sim import load_scene, simulate

    p = Path(workdir) / f"{name}_{yaw:g}_{seed}_{passes}.toml"
    p.write_text(f'[[object]]\nbuiltin = "{name}"\nposition = [0.0, 0.9]\nrotation_zyz_deg = [{yaw}, 0, 0]\n')
    res = simulate(load_scene(str(p)), passes=passes, spacing=0.002, seed=seed)
    c = smooth(res.cloud, 0.015)
    assert c.viewpoints is not None and c.scan is not None and c.ray is not None   # a simulated cloud has them
    keep = c.points[:, 2] > 0.005  # the table top is z = 0
    c = Cloud(points=c.points[keep], viewpoints=c.viewpoints[keep], scan=c.scan[keep], ray=c.ray[keep])
    w = watertight(c, floor=0.0, min_component=0.02)
    return w.vertices, w.faces


# the cluttered tables the built-in database adds (layout and noise seeds); the
# benchmark's held-aside tables use others
TRAIN_CLUTTER = (201, 202)
TABLE_HALF = (0.6, 0.4)     # the default table: 1.2 × 0.8 m …
TABLE_CENTRE = (0.0, 0.9)   # … centred here (sim.Table's defaults)
SWEPT_X = 0.45              # |x − centre| the tabletop's sweep covers (its scan lines run along y)


def clutter_layout(seed: int, classes=BUILTIN_CLASSES, gap: float = 0.06, edge: int = 2) -> list[tuple]:
    """A cluttered table: ``classes`` in a random order with random yaws, ``(name, x, y,
    yaw °)`` (x, y: the footprint's centre), all within the x range the tabletop's sweep
    covers (:data:`SWEPT_X`). The first ``edge`` objects stand against the table's front
    or back edge (their footprint 5 mm from it); the others are packed in between, their
    footprints (axis-aligned boxes of the turned object) at least ``gap`` apart from every
    other — near enough that neighbours hide parts of each other from the scanner, far
    enough for the segmentation's 3 cm clustering to keep them apart. Rejection sampling,
    at most 2000 draws per object (then an error: the table is too small)."""
    from .sim import load_scene

    rng = np.random.default_rng(seed)
    names = [classes[i] for i in rng.permutation(len(classes))]
    hy, (cx, cy) = TABLE_HALF[1], TABLE_CENTRE
    placed: list[tuple[str, float, float, float, float, float]] = []
    for k, name in enumerate(names):
        (_, v, _), = load_scene(f"builtin:{name}").objects()
        xy = v[:, :2] - v[:, :2].mean(0)
        for _ in range(2000):
            yaw = float(rng.uniform(0.0, 360.0))
            c, s_ = np.cos(np.radians(yaw)), np.sin(np.radians(yaw))
            rot = np.column_stack([c * xy[:, 0] - s_ * xy[:, 1], s_ * xy[:, 0] + c * xy[:, 1]])
            ex, ey = (rot.max(0) - rot.min(0)) / 2.0
            x = float(rng.uniform(-SWEPT_X + ex, SWEPT_X - ex))
            if k < edge:
                y = (hy - ey - 0.005) * (1.0 if rng.random() < 0.5 else -1.0)
            else:
                # packed towards the middle: neighbours close on every side
                y = float(rng.uniform(-0.7 * hy + ey, 0.7 * hy - ey)) if 0.7 * hy > ey else 0.0
            if all(abs(x - px) >= ex + pex + gap or abs(y - py) >= ey + pey + gap
                   for _, px, py, _, pex, pey in placed):
                placed.append((name, x, y, yaw, ex, ey))
                break
        else:
            raise InvalidInputError(f"clutter layout {seed}: no room for the {name}")
    return [(n, cx + x, cy + y, yaw) for n, x, y, yaw, _, _ in placed]


def clutter_scene(seed: int, workdir: str | os.PathLike, classes=BUILTIN_CLASSES) -> Path:
    """:func:`clutter_layout` ``seed`` as a scene file (with the default table) in
    ``workdir``; its path."""
    p = Path(workdir) / f"clutter_{seed}.toml"
    # (a scene file without [table] has none); the footprint's centre is where the scene
    # puts the bounding box's centre
    (cx, cy), (hx, hy) = TABLE_CENTRE, TABLE_HALF
    table = f"[table]\nheight = 0.0\ncenter = [{cx}, {cy}]\nsize = [{2 * hx}, {2 * hy}]\n\n"
    p.write_text(table + "".join(
        f'[[object]]\nbuiltin = "{n}"\nposition = [{x:.6f}, {y:.6f}]\nrotation_zyz_deg = [{yaw:.4f}, 0, 0]\n\n'
        for n, x, y, yaw in clutter_layout(seed, classes)))
    return p


def scan_clutter(seed: int, workdir: str | os.PathLike, classes=BUILTIN_CLASSES) -> list[tuple]:
    """The objects of :func:`clutter_layout` ``seed``, scanned (one pass, LMS400 noise of
    ``seed``), segmented among each other and closed as the pipeline closes them:
    ``[(true name, V, F), ...]`` (the name of the scene object under each closing)."""
    from .reconstruct import reconstruct_objects
    from .segmentation import segment
    from .sim import load_scene, simulate, sweep

    p = clutter_scene(seed, workdir, classes)
    # the tabletop's sweep: every cluttered table scanned as the tabletop is
    res = simulate(load_scene(str(p)), sweep(load_scene("builtin:tabletop")), seed=seed)
    seg = segment(res.cloud)
    meshes = reconstruct_objects({f"object_{i:02d}": c for i, c in enumerate(seg.clusters)}, res.cloud, seg.leaf,
                                 method="watertight", floor=0.0, min_component=0.02)
    return [(res.object_under(m.vertices)[0], m.vertices, m.faces) for m in meshes.values() if len(m.faces)]


def builtin_database(poses=TRAIN_POSES, classes=BUILTIN_CLASSES, clutter=TRAIN_CLUTTER, progress=None) -> Database:
    """The database of the built-in objects, each scanned alone at ``poses`` and among the
    others on the cluttered tables ``clutter`` (:func:`clutter_layout` seeds).
    ``progress(done, total)`` after each scan."""
    import tempfile

    db = Database()
    total, done = len(classes) * len(poses) + len(clutter), 0

    def tick() -> None:
        nonlocal done
        done += 1
        if progress is not None:
            progress(done, total)

    with tempfile.TemporaryDirectory() as d:
        for name in classes:
            for yaw, seed, passes in poses:
                v, f = scan_builtin(name, yaw, seed, passes, d)
                db.add(name, v, f, f"builtin:{name} yaw {yaw} seed {seed} passes {passes}")
                tick()
        for seed in clutter:
            for name, v, f in scan_clutter(seed, d, classes):
                if name in classes:
                    db.add(name, v, f, f"clutter {seed}")
            tick()
    return db
