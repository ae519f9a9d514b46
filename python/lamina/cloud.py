"""Point clouds with lamina's per-point attributes, and their files (PLY, PCD, OBJ)."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import _lamina

PRECISIONS = ("float", "double")
_PRECISION: ContextVar[str] = ContextVar("lamina_cloud_precision", default="float")


@contextmanager
def write_precision(precision: str) -> Iterator[None]:
    """Within the block, ``Cloud.write`` without a ``precision`` writes at this one
    (``float`` or ``double``): how the CLI's ``--precision`` reaches every file a command
    writes.

    >>> with write_precision("double"):
    ...     pass
    """
    if precision not in PRECISIONS:
        raise _lamina.InvalidInputError(f"precision '{precision}' is not float or double")
    token = _PRECISION.set(precision)
    try:
        yield
    finally:
        _PRECISION.reset(token)


@dataclass
class Cloud:
    """Points (``n × 3``, metres, base frame) and optional per-point attributes.

    Attributes
    ----------
    points : ndarray, ``n × 3`` float64
    normals : ndarray ``n × 3`` or None
    viewpoints : ndarray ``n × 3`` or None
        The sensor centre each point was seen from.
    scan, ray : ndarray ``n`` uint32 or None
        Index of the point's scan, and of its ray within the scan.
    intensity : ndarray ``n`` float64 or None
        The reading's remission as the scanner reports it (PLY/PCD field ``intensity``).
    curvature : ndarray ``n`` float64 or None
        Surface variation λ₀ / (λ₀ + λ₁ + λ₂) where the normal was estimated (PCL's
        ``curvature``).

    Examples
    --------
    >>> import numpy as np
    >>> c = Cloud(np.zeros((2, 3)))
    >>> len(c)
    2
    """

    points: np.ndarray
    normals: np.ndarray | None = None
    viewpoints: np.ndarray | None = None
    scan: np.ndarray | None = None
    ray: np.ndarray | None = field(default=None)
    intensity: np.ndarray | None = None
    curvature: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.points.shape[0])

    @classmethod
    def _from_core(cls, c: _lamina.Cloud) -> "Cloud":
        """The core's cloud as this class (the arrays are shared, not copied)."""
        return cls(points=c.points, normals=c.normals, viewpoints=c.viewpoints, scan=c.scan, ray=c.ray,
                   intensity=c.intensity, curvature=c.curvature)

    def _core(self) -> _lamina.Cloud:
        """The cloud as the core takes it: float64 / uint32 arrays, each checked there, once,
        for one entry per point."""

        def rows(a: np.ndarray | None, what: str) -> np.ndarray | None:
            if a is None:
                return None
            a = np.ascontiguousarray(a, dtype=np.float64)
            if a.size == 0:
                a = a.reshape(0, 3)
            if a.ndim != 2:
                raise _lamina.InvalidInputError(f"{what} must be n × 3, got an array of shape {a.shape}")
            return a

        def flat(a: np.ndarray | None, dtype: type) -> np.ndarray | None:
            return None if a is None else np.ascontiguousarray(a, dtype=dtype).reshape(-1)

        points = rows(self.points, "points")
        assert points is not None  # a Cloud always has points
        return _lamina.Cloud(points, rows(self.normals, "normals"),
                             rows(self.viewpoints, "viewpoints"), flat(self.scan, np.uint32), flat(self.ray, np.uint32),
                             flat(self.intensity, np.float64), flat(self.curvature, np.float64))

    @classmethod
    def read(cls, path: str | os.PathLike) -> "Cloud":
        """Reads ``.ply``, ``.pcd`` or ``.obj`` (``v`` lines)."""
        return cls._from_core(_lamina.read_cloud(os.fspath(path)))

    def write(self, path: str | os.PathLike, encoding: str = "binary", precision: str | None = None) -> None:
        """Writes by extension (``.ply``, ``.pcd``, ``.obj``), atomically, with the field
        names PCL and Open3D read (docs/formats.md).

        ``encoding``: PLY ``ascii`` | ``binary`` | ``binary_big_endian``; PCD ``ascii`` |
        ``binary`` | ``binary_compressed``; ignored for OBJ. ``precision``: ``float``
        (float32, PCL's own width and the only one PCL before 1.14.1 loads) or ``double``
        (every bit of the float64 values); default: ``float``, or the enclosing
        ``write_precision`` block's.
        """
        _lamina.write_cloud(os.fspath(path), self._core(), encoding, precision or _PRECISION.get())

    def select(self, mask_or_index) -> "Cloud":
        """The sub-cloud of a boolean mask or an index array (attributes follow)."""

        def pick(a):
            return None if a is None else a[mask_or_index]

        return Cloud(pick(self.points), pick(self.normals), pick(self.viewpoints), pick(self.scan), pick(self.ray),
                     pick(self.intensity), pick(self.curvature))


LAS_SCALE = 1e-6  # metres per LAS integer step: 1 µm, ±2 km about the offset


def write_las(cloud: Cloud, path: str | os.PathLike) -> None:
    """Writes a LAS 1.4 file (``.las``; ``.laz`` compressed) through ``laspy`` (the ``las``
    extra), atomically: point format 6, coordinates at 1 µm (``LAS_SCALE``) from an offset
    at the cloud's minimum, ``intensity`` the remission rounded and clipped to uint16, and
    extra dimensions ``scan`` and ``ray`` (uint32) when the cloud has them."""
    try:
        import laspy
    except ImportError:
        raise _lamina.InvalidInputError("LAS export needs laspy: pip install 'lamina[las]'") from None
    p = np.asarray(cloud.points, dtype=np.float64)
    if len(p) and not np.isfinite(p).all():
        raise _lamina.InvalidInputError(f"{path}: LAS cannot hold non-finite points ({int((~np.isfinite(p).all(1)).sum())})")
    header = laspy.LasHeader(point_format=6, version="1.4")
    header.offsets = np.floor(p.min(axis=0)) if len(p) else np.zeros(3)
    header.scales = np.full(3, LAS_SCALE)
    extra = [(n, getattr(cloud, n)) for n in ("scan", "ray") if getattr(cloud, n) is not None]
    if extra:
        header.add_extra_dims([laspy.ExtraBytesParams(name=n, type=np.uint32) for n, _ in extra])
    las = laspy.LasData(header)
    las.x, las.y, las.z = p[:, 0], p[:, 1], p[:, 2]
    if cloud.intensity is not None:
        las.intensity = np.clip(np.rint(cloud.intensity), 0, 65535).astype(np.uint16)
    for n, v in extra:
        setattr(las, n, np.asarray(v, dtype=np.uint32))
    from .workspace import staged

    path = Path(path)
    try:
        with staged(path.parent, into={path.name: path}) as stage:
            las.write(os.fspath(stage / path.name))
    except laspy.errors.LaspyException as e:
        raise _lamina.InvalidInputError(f"{path}: {e} (LAZ needs a backend: pip install 'laspy[lazrs]')") from None


def read_pcd(path: str | os.PathLike) -> tuple[Cloud, _lamina.PcdHeader]:
    """Reads a PCD file → (cloud, header: width, height, viewpoint, fields, encoding).
    Non-finite points (holes of organized clouds) are kept."""
    c, h = _lamina.read_pcd(os.fspath(path))
    return Cloud._from_core(c), h
