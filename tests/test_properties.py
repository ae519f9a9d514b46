"""Property tests (hypothesis) on the geometric core: random and degenerate clouds — a
handful of points, all at one spot, on a line, on a plane, with NaN and ±inf, huge and
tiny coordinates — through every filter, segmentation step and mesher, each under a
timeout. Every call either returns a result that keeps its promises (indices in range,
finite output, kNN equal to brute force) or raises lamina's InvalidInputError; nothing
panics (LaminaError "internal error"), hangs or returns garbage."""

import numpy as np
import pytest

hyp = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from lamina import InvalidInputError, LaminaError, _lamina  # noqa: E402

SETTINGS = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)


@st.composite
def clouds(draw):
    n = draw(st.integers(0, 60))
    kind = draw(st.sampled_from(["random", "one spot", "line", "plane", "nan", "huge", "tiny", "grid"]))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    p = rng.normal(size=(n, 3))
    if kind == "one spot":
        p[:] = rng.normal(size=3)
    elif kind == "line":
        p = np.outer(rng.normal(size=n), rng.normal(size=3))
    elif kind == "plane":
        p[:, 2] = 0.0
    elif kind == "nan" and n:
        bad = rng.random(n) < 0.3
        p[bad, rng.integers(0, 3)] = rng.choice([np.nan, np.inf, -np.inf])
    elif kind == "huge":
        p *= 1e9
    elif kind == "tiny":
        p *= 1e-12
    elif kind == "grid":
        p = np.round(p * 2) / 2  # many exact duplicates
    return np.ascontiguousarray(p, dtype=np.float64)


def _ok_or_invalid(f, *a, **k):
    try:
        return f(*a, **k)
    except InvalidInputError:
        return None
    except LaminaError as e:  # "internal error" means a panic was caught: a bug
        raise AssertionError(f"{f.__name__}: {e}") from None


def _finite_rows(p):
    return p[np.all(np.isfinite(p), axis=1)]


@pytest.mark.timeout(120)
@SETTINGS
@given(clouds())
def test_filters(p):
    n = len(p)
    for f, a, k in [
        (_lamina.pass_through, (p,), dict(axis="z", min=-1.0, max=1.0)),
        (_lamina.crop_box, (p, [-1, -1, -1], [1, 1, 1]), {}),
        (_lamina.statistical_outlier, (p,), dict(mean_k=5)),
        (_lamina.radius_outlier, (p, 0.5, 2), {}),
    ]:
        idx = _ok_or_invalid(f, *a, **k)
        if isinstance(idx, tuple):
            idx = idx[0]
        if idx is not None:
            idx = np.asarray(idx)
            assert idx.size == 0 or (idx.min() >= 0 and idx.max() < n)
            assert np.all(np.isfinite(p[idx]))
    v = _ok_or_invalid(_lamina.voxel_grid, _lamina.Cloud(p), [0.5, 0.5, 0.5])
    if v is not None:
        assert np.all(np.isfinite(np.asarray(v.points)))
    _ok_or_invalid(_lamina.estimate_normals, p, k=5)
    _ok_or_invalid(_lamina.moving_least_squares, p, 0.5)


@pytest.mark.timeout(120)
@SETTINGS
@given(clouds(), st.integers(1, 8))
def test_knn_matches_brute_force(p, k):
    r = _ok_or_invalid(_lamina.knn, p, k)
    if r is None:
        return
    dist = r[1]
    f = np.all(np.isfinite(p), axis=1)
    q = p[f]
    if len(q) == 0:
        return
    # for every finite point: the k smallest distances to the finite points, by brute force
    d = np.sqrt(((q[:, None, :] - q[None, :, :]) ** 2).sum(-1))
    kk = min(k, len(q))
    want = np.sort(d, axis=1)[:, :kk]
    got = np.asarray(dist)[f][:, :kk]
    assert np.allclose(got, want, rtol=1e-9, atol=1e-9 * max(1.0, np.abs(q).max()))


@pytest.mark.timeout(120)
@SETTINGS
@given(clouds())
def test_segmentation_steps(p):
    r = _ok_or_invalid(_lamina.ransac_plane, p, 0.05, iterations=200)
    if r is not None and r[0] is not None:
        coef = np.asarray(r[0])
        assert np.all(np.isfinite(coef))
    c = _ok_or_invalid(_lamina.euclidean_clusters, p, 0.5)
    if c is not None:
        seen = np.concatenate([np.asarray(x) for x in c]) if len(c) else np.array([], int)
        assert len(np.unique(seen)) == len(seen)  # a point is in one cluster at most
        assert seen.size == 0 or seen.max() < len(p)
    q = _finite_rows(p)
    _ok_or_invalid(_lamina.convex_hull_2d, np.ascontiguousarray(q[:, :2]))
    _ok_or_invalid(_lamina.convex_hull_3d, np.ascontiguousarray(q))


@pytest.mark.timeout(180)
@SETTINGS
@given(clouds(), st.integers(1, 6))
def test_meshers(p, rows):
    n = len(p)
    scan = (np.arange(n) % rows).astype(np.uint32)
    ray = (np.arange(n) // rows).astype(np.uint32)
    vp = np.ascontiguousarray(np.tile([0.0, 0.0, 5.0], (n, 1)) + 0.001 * np.arange(n)[:, None])
    c = _lamina.Cloud(p, viewpoints=vp, scan=scan, ray=ray)
    for f in (_lamina.scan_grid_mesh, _lamina.viewpoint_mesh):
        m = _ok_or_invalid(f, c)
        if m is not None:
            faces = np.asarray(m.faces)
            assert faces.size == 0 or faces.max() < len(m.vertices)
            assert np.all(np.isfinite(m.vertices))
    m = _ok_or_invalid(_lamina.proximity_mesh, c)
    if m is not None:
        assert np.all(np.isfinite(np.asarray(m.vertices)))
    # the closing on a bounded, coarse grid (degenerate clouds must not blow up its memory)
    m = _ok_or_invalid(_lamina.watertight_mesh, c, voxel=0.05, max_vertices=2_000_000)
    if m is not None:
        v, f = m
        assert np.all(np.isfinite(v)) and (f.size == 0 or f.max() < len(v))
