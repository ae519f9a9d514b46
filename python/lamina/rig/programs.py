"""A ``.path`` as a robot program: URScript (Universal Robots), PDL (Comau C4G) or KRL
(KUKA). Linear moves through the path's poses at its speeds (s/100 × 2 m/s, the rig
model's), a digital output high while a segment has the laser on, so that the scan can
be gated on it; the arm's own streaming (RTDE, RSI or pose lines) carries the poses.

Units: URScript poses are metres and a rotation vector, PDL positions are mm and ZYZ
degrees (as the C4G gives them), KRL frames are mm and A B C degrees (Rz·Ry·Rx).
"""

from __future__ import annotations

import numpy as np

from .. import _lamina
from .._errors import InvalidInputError

MAX_SPEED = 2.0   # m/s at s = 100 (lamina::sim::MAX_LINEAR_SPEED)


def export_program(traj, robot: str, laser_output: int = 0) -> str:
    p = np.asarray(traj.poses_mm_deg, dtype=np.float64)
    seg = np.asarray(traj.segments, dtype=np.float64)
    zyz = np.column_stack([p[:, :3] / 1000.0, np.radians(p[:, 3:])])
    if robot == "ur":
        rv = _lamina.ur_pose_zyz(np.ascontiguousarray(zyz), inverse=True)
        lines = ["def lamina_sweep():", "  # written by lamina path export: linear moves through the .path's poses",
                 f"  set_standard_digital_out({laser_output}, False)",
                 "  movej(get_inverse_kin(p[{}]), a=1.0, v=0.5)".format(", ".join(f"{v:.6f}" for v in rv[0]))]
        for i, (on, _k, s) in enumerate(seg):
            lines.append(f"  set_standard_digital_out({laser_output}, {'True' if on else 'False'})")
            v = max(s, 1e-3) / 100.0 * MAX_SPEED
            lines.append("  movel(p[{}], a=1.2, v={:.4f})".format(", ".join(f"{x:.6f}" for x in rv[i + 1]), v))
        lines += [f"  set_standard_digital_out({laser_output}, False)", "end", "lamina_sweep()", ""]
        return "\n".join(lines)
    if robot == "comau":
        lines = ["PROGRAM lamina_sweep", "  -- written by lamina path export: linear moves through the .path's poses",
                 "VAR", *[f"  pnt{i:04d} : POSITION" for i in range(len(p))], "BEGIN",
                 *[f"  pnt{i:04d} := POS({a:.3f}, {b:.3f}, {c:.3f}, {d:.4f}, {e:.4f}, {f:.4f}, '')"
                   for i, (a, b, c, d, e, f) in enumerate(p)],
                 f"  $DOUT[{laser_output + 1}] := OFF", "  MOVE JOINT TO pnt0000"]
        for i, (on, _k, s) in enumerate(seg):
            lines.append(f"  $DOUT[{laser_output + 1}] := {'ON' if on else 'OFF'}")
            lines.append(f"  $LIN_SPD := {max(s, 1e-3) / 100.0 * MAX_SPEED:.4f}  -- m/s")
            lines.append(f"  MOVE LINEAR TO pnt{i + 1:04d}")
        lines += [f"  $DOUT[{laser_output + 1}] := OFF", "END lamina_sweep", ""]
        return "\n".join(lines)
    if robot == "kuka":
        abc = [_lamina.kuka_pose_zyz(list(z), inverse=True) for z in zyz]
        lines = ["DEF lamina_sweep()", "  ; written by lamina path export: linear moves through the .path's poses",
                 "  BAS(#INITMOV, 0)", f"  $OUT[{laser_output + 1}] = FALSE",
                 "  PTP {{X {:.3f}, Y {:.3f}, Z {:.3f}, A {:.4f}, B {:.4f}, C {:.4f}}}".format(*abc[0])]
        for i, (on, _k, s) in enumerate(seg):
            lines.append(f"  $OUT[{laser_output + 1}] = {'TRUE' if on else 'FALSE'}")
            lines.append(f"  $VEL.CP = {max(s, 1e-3) / 100.0 * MAX_SPEED:.4f}")
            lines.append("  LIN {{X {:.3f}, Y {:.3f}, Z {:.3f}, A {:.4f}, B {:.4f}, C {:.4f}}}".format(*abc[i + 1]))
        lines += [f"  $OUT[{laser_output + 1}] = FALSE", "END", ""]
        return "\n".join(lines)
    raise InvalidInputError(f"unknown robot '{robot}' (ur, comau, kuka)")
