"""Scan logs (``.carmen``) and trajectories (``.path``), and the log → cloud transform."""

from __future__ import annotations

import os
from dataclasses import dataclass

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
