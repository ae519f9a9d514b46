"""Calibration from Python: absolute orientation (Horn, Umeyama) and the hand-eye
calibration of the laser from scans of a sphere or of the table (``lamina calibrate``).

The estimation runs in the Rust core (``lamina::calib``); this module wraps its results
and writes the hand-eye TOML every command reads with ``--hand-eye``: the transform
(``matrix``, ``range_offset_mm``) and a ``[calibration]`` table with the statistics.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass

import numpy as np

from . import _lamina
from ._lamina import HandEye, Scanner
from .log import ScanLog
from .workspace import write_text_atomic

__all__ = ["Similarity", "absolute_orientation", "Calibration", "calibrate", "calibration_trajectory", "difference",
           "perturbed"]


def _axis_angle(axis, angle: float) -> np.ndarray:
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    k = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * k @ k


def perturbed(hand_eye: HandEye, translation, axis, angle: float) -> HandEye:
    """``hand_eye`` moved by ``translation`` (metres, tool frame) and turned by ``angle``
    (radians) about ``axis`` (tool frame, applied on the left): a rig whose true transform
    differs from the nominal one, for calibration experiments."""
    m = hand_eye.matrix.copy()
    m[:3, :3] = _axis_angle(axis, angle) @ m[:3, :3]
    m[:3, 3] += np.asarray(translation, dtype=np.float64)
    return HandEye(m, range_offset=hand_eye.range_offset)


def difference(a: HandEye, b: HandEye) -> tuple[float, float]:
    """How far apart two hand-eye transforms are: |t_a − t_b| (metres) and the angle of
    R_aᵀ R_b (radians)."""
    ma, mb = a.matrix, b.matrix
    c = (np.trace(ma[:3, :3].T @ mb[:3, :3]) - 1.0) / 2.0
    return float(np.linalg.norm(ma[:3, 3] - mb[:3, 3])), math.acos(min(1.0, max(-1.0, c)))


@dataclass
class Similarity:
    """dst ≈ scale · rotation · src + translation, and the fit's RMS (metres)."""

    rotation: np.ndarray
    translation: np.ndarray
    scale: float
    rms: float

    def apply(self, points: np.ndarray) -> np.ndarray:
        return self.scale * np.asarray(points) @ self.rotation.T + self.translation


def absolute_orientation(src, dst, weights=None, scale: bool = False, method: str = "horn") -> Similarity:
    """The rigid motion (or similarity, ``scale=True``) that best maps ``src`` (n × 3) onto
    ``dst`` in weighted least squares, in closed form: ``method="horn"`` (unit quaternions)
    or ``"umeyama"`` (SVD with the reflection guard). Raises ``InvalidInputError`` for fewer
    than 3 pairs, collinear sources, mismatched sizes or bad weights."""
    w = None if weights is None else np.ascontiguousarray(weights, dtype=np.float64)
    r = _lamina.absolute_orientation(np.ascontiguousarray(src, dtype=np.float64),
                                     np.ascontiguousarray(dst, dtype=np.float64), w, scale, method)
    return Similarity(np.asarray(r.rotation), np.asarray(r.translation), r.scale, r.rms)


def _toml_float(x) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "nan"
    return repr(float(x))


def _toml_str(s: str) -> str:
    """A TOML basic string (JSON's escapes are TOML's)."""
    return json.dumps(s, ensure_ascii=False)


@dataclass
class Calibration:
    """The calibrated hand-eye transform and what backs it (see docs/calibration.md).

    ``report`` (a ``CalibrationReport``) holds: target and its estimate (``centre``/``radius`` or ``normal``/``d``),
    ``std_translation`` (m, along the tool axes) and ``std_rotation`` (rad, about them;
    ``None`` where unobservable), ``std_range_offset``, ``rms`` and ``initial_rms`` (m),
    ``scans``, ``points``, ``condition``, ``lever`` (m) and ``directions`` (each with
    ``kind`` observable/weak/unobservable, ``std``, ``description``, ``advice``).
    """

    hand_eye: HandEye
    report: _lamina.CalibrationReport

    def to_toml(self) -> str:
        r = self.report
        mm = [None if s is None else 1e3 * s for s in r.std_translation]
        deg = [None if s is None else math.degrees(s) for s in r.std_rotation]
        lines = [self.hand_eye.to_toml().rstrip("\n"), "", "[calibration]", f"target = {_toml_str(r.target)}"]
        if r.radius is not None and r.centre is not None:   # a sphere
            lines += [f"radius_mm = {_toml_float(1e3 * r.radius)}",
                      "centre_mm = [" + ", ".join(_toml_float(1e3 * c) for c in r.centre) + "]"]
        elif r.normal is not None and r.d is not None:      # a plane
            lines += ["plane_normal = [" + ", ".join(_toml_float(c) for c in r.normal) + "]",
                      f"plane_d_mm = {_toml_float(1e3 * r.d)}"]
        lines += [
            f"scans = {r.scans}",
            f"points = {r.points}",
            f"rms_mm = {_toml_float(1e3 * r.rms)}",
            f"initial_rms_mm = {_toml_float(1e3 * r.initial_rms)}",
            "std_translation_mm = [" + ", ".join(_toml_float(x) for x in mm) + "]",
            "std_rotation_deg = [" + ", ".join(_toml_float(x) for x in deg) + "]",
        ]
        if r.std_range_offset is not None:
            lines.append(f"std_range_offset_mm = {_toml_float(1e3 * r.std_range_offset)}")
        lines += [f"condition = {_toml_float(r.condition)}", f"converged = {str(r.converged).lower()}",
                  "# nan: not observable with these poses (see the directions below)"]
        for d in r.directions:
            lines += ["", "[[calibration.direction]]", f"kind = {_toml_str(d.kind)}", f"along = {_toml_str(d.description)}",
                      f"std_mm = {_toml_float(None if d.std is None else 1e3 * d.std)}", f"ratio = {_toml_float(d.ratio)}"]
            if d.advice:
                lines.append(f"advice = {_toml_str(d.advice)}")
        return "\n".join(lines) + "\n"

    def write(self, path: str | os.PathLike) -> None:
        """The hand-eye TOML, atomically."""
        write_text_atomic(path, self.to_toml())


def calibrate(log: ScanLog, target: str = "plane", radius: float | None = None, initial: HandEye | None = None,
              scanner: Scanner | None = None, range_offset: bool = False, **kw) -> Calibration:
    """Calibrates the laser → tool transform from ``log``: ``target="sphere"`` with its
    ``radius`` (metres), or ``"plane"`` (the table). Starts from ``initial`` (default: the
    thesis values); ``range_offset=True`` also estimates a range offset. Options: ``huber``
    (m), ``initial_band`` (m), ``weak_std`` (m), ``seed``."""
    he, rep = _lamina.calibrate(np.ascontiguousarray(log.ranges, dtype=np.float64),
                                np.ascontiguousarray(log.poses, dtype=np.float64), target, radius, initial, scanner,
                                range_offset, **kw)
    return Calibration(he, rep)


def calibration_trajectory(scene, hand_eye: HandEye | None = None, poses: int = 30, sweep: int = 10, **kw):
    """Tool orientations spread around the scene's target (its objects, or the table),
    each with a ``sweep``-scan pass across it: a :class:`lamina.Trajectory`. Options:
    ``spread_deg``, ``distance`` (m, m), ``fan_deg``, ``offset``, ``speed``, ``seed``."""
    from .log import Trajectory

    return Trajectory(*_lamina.calibration_trajectory(scene, hand_eye, poses=poses, sweep=sweep, **kw))
