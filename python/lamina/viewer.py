"""The Rerun viewer (``--rerun`` on simulate, segment, reconstruct, live, parts, grasps):
the scan profile, the growing cloud on a timeline (``scan``), the base, flange and laser
frames and the flange's path, the table plane, the clusters, the meshes, the parts and the
grasps, logged with rerun-sdk. With a display the viewer is spawned; without one (or with
``save``) the recording goes to an ``.rrd`` file that ``rerun FILE.rrd`` opens later.

Entity tree: ``world/base`` (axes), ``world/flange`` (the tool pose per scan),
``world/flange/laser`` (the hand-eye, and under it ``profile``: the scan in the laser
frame), ``world/path`` (the flange's path), ``world/cloud/NNNN`` (the cloud, one entity
per chunk of scans, so it grows), ``world/objects/NN``, ``world/meshes/NN``,
``world/parts/NN``, ``world/grasps/NN``. Must not: compute anything the pipeline does.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ._errors import InvalidInputError

__all__ = ["Viewer", "has_display"]

COLORS = np.array([[230, 90, 50], [50, 140, 215], [75, 180, 90], [215, 165, 40], [155, 90, 190], [40, 180, 180],
                   [205, 75, 140], [115, 115, 115]], dtype=np.uint8)


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class Viewer:
    """One Rerun recording. ``save``: the .rrd path (used when there is no display, or
    always when ``spawn`` is False)."""

    def __init__(self, name: str, save: str | os.PathLike | None, spawn: bool | None = None):
        try:
            import rerun as rr
        except ImportError:
            raise InvalidInputError("--rerun needs rerun-sdk: pip install 'lamina[viewer]' (make build installs it)") from None
        self.rr = rr
        spawn = has_display() if spawn is None else spawn
        rr.init(f"lamina {name}", spawn=False)
        self.path = None
        if spawn:
            rr.spawn()
        else:
            if save is None:
                raise InvalidInputError("no display: give a file for the recording (--rerun-file)")
            self.path = Path(save)
            self.path.parent.mkdir(parents=True, exist_ok=True)
            rr.save(os.fspath(self.path))
        rr.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rr.log("world/base", rr.Transform3D(), rr.TransformAxes3D(0.2), static=True)
        self._chunk = 0

    def close(self) -> None:
        try:
            self.rr.disconnect()
        except Exception:  # an older SDK without disconnect: the file is flushed at exit
            pass

    def time(self, scan: int) -> None:
        self.rr.set_time("scan", sequence=int(scan))

    def hand_eye(self, matrix: np.ndarray) -> None:
        m = np.asarray(matrix)
        self.rr.log("world/flange/laser", self.rr.Transform3D(translation=m[:3, 3], mat3x3=m[:3, :3]), self.rr.TransformAxes3D(0.05),
                    static=True)

    def scans(self, first: int, ranges: np.ndarray, poses: np.ndarray, scanner, points=None, every: int = 10) -> None:
        """A chunk of scans: the flange pose and the scan profile every ``every`` scans,
        and (``points``: the chunk's base-frame points) one cloud entity."""
        rr = self.rr
        from ._lamina import zyz_to_matrix

        ang = np.radians(scanner.start_deg + scanner.step_deg * np.arange(scanner.rays))
        for i in range(0, len(ranges), every):
            self.time(first + i)
            p = poses[i]
            rr.log("world/flange", rr.Transform3D(translation=p[:3], mat3x3=zyz_to_matrix(*p[3:])), rr.TransformAxes3D(0.08))
            r = ranges[i]
            ok = np.isfinite(r) & (r >= scanner.range_min) & (r <= scanner.range_max)
            prof = np.stack([r[ok] * np.sin(ang[ok]), r[ok] * np.cos(ang[ok]), np.zeros(ok.sum())], axis=1)
            rr.log("world/flange/laser/profile", rr.Points3D(prof, radii=0.002, colors=[255, 40, 40]))
        if points is not None and len(points):
            self.time(first + len(ranges) - 1)
            z = points[:, 2]
            t = (z - z.min()) / max(np.ptp(z), 1e-9)
            col = np.stack([60 + 180 * t, 110 + 60 * (1 - abs(2 * t - 1)), 230 - 180 * t], axis=1).astype(np.uint8)
            rr.log(f"world/cloud/{self._chunk:04d}", rr.Points3D(points, radii=0.0015, colors=col))
            self._chunk += 1

    def flange_path(self, poses: np.ndarray) -> None:
        self.rr.log("world/path", self.rr.LineStrips3D([poses[:, :3]], colors=[[90, 90, 90]]), static=True)

    def cloud(self, points: np.ndarray, name: str = "world/cloud/all") -> None:
        self.rr.log(name, self.rr.Points3D(points, radii=0.0015, colors=[120, 120, 140]))

    def objects(self, clouds: list[np.ndarray]) -> None:
        for k, p in enumerate(clouds):
            self.rr.log(f"world/objects/{k:02d}", self.rr.Points3D(p, radii=0.002, colors=COLORS[k % len(COLORS)]))

    def plane(self, coefficients, centre, size: float = 0.6) -> None:
        a, b, c, d = coefficients
        n = np.array([a, b, c]) / np.linalg.norm([a, b, c])
        u = np.cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
        u /= np.linalg.norm(u)
        v = np.cross(n, u)
        o = np.asarray(centre) - (np.dot(n, centre) + d / np.linalg.norm([a, b, c])) * n
        corners = [o + size * (su * u + sv * v) for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1))]
        self.rr.log("world/table", self.rr.LineStrips3D([corners], colors=[[150, 120, 60]]))

    def mesh(self, name: str, vertices, faces, color=None, face_colors=None) -> None:
        rr = self.rr
        kw = {}
        if face_colors is not None:  # per-face colours: give each face its own vertices
            v = np.asarray(vertices)[np.asarray(faces).ravel()]
            f = np.arange(len(v)).reshape(-1, 3)
            kw["vertex_colors"] = np.repeat(face_colors, 3, axis=0)
            rr.log(name, rr.Mesh3D(vertex_positions=v, triangle_indices=f, **kw))
            return
        if color is not None:
            kw["albedo_factor"] = color
        rr.log(name, rr.Mesh3D(vertex_positions=vertices, triangle_indices=faces, **kw))

    def meshes(self, meshes: list[tuple[np.ndarray, np.ndarray]], root: str = "world/meshes") -> None:
        for k, (v, f) in enumerate(meshes):
            self.mesh(f"{root}/{k:02d}", v, f, color=COLORS[k % len(COLORS)])

    def parts(self, vertices, faces, part) -> None:
        part = np.asarray(part)
        self.mesh("world/parts", vertices, faces, face_colors=COLORS[part % len(COLORS)])

    def grasps(self, grasps: list[dict], gripper_boxes) -> None:
        """Each grasp's fingers and palm as boxes at its TCP pose (``gripper_boxes(opening)``
        gives the boxes (centre, half size) in the gripper frame)."""
        rr = self.rr
        for k, g in enumerate(grasps):
            m = np.asarray(g["matrix"])
            boxes = gripper_boxes(g["opening"])
            rr.log(f"world/grasps/{k:02d}", rr.Transform3D(translation=m[:3, 3], mat3x3=m[:3, :3]), rr.TransformAxes3D(0.03))
            rr.log(f"world/grasps/{k:02d}/gripper", rr.Boxes3D(centers=[b[0] for b in boxes],
                                                                 half_sizes=[b[1] for b in boxes],
                                                                 colors=[[60, 60, 60]]))
