"""Segmentation with PCL's semantics, and the thesis's whole chain as a configurable
pipeline (``lamina segment``).

Step functions (numpy in, numpy out): ``ransac_plane``, ``project_on_plane``,
``convex_hull_2d``, ``convex_hull_3d``, ``polygonal_prism``, ``euclidean_clusters``.
The pipeline: :func:`segment` → :class:`Segmentation`, configured by a TOML file whose
stage tables are ``passthrough``, ``crop_box``, ``sor``, ``radius_outlier``, ``mls``,
``voxel_grid``, ``normals``, ``plane``, ``prism``, ``cluster`` (see
:func:`default_config` and docs/pipeline.md).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import _lamina
from ._errors import InvalidInputError
from ._lamina import (
    convex_hull_2d,
    convex_hull_3d,
    euclidean_clusters,
    polygonal_prism,
    project_on_plane,
    ransac_plane,
)
from .cloud import Cloud
from .workspace import object_file_name, staged

__all__ = [
    "ransac_plane",
    "project_on_plane",
    "convex_hull_2d",
    "convex_hull_3d",
    "polygonal_prism",
    "euclidean_clusters",
    "segment",
    "Segmentation",
    "default_config",
    "table_height",
    "voxel_leaf",
    "folder_leaf",
]


def default_config() -> str:
    """The default pipeline configuration (TOML): the thesis's chain for LMS400 sweeps."""
    return _lamina.pipeline_defaults()


def _level_height(coefficients) -> float | None:
    """The height of a plane ``a x + b y + c z + d = 0`` that is level enough to be a
    table (|c| ≥ 0.9 of the unit normal), else None."""
    a, b, c, d = coefficients
    return None if abs(c) < 0.9 else -d / c


def folder_leaf(folder: str | os.PathLike) -> float:
    """The voxel leaf of a ``lamina segment`` folder: its ``config.toml``'s (3 mm without
    one, or when the grid is off)."""
    cfg = Path(folder) / "config.toml"
    return voxel_leaf(cfg.read_text()) if cfg.exists() else 0.003


def table_height(summary: str | os.PathLike) -> float | None:
    """The table's height from a ``summary.json`` that :meth:`Segmentation.write` wrote:
    its first plane's, when level (see :attr:`Segmentation.table_z`)."""
    planes = json.loads(Path(summary).read_text()).get("planes") or []
    return _level_height(planes[0]["coefficients"]) if planes else None


def voxel_leaf(config: str, default: float = 0.003) -> float:
    """The voxel grid's leaf (the largest, when it is per axis) in a pipeline
    configuration's TOML text, or ``default`` when the grid is off or the text unreadable."""
    from . import _toml as tomllib

    try:
        v = tomllib.loads(config).get("voxel_grid", {})
    except ValueError:
        return default
    if not v.get("enabled", True):
        return default
    leaf = v.get("leaf", default)
    return float(max(leaf) if isinstance(leaf, list) else leaf)


@dataclass
class Segmentation:
    """What the pipeline produced: the filtered cloud, the planes taken out (the first
    is the table), the table's inliers and hull, the clusters (largest first), and
    per-stage counts and timings."""

    filtered: Cloud
    planes: list[_lamina.PlaneFit]
    table: Cloud | None
    table_hull: np.ndarray
    clusters: list[Cloud]
    stages: list[_lamina.StageTime]
    config: str
    input: str = ""
    points_in: int = 0
    #: the hand-eye file the input's ranges were projected with ("" for the default)
    hand_eye: str = ""
    #: the scanner model (TOML) the input's ranges were projected with ("" for the default)
    scanner: str = ""
    files: dict = field(default_factory=dict)

    @property
    def table_z(self) -> float | None:
        """The table's height: the first plane's, when it is level (|c| ≥ 0.9), else None."""
        return _level_height(self.planes[0].coefficients) if self.planes else None

    @property
    def leaf(self) -> float:
        """The voxel leaf the run used (its configuration's; 3 mm when the grid is off)."""
        return voxel_leaf(self.config)

    def summary(self) -> dict:
        """The ``summary.json`` content."""
        clusters = []
        for i, c in enumerate(self.clusters):
            p = c.points
            clusters.append(
                {
                    "file": object_file_name(i),
                    "size": len(c),
                    "centroid": p.mean(0).tolist(),
                    "bbox_min": p.min(0).tolist(),
                    "bbox_max": p.max(0).tolist(),
                }
            )
        return {
            "input": self.input,
            "hand_eye": self.hand_eye or None,
            "scanner": self.scanner or None,
            "points": self.points_in,
            "stages": [s.to_dict() for s in self.stages],
            "planes": [p.to_dict() for p in self.planes],
            "clusters": clusters,
        }

    def write(self, out_dir: str | os.PathLike) -> dict[str, Path]:
        """Writes ``table.ply``, ``object_NN.ply``, ``summary.json`` and ``config.toml``
        (the effective configuration) into ``out_dir``, all or nothing."""
        out = Path(out_dir)
        files: dict[str, Path] = {}
        with staged(out) as stage:
            if self.table is not None:
                self.table.write(stage / "table.ply")
                files["table"] = out / "table.ply"
            for i, c in enumerate(self.clusters):
                c.write(stage / object_file_name(i))
                files[f"object_{i:02d}"] = out / object_file_name(i)
            (stage / "summary.json").write_text(json.dumps(self.summary(), indent=2))
            (stage / "config.toml").write_text(self.config)
            files["summary"] = out / "summary.json"
            files["config"] = out / "config.toml"
        self.files = files
        return files


def segment(
    cloud: Cloud,
    config: str | os.PathLike | None = None,
    set: list[str] | tuple[str, ...] = (),
    threads: int = 0,
    input_name: str = "",
) -> Segmentation:
    """Runs the pipeline on ``cloud``.

    Parameters
    ----------
    cloud : Cloud
    config : path to a TOML file, or None for :func:`default_config`
    set : ``["STAGE.PARAM=VALUE", …]`` overrides, e.g. ``"voxel_grid.leaf=0.02"``
    threads : 0 = all cores

    Examples
    --------
    >>> import lamina
    >>> res = lamina.simulate(lamina.load_scene("builtin:t"), noise=False, spacing=0.004)
    >>> seg = segment(res.cloud)
    >>> len(seg.clusters)
    1
    """
    text, name = None, "config"
    if config is not None:
        name = os.fspath(config)
        text = Path(config).read_text()
    pairs = []
    for s in set:
        if "=" not in s:
            raise InvalidInputError(f"--set {s!r}: expected STAGE.PARAM=VALUE")
        k, v = s.split("=", 1)
        pairs.append((k.strip(), v.strip()))
    from .interop import as_cloud

    cloud = as_cloud(cloud)
    r = _lamina.run_pipeline(cloud._core(), text, name, pairs, threads)
    return Segmentation(
        filtered=Cloud._from_core(r.filtered),
        planes=r.planes,
        table=None if r.table is None else Cloud._from_core(r.table),
        table_hull=r.table_hull,
        clusters=[Cloud._from_core(c) for c in r.clusters],
        stages=r.stages,
        config=r.config,
        input=input_name,
        points_in=len(cloud),
    )
