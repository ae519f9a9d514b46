"""lamina: 3D objects a robot can pick, from a 2D laser scanner carried by a robot arm.

The heavy work runs in the Rust core (``lamina._lamina``); this package is the front:
numpy-first wrappers, the ``lamina`` command line, configuration and plotting.

Quick start
-----------
>>> import lamina
>>> scene = lamina.load_scene("builtin:jug")
>>> result = lamina.simulate(scene, noise=False)
>>> len(result.cloud) > 1000
True
"""

# ruff: noqa: I001  (the stage modules come last, as attributes of the package)
from ._errors import ConfigError, InvalidInputError, LaminaError, ParseError
from ._lamina import (
    HandEye,
    LiveSession,
    RayMesh,
    Scanner,
    Scene,
    __version__,
    matrix_to_quaternion,
    matrix_to_rpy,
    matrix_to_zyz,
    quaternion_to_matrix,
    read_mesh,
    rpy_to_matrix,
    write_mesh,
    zyz_to_matrix,
)
from .cloud import Cloud, read_pcd
from .log import ScanLog, Trajectory, transform
from .neighbors import KdTree, ProximityGraph, ThesisGraph
from .segmentation import Segmentation, segment
from .sim import SimResult, load_scene, simulate, sweep
from . import filter  # noqa: E402  (lamina.filter.*: PCL-style filters)
from . import segmentation  # noqa: E402  (step functions)
from . import neighbors  # noqa: E402  (graphs, kd-tree, knn)
from . import evaluation  # noqa: E402  (a mesh against the truth)
from . import calibration  # noqa: E402  (absolute orientation, hand-eye calibration)
from . import workspace  # noqa: E402  (a run folder's layout and writers)
from . import pipeline  # noqa: E402  (the demo's chain in one call)

__all__ = [
    "calibration", "evaluation", "filter", "neighbors", "pipeline", "segmentation", "workspace",
    "LiveSession",
    "LaminaError",
    "ParseError",
    "ConfigError",
    "InvalidInputError",
    "HandEye",
    "Scanner",
    "Scene",
    "RayMesh",
    "Cloud",
    "ScanLog",
    "Trajectory",
    "SimResult",
    "Segmentation",
    "ProximityGraph",
    "ThesisGraph",
    "KdTree",
    "segment",
    "transform",
    "simulate",
    "sweep",
    "load_scene",
    "read_pcd",
    "read_mesh",
    "write_mesh",
    "zyz_to_matrix",
    "matrix_to_zyz",
    "rpy_to_matrix",
    "matrix_to_rpy",
    "quaternion_to_matrix",
    "matrix_to_quaternion",
    "__version__",
]
