"""Shared fixtures: the ../shared/data set (skip when absent, fail when
LAMINA_REQUIRE_SHARED=1), running the CLI in a subprocess, geometry oracles."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
SHARED = Path(os.environ.get("LAMINA_SHARED_DATA", ROOT.parent / "shared" / "data"))


def shared_path(rel: str) -> Path:
    p = SHARED / rel
    if not p.exists():
        if os.environ.get("LAMINA_REQUIRE_SHARED") == "1":
            pytest.fail(f"{p} is required (LAMINA_REQUIRE_SHARED=1) but absent")
        pytest.skip(f"{p} is absent (the shared data set lives beside the repository)")
    return p


@pytest.fixture
def shared():
    return shared_path


def run_cli(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    # a wide console: rich wraps at 80 columns without a terminal, and where a line breaks
    # would then depend on the length of the test's temporary paths
    env = {**os.environ, "COLUMNS": "400"}
    return subprocess.run(
        [sys.executable, "-m", "lamina.cli", *args], capture_output=True, text=True, timeout=timeout, env=env
    )


@pytest.fixture
def cli():
    return run_cli


def json_result(r: subprocess.CompletedProcess, command: str) -> dict:
    """The one JSON object a ``--json`` run printed (nothing else on stdout), validated
    against the command's documented schema (``lamina schema COMMAND``)."""
    import json

    import jsonschema
    from lamina.cli.schemas import schema

    assert r.returncode in (0, 3), r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == 1, r.stdout[:2000]
    d = json.loads(lines[0])
    jsonschema.validate(d, schema(command))
    return d


def point_triangle_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Distance from point p (3,) to each triangle (a, b, c: m × 3), by the Voronoi-region
    method (Ericson, Real-Time Collision Detection §5.1.5), vectorised."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = (ab * ap).sum(1), (ac * ap).sum(1)
    bp = p - b
    d3, d4 = (ab * bp).sum(1), (ac * bp).sum(1)
    cp = p - c
    d5, d6 = (ab * cp).sum(1), (ac * cp).sum(1)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    out = np.empty(len(a))
    q = np.empty_like(a)
    done = np.zeros(len(a), bool)

    def take(mask, pts):
        m = mask & ~done
        q[m] = pts[m]
        done[m] = True

    take((d1 <= 0) & (d2 <= 0), a)
    take((d3 >= 0) & (d4 <= d3), b)
    take((d6 >= 0) & (d5 <= d6), c)
    with np.errstate(divide="ignore", invalid="ignore"):
        v = d1 / (d1 - d3)
        take((vc <= 0) & (d1 >= 0) & (d3 <= 0), a + v[:, None] * ab)
        w = d2 / (d2 - d6)
        take((vb <= 0) & (d2 >= 0) & (d6 <= 0), a + w[:, None] * ac)
        w2 = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        take((va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0), b + w2[:, None] * (c - b))
        den = 1.0 / (va + vb + vc)
        v3, w3 = vb * den, vc * den
        take(np.ones(len(a), bool), a + ab * v3[:, None] + ac * w3[:, None])
    out[:] = np.linalg.norm(q - p, axis=1)
    return out


def ray_hits(o: np.ndarray, d: np.ndarray, a, b, c, eps=1e-12) -> np.ndarray:
    """Möller–Trumbore: parameter t of the hit of o + t·d with each triangle (inf if none)."""
    e1, e2 = b - a, c - a
    pv = np.cross(d, e2)
    det = (e1 * pv).sum(1)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        s = o - a
        u = (s * pv).sum(1) * inv
        qv = np.cross(s, e1)
        v = (qv * d).sum(1) * inv
        t = (e2 * qv).sum(1) * inv
    ok = (np.abs(det) > eps) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
    return np.where(ok, t, np.inf)


def box_mesh(lo, hi):
    """A closed, outward-oriented box (8 vertices, 12 triangles)."""
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    v = np.array([[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
                  [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]], float)
    f = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                  [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]], np.uint32)
    return v, f
