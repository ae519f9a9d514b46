"""lamina's robot as URDF (``lamina robot``): the arm of ``lamina::motion`` (its standard
DH frames, joint limits and speeds), the parallel gripper on its flange (default Schunk
PG 70: palm, two prismatic jaws, the second mimicking the first), the TCP frame and the
laser, for RViz and MoveIt. The MJCF of the same robot is :func:`lamina.pick.arm_mjcf`.

Frames and joints (the names ``lamina export`` uses): ``base_link``, ``link1``…``link6``
on joints ``j1``…``j6`` (revolute about their z; lamina's joint zero, docs/pick.md),
``flange`` (fixed on link6 by the last DH step), ``palm``, ``finger1``/``finger2`` on
``finger1_joint``/``finger2_joint`` (prismatic, 0 to half the maximum opening, each jaw's
travel from the centre), ``tcp`` (fixed, the gripper's TCP depth along the flange's z)
and ``laser`` (fixed, the hand-eye: flange → laser).

Must not: plan or simulate (it describes; ``lamina.pick`` moves).
"""

from __future__ import annotations

import os
from xml.sax.saxutils import quoteattr

import numpy as np

from . import _lamina
from .pick import ARM, ARM_MASSES, _gripper_dims, _rx_rz, arm_links

__all__ = ["arm_urdf", "JOINTS"]

JOINTS = [f"j{i}" for i in range(1, 7)] + ["finger1_joint", "finger2_joint"]


def _origin(t, r=None) -> str:
    # URDF's rpy: R = Rz(yaw) · Ry(pitch) · Rx(roll), the core's convention
    rpy = (0.0, 0.0, 0.0) if r is None else _lamina.matrix_to_rpy(np.ascontiguousarray(r, dtype=np.float64))
    return (f'<origin xyz="{" ".join(f"{float(x):.12g}" for x in t)}" '
            f'rpy="{" ".join(f"{x:.12g}" for x in rpy)}"/>')


def _inertial(mass: float, com, i: float) -> str:
    return (f'<inertial>{_origin(com)}<mass value="{mass:.6g}"/>'
            f'<inertia ixx="{i:.6g}" ixy="0" ixz="0" iyy="{i:.6g}" iyz="0" izz="{i:.6g}"/></inertial>')


def _cylinder_to(tip: np.ndarray, radius: float) -> str:
    """Visual and collision cylinder from the link's origin to ``tip``."""
    length = float(np.linalg.norm(tip))
    if length < 1e-6:
        return ""
    z = tip / length
    x = np.cross([0.0, 1.0, 0.0], z) if abs(z[1]) < 0.9 else np.cross([1.0, 0.0, 0.0], z)
    x /= np.linalg.norm(x)
    r = np.column_stack([x, np.cross(z, x), z])
    g = f'{_origin(tip / 2, r)}<geometry><cylinder radius="{radius:.6g}" length="{length:.9g}"/></geometry>'
    return f"<visual>{g}</visual><collision>{g}</collision>"


def _box(centre, size) -> str:
    g = f'{_origin(centre)}<geometry><box size="{" ".join(f"{float(s):.9g}" for s in size)}"/></geometry>'
    return f"<visual>{g}</visual><collision>{g}</collision>"


def arm_urdf(gripper: str | os.PathLike | None = None, hand_eye=None, name: str | None = None) -> str:
    """The URDF text of the arm with the gripper (a gripper TOML file; default the PG 70),
    the TCP and the laser (a ``HandEye``; default the thesis's)."""
    gtext = open(gripper).read() if gripper else None
    g = _gripper_dims(gtext)
    he = np.asarray((hand_eye or _lamina.HandEye()).matrix, dtype=np.float64)
    depth = float(_lamina.tcp_depth(gtext))
    dh, lim, speed = ARM.dh, ARM.limits, ARM.max_speed
    robot = name or f"lamina_{ARM.name}".replace(" ", "_")
    out = [f'<?xml version="1.0"?>\n<robot name={quoteattr(robot)}>',
           "<!-- written by lamina (python/lamina/robot.py): standard DH frames of lamina::motion -->",
           '<link name="base_link"/>']
    parent = "base_link"
    for i, (t, r, tip, rad) in enumerate(arm_links()):
        length = float(np.linalg.norm(tip))
        link = f"link{i + 1}"
        out.append(f'<link name="{link}">{_inertial(ARM_MASSES[i], tip / 2, ARM_MASSES[i] * max(length, 0.1) ** 2 / 12)}'
                   f'{_cylinder_to(tip, rad)}</link>')
        out.append(f'<joint name="j{i + 1}" type="revolute"><parent link="{parent}"/><child link="{link}"/>'
                   f'{_origin(t, r)}<axis xyz="0 0 1"/>'
                   f'<limit lower="{lim[i][0]:.12g}" upper="{lim[i][1]:.12g}" velocity="{speed[i]:.9g}" effort="1000"/></joint>')
        parent = link
    a6, alpha6, d6, _ = dh[5]
    out.append('<link name="flange"/>')
    out.append(f'<joint name="flange_joint" type="fixed"><parent link="link6"/><child link="flange"/>'
               f'{_origin([a6, 0.0, d6], _rx_rz(alpha6, 0.0))}</joint>')
    px, py, pz = g["palm"]
    out.append(f'<link name="palm">{_inertial(1.4, [0, 0, pz / 2], 2e-3)}{_box([0, 0, pz / 2], [px, py, pz])}</link>')
    out.append('<joint name="palm_joint" type="fixed"><parent link="flange"/><child link="palm"/>'
               f'{_origin([0, 0, 0])}</joint>')
    t, w, fl, pad = g["finger_thickness"], g["finger_width"], g["finger_length"], g["pad"]
    fz = depth + pad / 2 - fl / 2
    half = g["max_opening"] / 2
    for k, sgn in ((1, -1), (2, 1)):
        out.append(f'<link name="finger{k}">{_inertial(0.1, [sgn * t / 2, 0, fz], 1e-4)}'
                   f'{_box([sgn * t / 2, 0, fz], [t, w, fl])}</link>')
        mimic = '<mimic joint="finger1_joint" multiplier="1" offset="0"/>' if k == 2 else ""
        out.append(f'<joint name="finger{k}_joint" type="prismatic"><parent link="palm"/><child link="finger{k}"/>'
                   f'{_origin([0, 0, 0])}<axis xyz="{sgn} 0 0"/>'
                   f'<limit lower="0" upper="{half:.9g}" velocity="0.1" effort="{float(np.max(g["force"])):.6g}"/>'
                   f'{mimic}</joint>')
    out.append('<link name="tcp"/>')
    out.append(f'<joint name="tcp_joint" type="fixed"><parent link="flange"/><child link="tcp"/>{_origin([0, 0, depth])}</joint>')
    out.append('<link name="laser"/>')
    out.append(f'<joint name="laser_joint" type="fixed"><parent link="flange"/><child link="laser"/>'
               f'{_origin(he[:3, 3], he[:3, :3])}</joint>')
    out.append("</robot>\n")
    return "\n".join(out)
