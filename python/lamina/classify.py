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

__all__ = ["descriptor", "distance", "Database", "classify"]

MU_BINS = 16
D2_BINS = 32
D2_PAIRS = 20_000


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
    r = _lamina.segment_parts(v, f, bases=48, levels=8, min_area=0.0)
    mu = np.asarray(r.mu)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    fmu = mu[f].mean(axis=1)
    h_mu, _ = np.histogram(fmu, bins=MU_BINS, range=(0.0, 1.0), weights=area)
    # three independent draws: the two ends of the D2 pairs, and the points for the extents
    p, q = _sample(v, f, D2_PAIRS, 3 * seed), _sample(v, f, D2_PAIRS, 3 * seed + 1)
    d = np.linalg.norm(p - q, axis=1)
    h_d2, _ = np.histogram(d / d.max(), bins=D2_BINS, range=(0.0, 1.0))
    pts = _sample(v, f, 5000, 3 * seed + 2)
    ev = np.linalg.eigvalsh(np.cov((pts - pts.mean(0)).T))
    ext = np.sort(4.0 * np.sqrt(np.maximum(ev, 0.0)))[::-1]
    vol = abs(_lamina.mesh_mass_properties(v, f)[0])
    return {"mu": (h_mu / h_mu.sum()).tolist(), "d2": (h_d2 / h_d2.sum()).tolist(),
            "size": [*ext.tolist(), float(area.sum()), vol]}


def distance(x: dict, y: dict) -> float:
    """L1 between the histograms (each in [0, 2]) plus the mean relative difference of the
    size features (log ratio of extents, area and the cube root of volume)."""
    h = np.abs(np.subtract(x["mu"], y["mu"])).sum() + np.abs(np.subtract(x["d2"], y["d2"])).sum()
    sx, sy = np.array(x["size"], float), np.array(y["size"], float)
    sx[4], sy[4] = np.cbrt(sx[4]), np.cbrt(sy[4])
    sx[3], sy[3] = np.sqrt(sx[3]), np.sqrt(sy[3])
    s = np.abs(np.log(np.maximum(sx, 1e-9) / np.maximum(sy, 1e-9))).mean()
    return float(h + 2.0 * s)


class Database:
    """Labelled descriptors; JSON on disk (``{"examples": [{"label", "descriptor", "source"}]}``)."""

    def __init__(self, examples: list[dict] | None = None):
        self.examples = examples or []

    def add(self, label: str, vertices, faces, source: str = "", seed: int = 0) -> None:
        self.examples.append({"label": label, "descriptor": descriptor(vertices, faces, seed), "source": source})

    def labels(self) -> list[str]:
        return sorted({e["label"] for e in self.examples})

    def save(self, path: str | os.PathLike) -> None:
        write_text_atomic(path, json.dumps({"examples": self.examples}, indent=1))

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Database":
        try:
            d = json.loads(Path(path).read_text())
            ex = d["examples"]
            for e in ex:
                if not {"label", "descriptor"} <= set(e) or not {"mu", "d2", "size"} <= set(e["descriptor"]):
                    raise KeyError("label/descriptor")
        except (json.JSONDecodeError, KeyError, TypeError) as e:
            raise InvalidInputError(f"{path}: not a lamina class database ({e})") from None
        return cls(ex)


def classify(vertices, faces, db: Database, seed: int = 0) -> dict:
    """``{"label", "score", "distance", "nearest": [(label, distance), ...]}`` for a mesh."""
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


def builtin_database(poses=TRAIN_POSES, classes=BUILTIN_CLASSES) -> Database:
    """The database of the built-in objects, each scanned at ``poses``."""
    import tempfile

    db = Database()
    with tempfile.TemporaryDirectory() as d:
        for name in classes:
            for yaw, seed, passes in poses:
                v, f = scan_builtin(name, yaw, seed, passes, d)
                db.add(name, v, f, f"builtin:{name} yaw {yaw} seed {seed} passes {passes}")
    return db
