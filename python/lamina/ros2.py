"""A run folder as a ROS 2 bag (``lamina export``): MCAP, written with the pure-Python
``rosbags`` (no ROS installation), for RViz, Foxglove, MoveIt and ``ros2 bag play``.
docs/formats.md ("ROS 2 export") lists the topics, frames and conventions.

What goes in, each from the file that holds it (whatever of them the run has):

- ``/tf`` (tf2_msgs/TFMessage): ``base_link`` → ``flange`` at every scan of ``scan.carmen``;
  ``/tf_static``: ``flange`` → ``laser`` (the hand-eye the segmentation recorded, else the
  thesis's) and ``flange`` → ``tcp`` (the gripper's TCP depth along the flange's z);
- ``/lamina/cloud`` (sensor_msgs/PointCloud2): ``cloud.ply``, float32 x y z (+ intensity);
- ``/lamina/objects`` (visualization_msgs/Marker, TRIANGLE_LIST): one per object mesh
  (``closed/`` else ``meshes/``), id = the object's number;
- ``/lamina/table`` (visualization_msgs/Marker, CUBE) and ``/lamina/table_plane``
  (shape_msgs/Plane): the segmentation's table plane;
- ``/lamina/grasps`` (moveit_msgs/Grasp, registered from its published definition): every
  grasp of ``grasps.json``, ``grasp_pose`` the *flange* pose (MoveIt's "parent link of
  the end effector": the TCP pose moved back by the TCP depth), approach along the TCP's
  z, retreat up, ``grasp_quality`` the score;
- ``/lamina/pick`` (trajectory_msgs/JointTrajectory): each ``pick/object_NN/trajectory.csv``
  — joints ``j1``…``j6`` and ``finger1_joint`` (half the jaw opening), the names of
  :func:`lamina.robot.arm_urdf`.

Must not: compute anything a stage computes (it converts files), or write a partial bag
(it is written beside the target and renamed into place).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Literal

import numpy as np

from . import _lamina
from ._errors import InvalidInputError
from .cloud import Cloud
from .log import ScanLog
from .robot import JOINTS
from .workspace import Workspace, object_files, staged

__all__ = ["FRAMES", "TOPICS", "GRASP_MSG", "export_run", "typestore", "pointcloud2_fields", "decode_pointcloud2"]

FRAMES = {"base": "base_link", "flange": "flange", "laser": "laser", "tcp": "tcp"}

TOPICS = {
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/lamina/cloud": "sensor_msgs/msg/PointCloud2",
    "/lamina/objects": "visualization_msgs/msg/Marker",
    "/lamina/table": "visualization_msgs/msg/Marker",
    "/lamina/table_plane": "shape_msgs/msg/Plane",
    "/lamina/grasps": "moveit_msgs/msg/Grasp",
    "/lamina/pick": "trajectory_msgs/msg/JointTrajectory",
}

# moveit_msgs/msg/Grasp and GripperTranslation as MoveIt publishes them (moveit_msgs,
# msg/Grasp.msg and msg/GripperTranslation.msg; comments left out)
GRASP_MSG = {
    "moveit_msgs/msg/GripperTranslation": "geometry_msgs/Vector3Stamped direction\n"
                                          "float32 desired_distance\nfloat32 min_distance\n",
    "moveit_msgs/msg/Grasp": "string id\ntrajectory_msgs/JointTrajectory pre_grasp_posture\n"
                             "trajectory_msgs/JointTrajectory grasp_posture\ngeometry_msgs/PoseStamped grasp_pose\n"
                             "float64 grasp_quality\nGripperTranslation pre_grasp_approach\n"
                             "GripperTranslation post_grasp_retreat\nGripperTranslation post_place_retreat\n"
                             "float32 max_contact_force\nstring[] allowed_touch_objects\n",
}

# the pick's motion plan: pre-grasp distance and lift (lamina::motion's defaults), and the
# approach the grasp planner checked free of collisions (lamina::grasp's default)
APPROACH_M, APPROACH_CHECKED_M, LIFT_M, LIFT_SUCCESS_M = 0.08, 0.05, 0.10, 0.05

# sensor_msgs/PointField datatypes → numpy
_PF = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}


def typestore():
    """ROS 2 Humble's message types, plus moveit_msgs/Grasp."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    add: dict[str, Any] = {}
    for name, text in GRASP_MSG.items():
        add.update(get_types_from_msg(text, name))
    ts.register(add)
    return ts


def pointcloud2_fields(names_types: list[tuple[str, int]]):
    """(PointField list as (name, offset, datatype, count), point_step) for packed fields."""
    out, off = [], 0
    for name, dt in names_types:
        out.append((name, off, dt, 1))
        off += np.dtype(_PF[dt]).itemsize
    return out, off


def decode_pointcloud2(msg) -> dict[str, np.ndarray]:
    """A PointCloud2's fields as arrays (one value per point, row-major; counts > 1 give
    n × count), honouring offsets, point_step, row_step and endianness; a message whose
    fields or sizes do not fit its data is an InvalidInputError."""
    n = int(msg.width) * int(msg.height)
    step, row = int(msg.point_step), int(msg.row_step)
    data = np.asarray(msg.data, dtype=np.uint8)
    if n and (row < step * int(msg.width) or data.size < row * int(msg.height)):
        raise InvalidInputError(f"PointCloud2 of {msg.width} × {msg.height} points, point_step {step}, row_step "
                                f"{row}: its data holds {data.size} bytes")
    end: Literal["<", ">"] = ">" if msg.is_bigendian else "<"
    h = int(msg.height)
    points = data[:row * h].reshape(h, row)[:, :step * int(msg.width)].reshape(n, step)
    out = {}
    for f in msg.fields:
        if f.datatype not in _PF:
            raise InvalidInputError(f"PointCloud2 field '{f.name}' has an unknown datatype {f.datatype}")
        dt = np.dtype(_PF[f.datatype]).newbyteorder(end)
        cnt = max(int(f.count), 1)
        if f.offset + dt.itemsize * cnt > step:
            raise InvalidInputError(f"PointCloud2 field '{f.name}' runs past the point_step ({step} bytes)")
        v = np.ascontiguousarray(points[:, f.offset:f.offset + dt.itemsize * cnt]).view(dt).reshape(n, cnt).astype(dt.newbyteorder("="))
        out[f.name] = v[:, 0] if cnt == 1 else v
    return out


def _sec_nsec(t: float) -> tuple[int, int]:
    """Seconds and nanoseconds of ``t`` (s), the rounding carried into the seconds."""
    sec, nsec = divmod(int(round(t * 1e9)), 1_000_000_000)
    return sec, nsec


def _time(ts, t: float):
    sec, nsec = _sec_nsec(t)
    return ts.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec)


def _header(ts, t: float, frame: str):
    return ts.types["std_msgs/msg/Header"](stamp=_time(ts, t), frame_id=frame)


def _xyz_quat(ts, m: np.ndarray, point: str):
    """A 4 × 4 pose's translation (as ``point``'s type) and rotation (a Quaternion)."""
    T = ts.types
    q = _lamina.matrix_to_quaternion(np.ascontiguousarray(m[:3, :3]))
    return (T[point](x=float(m[0, 3]), y=float(m[1, 3]), z=float(m[2, 3])),
            T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]))


def _pose(ts, m: np.ndarray):
    p, q = _xyz_quat(ts, m, "geometry_msgs/msg/Point")
    return ts.types["geometry_msgs/msg/Pose"](position=p, orientation=q)


def _transform(ts, t: float, parent: str, child: str, m: np.ndarray):
    T = ts.types
    v, q = _xyz_quat(ts, m, "geometry_msgs/msg/Vector3")
    tr = T["geometry_msgs/msg/Transform"](translation=v, rotation=q)
    return T["geometry_msgs/msg/TransformStamped"](header=_header(ts, t, parent), child_frame_id=child, transform=tr)


def _pose_matrix(p) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = _lamina.zyz_to_matrix(float(p[3]), float(p[4]), float(p[5]))
    m[:3, 3] = p[:3]
    return m


def _cloud_msg(ts, c: Cloud, t: float):
    T = ts.types
    names = [("x", 7), ("y", 7), ("z", 7)] + ([("intensity", 7)] if c.intensity is not None else [])
    fields, step = pointcloud2_fields(names)
    cols = [np.asarray(c.points, dtype=np.float32)] + ([np.asarray(c.intensity, dtype=np.float32)[:, None]]
                                                        if c.intensity is not None else [])
    data = np.ascontiguousarray(np.hstack(cols), dtype="<f4").view(np.uint8).reshape(-1)
    return T["sensor_msgs/msg/PointCloud2"](
        header=_header(ts, t, FRAMES["base"]), height=1, width=len(c),
        fields=[T["sensor_msgs/msg/PointField"](name=n, offset=o, datatype=d, count=k) for n, o, d, k in fields],
        is_bigendian=False, point_step=step, row_step=step * len(c), data=data,
        is_dense=bool(np.isfinite(c.points).all()))


def _marker(ts, t: float, ns: str, ident: int, kind: str, pose: np.ndarray, scale, color, points=None):
    T = ts.types
    M = T["visualization_msgs/msg/Marker"]
    pts = [] if points is None else [T["geometry_msgs/msg/Point"](x=float(p[0]), y=float(p[1]), z=float(p[2]))
                                     for p in points]
    return M(header=_header(ts, t, FRAMES["base"]), ns=ns, id=int(ident), type=getattr(M, kind), action=M.ADD,
             pose=_pose(ts, pose), scale=T["geometry_msgs/msg/Vector3"](x=scale[0], y=scale[1], z=scale[2]),
             color=T["std_msgs/msg/ColorRGBA"](r=color[0], g=color[1], b=color[2], a=color[3]),
             lifetime=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0), frame_locked=False, points=pts,
             colors=[], texture_resource="",
             texture=T["sensor_msgs/msg/CompressedImage"](header=_header(ts, t, ""), format="", data=np.zeros(0, np.uint8)),
             uv_coordinates=[], text="", mesh_resource="",
             mesh_file=T["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, np.uint8)),
             mesh_use_embedded_materials=False)


def _joint_trajectory(ts, t: float, names: list[str], rows: np.ndarray, times: np.ndarray):
    T = ts.types
    pts = []
    for r, s in zip(rows, times):
        sec, nsec = _sec_nsec(float(s))
        pts.append(T["trajectory_msgs/msg/JointTrajectoryPoint"](
            positions=np.asarray(r, dtype=np.float64), velocities=np.zeros(0), accelerations=np.zeros(0),
            effort=np.zeros(0), time_from_start=T["builtin_interfaces/msg/Duration"](sec=sec, nanosec=nsec)))
    return T["trajectory_msgs/msg/JointTrajectory"](header=_header(ts, t, FRAMES["base"]), joint_names=names, points=pts)


def _translation(ts, t: float, frame: str, direction, desired: float, minimum: float):
    T = ts.types
    v = T["geometry_msgs/msg/Vector3Stamped"](header=_header(ts, t, frame), vector=T["geometry_msgs/msg/Vector3"](
        x=float(direction[0]), y=float(direction[1]), z=float(direction[2])))
    return T["moveit_msgs/msg/GripperTranslation"](direction=v, desired_distance=desired, min_distance=minimum)


def _grasp_msgs(ts, t: float, grasps: dict, depth: float) -> list:
    T = ts.types
    out = []
    fingers = [JOINTS[6]]
    for obj in grasps.get("objects", []):
        name = Path(obj.get("file", "object")).stem
        for k, g in enumerate(obj.get("grasps", [])):
            tcp = np.asarray(g["matrix"], dtype=np.float64)
            flange = tcp.copy()
            flange[:3, 3] = tcp[:3, 3] - depth * tcp[:3, 2]
            open_half, closed_half = float(g["opening"]) / 2, float(g["width"]) / 2
            out.append(T["moveit_msgs/msg/Grasp"](
                id=f"{name}/{k}",
                pre_grasp_posture=_joint_trajectory(ts, t, fingers, np.array([[open_half]]), np.array([0.0])),
                grasp_posture=_joint_trajectory(ts, t, fingers, np.array([[closed_half]]), np.array([0.5])),
                grasp_pose=T["geometry_msgs/msg/PoseStamped"](header=_header(ts, t, FRAMES["base"]), pose=_pose(ts, flange)),
                grasp_quality=float(g["score"]),
                pre_grasp_approach=_translation(ts, t, FRAMES["base"], g["approach"], APPROACH_M, APPROACH_CHECKED_M),
                post_grasp_retreat=_translation(ts, t, FRAMES["base"], (0.0, 0.0, 1.0), LIFT_M, LIFT_SUCCESS_M),
                post_place_retreat=_translation(ts, t, FRAMES["base"], -np.asarray(g["approach"]), APPROACH_M,
                                                APPROACH_CHECKED_M),
                max_contact_force=float(g.get("force", 0.0)), allowed_touch_objects=[name]))
    return out


def export_run(run: str | os.PathLike, out: str | os.PathLike, gripper: str | os.PathLike | None = None,
               hand_eye: str | os.PathLike | None = None) -> dict:
    """Writes the run folder ``run`` as a ROS 2 bag directory ``out`` (MCAP storage;
    must not exist) → {"path", "topics": {topic: (type, count)}}."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    run, out = Path(run), Path(out)
    if not run.is_dir():
        raise FileNotFoundError(2, "no such directory", str(run))
    if out.exists():
        raise InvalidInputError(f"{out}: exists (a bag is written into a new directory)")
    ws = Workspace(run)
    ts = typestore()
    msgs: dict[str, list[tuple[float, Any]]] = {k: [] for k in TOPICS}
    log = ScanLog.read(ws.log) if ws.log.exists() else None
    stamps = np.zeros(0) if log is None else np.nan_to_num(np.asarray(log.stamps, dtype=np.float64),
                                                            nan=0.0)
    if log is not None and not (np.diff(stamps) >= 0).all():
        stamps = np.arange(len(log)) / 190.0  # no usable times in the log: the LMS400's rate
    t_end = float(stamps[-1]) if len(stamps) else 0.0
    # frames
    if hand_eye is None:
        _, hand_eye = ws.segment_input()
    he = _lamina.HandEye.load(os.fspath(hand_eye)) if hand_eye else _lamina.HandEye()
    gtext = Path(gripper).read_text() if gripper else None
    depth = float(_lamina.tcp_depth(gtext))
    tcp = np.eye(4)
    tcp[2, 3] = depth
    T = ts.types
    msgs["/tf_static"].append((0.0, T["tf2_msgs/msg/TFMessage"](transforms=[
        _transform(ts, 0.0, FRAMES["flange"], FRAMES["laser"], np.asarray(he.matrix)),
        _transform(ts, 0.0, FRAMES["flange"], FRAMES["tcp"], tcp)])))
    if log is not None:
        for t, p in zip(stamps, log.poses):
            msgs["/tf"].append((float(t), T["tf2_msgs/msg/TFMessage"](
                transforms=[_transform(ts, float(t), FRAMES["base"], FRAMES["flange"], _pose_matrix(p))])))
    # the cloud
    if ws.cloud_ply.exists():
        msgs["/lamina/cloud"].append((t_end, _cloud_msg(ts, Cloud.read(ws.cloud_ply), t_end)))
    # the objects
    for of in object_files(ws.closed) or object_files(ws.meshes):
        v, f = _lamina.read_mesh(os.fspath(of.path))
        msgs["/lamina/objects"].append((t_end, _marker(ts, t_end, "lamina/objects", of.number, "TRIANGLE_LIST", np.eye(4),
                                                       (1.0, 1.0, 1.0), (0.2, 0.6, 0.9, 1.0), v[f.reshape(-1)])))
    # the table
    summary = ws.segment_summary()
    if summary is not None:
        d = json.loads(summary.read_text())
        planes = d.get("planes") or []
        if planes:
            a, b, c, e = (float(x) for x in planes[0]["coefficients"])
            msgs["/lamina/table_plane"].append((t_end, T["shape_msgs/msg/Plane"](coef=np.array([a, b, c, e]))))
            table = summary.parent / "table.ply"
            if table.exists():
                pts = Cloud.read(table).points
                lo, hi = pts.min(axis=0), pts.max(axis=0)
                n = np.array([a, b, c]) / np.linalg.norm([a, b, c])
                centre = (lo + hi) / 2
                centre = centre - (n @ centre + e / np.linalg.norm([a, b, c])) * n  # onto the plane
                m = np.eye(4)
                m[:3, 3] = centre
                msgs["/lamina/table"].append((t_end, _marker(ts, t_end, "lamina/table", 0, "CUBE", m,
                                                             (float(hi[0] - lo[0]), float(hi[1] - lo[1]), 0.002),
                                                             (0.6, 0.5, 0.4, 0.6))))
    # grasps
    if ws.grasps.exists():
        msgs["/lamina/grasps"] += [(t_end, g) for g in _grasp_msgs(ts, t_end, json.loads(ws.grasps.read_text()), depth)]
    # picks
    from .pick import read_trajectory_csv

    for traj in ws.pick_trajectories():
        rows = read_trajectory_csv(traj)
        q = np.hstack([rows[:, 1:7], rows[:, 7:8] / 2])
        msgs["/lamina/pick"].append((t_end, _joint_trajectory(ts, t_end, JOINTS[:7], q, rows[:, 0])))
    # written beside the target, renamed into place
    counts = {}
    with staged(out.parent, into={out.name: out}) as stage:
        with Writer(stage / out.name, version=8, storage_plugin=StoragePlugin.MCAP) as w:
            for topic, typ in TOPICS.items():
                if not msgs[topic]:
                    continue
                conn = w.add_connection(topic, typ, typestore=ts)
                for t, m in msgs[topic]:
                    w.write(conn, int(round(t * 1e9)), ts.serialize_cdr(m, typ))
                counts[topic] = (typ, len(msgs[topic]))
    return {"path": out, "topics": counts}
