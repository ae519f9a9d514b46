"""Scan logs (``.carmen``) and trajectories (``.path``), and the log → cloud transform."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import _lamina
from .cloud import Cloud


@dataclass
class ScanLog:
    """S scans of N readings and the tool pose of each.

    Attributes
    ----------
    ranges : ndarray ``S × N`` (metres; invalid readings such as 0 or NaN kept)
    poses : ndarray ``S × 6``: x, y, z (m), α, β, γ (rad, ZYZ) of the tool in the base frame
    stamps : ndarray ``S`` (seconds; NaN where the log has none)
    """

    ranges: np.ndarray
    poses: np.ndarray
    stamps: np.ndarray

    def __len__(self) -> int:
        return int(self.poses.shape[0])

    @classmethod
    def read(cls, path: str | os.PathLike) -> "ScanLog":
        """Reads a ``.carmen`` log in the thesis form (``FLASER`` / ``ODOM`` lines)."""
        return cls(*_lamina.read_carmen(os.fspath(path)))

    def write(self, path: str | os.PathLike) -> None:
        """Writes the ``.carmen`` log atomically, numbers in round-trip precision."""
        _lamina.write_carmen(
            os.fspath(path),
            np.ascontiguousarray(self.ranges, dtype=np.float64),
            np.ascontiguousarray(self.poses, dtype=np.float64),
            np.ascontiguousarray(self.stamps, dtype=np.float64),
        )

    def to_cloud(self, scanner=None, hand_eye=None, threads: int = 0) -> Cloud:
        """Points in the base frame: valid readings only, scan by scan, ray by ray.

        Examples
        --------
        >>> import numpy as np, lamina
        >>> log = ScanLog(np.full((1, 141), 1.0), np.zeros((1, 6)), np.zeros(1))
        >>> len(log.to_cloud())
        141
        """
        return transform(self.ranges, self.poses, scanner, hand_eye, threads)


def transform(ranges, poses, scanner=None, hand_eye=None, threads: int = 0) -> Cloud:
    """Ranges (``S × N``) at tool poses (``S × 6``, m/rad ZYZ) → cloud in the base frame,
    with viewpoint, scan and ray index per point. ``threads=0`` uses every core."""
    d = _lamina.transform(
        np.ascontiguousarray(ranges, dtype=np.float64),
        np.ascontiguousarray(poses, dtype=np.float64),
        scanner,
        hand_eye,
        threads,
    )
    return Cloud._from_core(d)


@dataclass
class Trajectory:
    """A ``.path``: poses (``P × 6``, mm and degrees ZYZ) and the ``P − 1`` segments
    between them (``laser_on, steps, speed``)."""

    poses_mm_deg: np.ndarray
    segments: np.ndarray

    @classmethod
    def read(cls, path: str | os.PathLike) -> "Trajectory":
        return cls(*_lamina.read_path(os.fspath(path)))

    def write(self, path: str | os.PathLike) -> None:
        _lamina.write_path(
            os.fspath(path),
            np.ascontiguousarray(self.poses_mm_deg, dtype=np.float64),
            np.ascontiguousarray(self.segments, dtype=np.float64),
        )

    @property
    def duration(self) -> float:
        """Seconds the rig model takes to run the whole trajectory (laser on or off)."""
        return _lamina.trajectory_duration(np.ascontiguousarray(self.poses_mm_deg, dtype=np.float64),
                                           np.ascontiguousarray(self.segments, dtype=np.float64))

    @property
    def acquisitions(self) -> int:
        """Number of scans the trajectory takes."""
        s = self.segments
        return int(s[s[:, 0] != 0, 1].sum()) if len(s) else 0


def scanner_beside(log: str | os.PathLike) -> Path | None:
    """The scanner model a log's writer left beside it: ``STEM.scanner.toml`` (``lamina
    import``) or ``scanner.toml`` (``lamina acquire``); None when there is neither."""
    log = Path(log)
    for p in (log.with_name(f"{log.stem}.scanner.toml"), log.with_name("scanner.toml")):
        if p.is_file():
            return p
    return None


def read_cloud(path: str | os.PathLike, hand_eye: str | os.PathLike | None = None,
               scanner: str | os.PathLike | None = None) -> Cloud:
    """The cloud of an input file: a ``.carmen`` log projected to the base frame (with the
    hand-eye file ``hand_eye``, else the thesis's; the scanner model ``scanner``, else the
    one beside the log, else the thesis's LMS400), or a ``.ply``/``.pcd``/``.obj`` cloud.
    What every command that takes a log or a cloud reads it with."""
    from ._errors import InvalidInputError
    from ._lamina import HandEye

    path = Path(path)
    if path.suffix.lower() == ".carmen":
        from .bag import read_scanner

        lg = ScanLog.read(path)
        scanner = scanner or scanner_beside(path)
        sc = read_scanner(scanner) if scanner is not None else None
        if sc is not None and lg.ranges.shape[1] != sc.rays:
            raise InvalidInputError(f"{path}: {lg.ranges.shape[1]} readings per scan, but {scanner} describes {sc.rays} rays")
        return lg.to_cloud(sc, HandEye.load(os.fspath(hand_eye)) if hand_eye is not None else HandEye())
    if path.suffix.lower() in (".ply", ".pcd", ".obj"):
        if hand_eye is not None:
            raise InvalidInputError("--hand-eye applies to .carmen logs only")
        return Cloud.read(path)
    raise InvalidInputError(f"{path}: input must be a .carmen log or a .ply, .pcd or .obj cloud")
