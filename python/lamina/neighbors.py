"""Neighbour search: lamina's exact proximity graph, the thesis's original graph, and a
kd-tree — all over clouds in scan order (``lamina knn``).

``ProximityGraph`` keeps every point's v nearest neighbours exact while scans are
inserted and points removed (docs/neighbors.md gives the invariant and its proof);
``ThesisGraph`` is Alg. 4.8–4.11 as the thesis wrote them (approximate, for Table 5.1);
``KdTree`` is lamina's exact kd-tree.
"""

from __future__ import annotations

import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import _lamina
from ._errors import InvalidInputError
from ._lamina import KdTree, ProximityGraph, ThesisGraph
from .cloud import Cloud
from .workspace import FILE_MODE

__all__ = ["ProximityGraph", "ThesisGraph", "KdTree", "graph_from_cloud", "graph_from_log", "thesis_graph_from_cloud", "knn", "Neighbors", "METHODS"]

METHODS = ("graph", "kdtree", "thesis")


def graph_from_cloud(cloud: Cloud, v: int = 10, **kw) -> ProximityGraph:
    """lamina's proximity graph over ``cloud``, scan by scan when the cloud knows its
    scans (any cloud works; scan order only makes it faster). Node i is point i."""
    return ProximityGraph.from_cloud(cloud._core(), v=v, **kw)


def graph_from_log(log, scanner=None, hand_eye=None, v: int = 10, **kw) -> ProximityGraph:
    """lamina's proximity graph over a :class:`~lamina.ScanLog`, scan by scan; node i is
    point i of ``log.to_cloud(scanner, hand_eye)`` (what ``lamina transform`` writes)."""
    return graph_from_cloud(log.to_cloud(scanner, hand_eye), v=v, **kw)


def _runs(scan: np.ndarray) -> list[tuple[int, int]]:
    return _lamina.scan_runs(np.ascontiguousarray(scan, dtype=np.uint32))


def thesis_graph_from_cloud(cloud: Cloud, **kw) -> ThesisGraph:
    """The thesis's graph over a cloud in scan order (Alg. 4.8 scan by scan).

    Raises ValueError for a cloud without scan ids: the thesis's seeds come from the
    scan structure (use :func:`graph_from_cloud`, which works on any cloud)."""
    if cloud.scan is None:
        raise InvalidInputError("the thesis's graph needs the scan order (a .carmen log or a cloud with scan ids); "
                         "lamina's graph works on any cloud")
    g = ThesisGraph(**kw)
    pts = np.ascontiguousarray(cloud.points, dtype=np.float64)
    for a, b in _runs(np.asarray(cloud.scan)):
        g.insert_scan(pts[a:b])
    return g


@dataclass
class Neighbors:
    """The k nearest *other* points of every point: ``indices`` (n × k int64, −1 where
    missing), ``distances`` (n × k metres, ascending, inf where missing)."""

    indices: np.ndarray
    distances: np.ndarray
    seconds_build: float
    seconds_query: float
    method: str

    def write(self, path: str | os.PathLike) -> None:
        """``.npz`` with indices, distances, seconds_build, seconds_query, method, k
        (written to a temporary file and moved in: nothing partial)."""
        path = Path(path)
        fd, tmp = tempfile.mkstemp(prefix=".lamina-", suffix=".npz", dir=path.parent or ".")
        os.fchmod(fd, FILE_MODE)   # as `touch` would make it, not mkstemp's 0600
        os.close(fd)
        try:
            np.savez(tmp, indices=self.indices, distances=self.distances, seconds_build=self.seconds_build,
                     seconds_query=self.seconds_query, method=self.method, k=self.indices.shape[1])
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise


def _drop_self(idx: np.ndarray, dist: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """From k + 1 neighbours that usually include the query itself, the k others."""
    n = idx.shape[0]
    me = idx == np.arange(n)[:, None]
    has = me.any(axis=1)
    # rows without the point itself (a duplicate took its place): drop the last instead
    me[~has, -1] = True
    keep = ~me
    return idx[keep].reshape(n, k), dist[keep].reshape(n, k)


def knn(cloud: Cloud, k: int, method: str = "graph", threads: int = 0, v: int | None = None) -> Neighbors:
    """k nearest other points of every point, by ``graph`` (lamina's exact proximity
    graph, v = max(k, 10) unless given), ``kdtree`` (exact) or ``thesis`` (Alg. 4.10 on
    the thesis's graph, approximate)."""
    from .interop import as_cloud

    cloud = as_cloud(cloud)
    if k < 1:
        raise InvalidInputError(f"k = {k} must be ≥ 1")
    if method not in METHODS:
        raise InvalidInputError(f"method '{method}' is not one of {', '.join(METHODS)}")
    pts = np.ascontiguousarray(cloud.points, dtype=np.float64)
    t0 = time.perf_counter()
    g: ProximityGraph | ThesisGraph
    if method == "graph":
        g = graph_from_cloud(cloud, v=v or min(max(k, 10), 64))
        t1 = time.perf_counter()
        idx, dist = g.knn_all(k, threads)
    elif method == "thesis":
        g = thesis_graph_from_cloud(cloud, v=v or 10)
        t1 = time.perf_counter()
        idx, dist = g.knn_all(k, threads)
    else:
        if k + 1 > len(pts):
            raise InvalidInputError(f"k = {k} needs more than {len(pts)} points")
        t = KdTree(pts)
        t1 = time.perf_counter()
        idx, dist = _drop_self(*t.knn(pts, k + 1, threads), k)
    t2 = time.perf_counter()
    return Neighbors(idx, dist, t1 - t0, t2 - t1, method)
