"""Shared pieces of the benchmarks: timing, the machine's name, scan generators."""

from __future__ import annotations

import os
import platform
import time

import lamina
import numpy as np


def best_of(fn, repeat: int = 5) -> float:
    """Best wall time of `repeat` runs (seconds)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def machine() -> str:
    cpu = "unknown CPU"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}, Python {platform.python_version()}"


def sweep_log(scene_name: str = "tabletop", spacing: float = 0.001, passes: int = 1, noise: bool = True, detail: float = 1.0):
    """A simulated LMS400 log of a built-in scene."""
    scene = lamina.load_scene(f"builtin:{scene_name}", detail)
    return scene, lamina.simulate(scene, noise=noise, spacing=spacing, passes=passes)


def zyz_numpy(poses: np.ndarray) -> np.ndarray:
    """S × 4 × 4 tool → base matrices from S × 6 ZYZ poses, vectorised numpy."""
    a, b, g = poses[:, 3], poses[:, 4], poses[:, 5]
    ca, sa, cb, sb, cg, sg = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(g), np.sin(g)
    t = np.zeros((len(poses), 4, 4))
    t[:, 0, 0] = ca * cb * cg - sa * sg
    t[:, 0, 1] = -ca * cb * sg - sa * cg
    t[:, 0, 2] = ca * sb
    t[:, 1, 0] = sa * cb * cg + ca * sg
    t[:, 1, 1] = -sa * cb * sg + ca * cg
    t[:, 1, 2] = sa * sb
    t[:, 2, 0] = -sb * cg
    t[:, 2, 1] = sb * sg
    t[:, 2, 2] = cb
    t[:, :3, 3] = poses[:, :3]
    t[:, 3, 3] = 1.0
    return t
