"""Pick and place in simulation (``lamina pick``): the arm's plan comes from the Rust core
(``lamina::motion``: closed-form IK, RRT-Connect, the five phases of the thesis timed into
a joint trajectory); this module builds the physics world in MuJoCo, lets the objects
settle, runs the trajectory through position servos as a controller would, and judges
the result. docs/pick.md has the model, the trajectory format and the success rule.

The physics objects are the reconstructed meshes: each is cut into convex pieces for
collision (k-means patches of its surface, thickened inward), with the mass, centre of
mass and inertia of the closed mesh. Must not: plan (the core does) or reconstruct.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import _lamina
from . import _toml as tomllib
from ._errors import InvalidInputError
from .grasping import DEFAULT_GRIPPER, plan_grasps
from .workspace import Workspace, object_file_name, staged, write_text_atomic

__all__ = ["ARM", "convex_pieces", "mass_properties", "PickResult", "pick", "pick_scene_dir",
           "write_pick", "write_trajectory_csv", "read_trajectory_csv"]

ARM = _lamina.arm_model()
TRAJECTORY_HEADER = "t,q1,q2,q3,q4,q5,q6,gripper,phase"
PHASES = {1: "fast approach", 2: "pre-grasp and close", 3: "lift", 4: "fast transfer", 5: "lower, open, back off"}


# ---------------------------------------------------------------- the object's physics
def mass_properties(v: np.ndarray, f: np.ndarray, density: float = 500.0):
    """(mass kg, centre of mass, 3 × 3 inertia about it) of a closed mesh (the core's
    signed tetrahedra, ``TriMesh::mass_properties``)."""
    vol, com, inertia = _lamina.mesh_mass_properties(np.ascontiguousarray(v, dtype=np.float64),
                                                     np.ascontiguousarray(f, dtype=np.uint32))
    if not vol > 1e-9:
        raise InvalidInputError("the mesh encloses no volume (is it closed and outward-oriented?)")
    return density * vol, com, density * inertia


def convex_pieces(v: np.ndarray, f: np.ndarray, pieces: int = 24, thickness: float = 0.006, seed: int = 0,
                  samples: int = 8000) -> list[np.ndarray]:
    """The surface cut into ``pieces`` compact patches — k-means of ``samples`` points drawn
    on it by area, each mesh vertex joining its nearest patch — every patch thickened
    ``thickness`` inward along the normals: point sets whose convex hulls (MuJoCo builds
    them) cover the surface, which is all contacts need. The core's
    ``TriMesh::convex_pieces`` (docs/pick.md)."""
    return _lamina.mesh_convex_pieces(np.ascontiguousarray(v, dtype=np.float64),
                                      np.ascontiguousarray(f, dtype=np.uint32), pieces, thickness, samples, seed)


# ---------------------------------------------------------------- the MJCF world
def _gripper_dims(text: str | None) -> dict:
    g = tomllib.loads(DEFAULT_GRIPPER)
    if text:
        g.update(tomllib.loads(text))
    return g


def _f(x) -> str:
    return " ".join(f"{float(a):.9g}" for a in np.ravel(x))


ARM_MASSES = [20.0, 12.0, 6.0, 5.0, 2.5, 1.0]  # kg per link (the MJCF's and the URDF's)


def _quat_rx_rz(alpha: float, rz: float) -> np.ndarray:
    """Quaternion (w, x, y, z: MJCF's order) of Rx(alpha) · Rz(rz)."""
    x, y, z, w = _lamina.matrix_to_quaternion(np.ascontiguousarray(_rx_rz(alpha, rz)))
    return np.array([w, x, y, z])


def arm_links() -> list[tuple[np.ndarray, np.ndarray, np.ndarray, float]]:
    """Link i's (0…5) frame in link i−1's — origin and rotation Rx(α) · Rz(offset): the
    DH step before it, turned by its joint's offset — with the origin of the next frame
    in it (the link's capsule runs there) and its radius: what the MJCF and the URDF
    (:mod:`lamina.robot`) of the arm are built from."""
    dh, radii = ARM.dh, ARM.radii
    out = []
    for i in range(6):
        a, _, d, off = dh[i]
        if i == 0:
            pos, rot = np.zeros(3), _rx_rz(0.0, off)
        else:
            pa, palpha, pd, _ = dh[i - 1]
            pos, rot = np.array([pa, 0.0, pd]), _rx_rz(palpha, off)
        out.append((pos, rot, np.array([a, 0.0, d]), [0.1, radii[0], radii[1], radii[2], radii[3], radii[3]][i]))
    return out


def _rx_rz(alpha: float, rz: float) -> np.ndarray:
    """Rx(alpha) · Rz(rz)."""
    ca, sa, cz, sz = np.cos(alpha), np.sin(alpha), np.cos(rz), np.sin(rz)
    return np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]]) @ np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])


def arm_mjcf(gripper_text: str | None = None, force: float = 100.0) -> str:
    """The arm (six hinges, standard DH frames, link capsules, gravity compensated) with
    the parallel gripper on its flange (two slide jaws), as MJCF bodies; its actuators
    follow in ``_actuators``."""
    g = _gripper_dims(gripper_text)
    dh, lim = ARM.dh, ARM.limits
    masses = ARM_MASSES
    xml, close = [], []
    # body i carries joint i; its frame is frame i−1 turned by the DH offset
    for i, (pos, rot, tip, r) in enumerate(arm_links()):
        x, y, z, w = _lamina.matrix_to_quaternion(np.ascontiguousarray(rot))
        quat = np.array([w, x, y, z])  # MJCF's order
        # the capsule of this link: its origin to the next frame's origin
        length = float(np.linalg.norm(tip))
        col = 'contype="0" conaffinity="0"' if i == 0 else 'contype="2" conaffinity="1"'
        geom = (f'<geom type="capsule" fromto="0 0 0 {_f(tip)}" size="{r:.4g}" {col} rgba=".9 .5 .1 1"/>'
                if length > 1e-6 else "")
        inertia = masses[i] * max(length, 0.1) ** 2 / 12.0
        xml.append(f'<body name="link{i + 1}" pos="{_f(pos)}" quat="{_f(quat)}" gravcomp="1">'
                   f'<joint name="j{i + 1}" axis="0 0 1" range="{lim[i][0]:.9g} {lim[i][1]:.9g}" damping="50" armature="0.5"/>'
                   f'<inertial pos="{_f(tip / 2)}" mass="{masses[i]}" diaginertia="{inertia:.4g} {inertia:.4g} {inertia:.4g}"/>'
                   f'{geom}')
        close.append("</body>")
    a6, alpha6, d6, _ = dh[5]
    depth = float(_lamina.tcp_depth(gripper_text))
    t, w, fl, pad = g["finger_thickness"], g["finger_width"], g["finger_length"], g["pad"]
    px, py, pz = g["palm"]
    # gripper frame (x closes, z approaches) origin at the TCP = flange + depth·z
    base = depth + pad / 2 - fl  # the fingers' bases, along the flange's z
    fz = base + fl / 2
    half = g["max_opening"] / 2
    fingers = "".join(
        f'<body name="finger{k}" pos="0 0 0" gravcomp="1">'
        f'<joint name="f{k}" type="slide" axis="{sgn} 0 0" range="0 {half:.6g}" damping="40" armature="0.05"/>'
        f'<inertial pos="{sgn * t / 2:.6g} 0 {fz:.6g}" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>'
        f'<geom name="finger{k}" type="box" pos="{sgn * t / 2:.6g} 0 {fz:.6g}" size="{t / 2:.6g} {w / 2:.6g} {fl / 2:.6g}" '
        f'contype="4" conaffinity="1" friction="1.0 0.02 0.001" condim="6" rgba=".3 .3 .3 1"/></body>'
        for k, sgn in ((1, -1), (2, 1)))
    tool = (f'<body name="flange" pos="{_f([a6, 0.0, d6])}" quat="{_f(_quat_rx_rz(alpha6, 0.0))}">'
            f'<inertial pos="0 0 {pz / 2:.6g}" mass="1.4" diaginertia="2e-3 2e-3 2e-3"/>'
            f'<geom name="palm" type="box" pos="0 0 {pz / 2:.6g}" size="{px / 2:.6g} {py / 2:.6g} {pz / 2:.6g}" '
            f'contype="2" conaffinity="1" rgba=".5 .5 .55 1"/>'
            f'<site name="tcp" pos="0 0 {depth:.9g}" size="0.005"/>{fingers}</body>')
    return "".join(xml) + tool + "".join(reversed(close))


def _actuators(force: float) -> str:
    kp = [30000, 30000, 20000, 5000, 5000, 2000]
    a = "".join(f'<position name="a{i + 1}" joint="j{i + 1}" kp="{kp[i]}" kv="{kp[i] / 20:.6g}" '
                f'ctrlrange="{ARM.limits[i][0]:.9g} {ARM.limits[i][1]:.9g}"/>' for i in range(6))
    # the PG 70's jaws are coupled (one drive, both jaws symmetric): f2 = f1, one actuator
    # whose force is shared by the two jaws (each pushes with `force`)
    a += f'<position name="grip" joint="f1" kp="40000" forcerange="{-2 * force:.6g} {2 * force:.6g}" ctrlrange="0 0.1"/>'
    return a


def world_mjcf(meshes: list[tuple[np.ndarray, np.ndarray]], table_z: float, table_box: tuple, gripper_text=None,
               force: float = 100.0, density: float = 500.0, friction: float = 0.4, pieces: int = 24,
               props: list | None = None) -> str:
    """The whole MJCF: table box, the arm with the gripper, each object a free body of
    convex pieces with its closed mesh's mass properties (``props``: those already
    computed by :func:`mass_properties`, one per mesh)."""
    assets, bodies = [], []
    props = props or [mass_properties(v, f, density) for v, f in meshes]
    for i, ((v, f), (m, com, inertia)) in enumerate(zip(meshes, props)):
        geoms = []
        for j, p in enumerate(convex_pieces(v, f, pieces, seed=i)):
            assets.append(f'<mesh name="o{i}p{j}" vertex="{_f(p - com)}"/>')
            geoms.append(f'<geom type="mesh" mesh="o{i}p{j}" contype="1" conaffinity="7" '
                         f'friction="{friction} 0.02 0.001" condim="6" rgba=".2 .6 .9 1" mass="0"/>')
        full = _f([inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]])
        bodies.append(f'<body name="object{i}" pos="{_f(com)}"><freejoint name="object{i}"/>'
                      f'<inertial pos="0 0 0" mass="{m:.9g}" fullinertia="{full}"/>{"".join(geoms)}</body>')
    (x0, y0, x1, y1) = table_box
    table = (f'<geom name="table" type="box" pos="{_f([(x0 + x1) / 2, (y0 + y1) / 2, table_z - 0.02])}" '
             f'size="{_f([(x1 - x0) / 2, (y1 - y0) / 2, 0.02])}" contype="1" conaffinity="7" friction="{friction} 0.02 0.001" '
             f'rgba=".8 .75 .6 1"/>')
    return (f'<mujoco model="lamina pick"><compiler angle="radian" autolimits="true"/>'
            f'<option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="10" noslip_iterations="4"/>'
            f'<asset>{"".join(assets)}</asset>'
            f'<worldbody><light pos="0 0 3" dir="0 0 -1"/>{table}{arm_mjcf(gripper_text, force)}{"".join(bodies)}</worldbody>'
            f'<equality><joint joint1="f2" joint2="f1" polycoef="0 1 0 0 0"/></equality>'
            f'<actuator>{_actuators(force)}</actuator></mujoco>')


# ---------------------------------------------------------------- trajectory file
def write_trajectory_csv(path, samples: np.ndarray) -> None:
    """``t,q1…q6,gripper,phase``: seconds, radians (lamina's joint zero, docs/pick.md),
    commanded jaw opening in metres, phase 1–5; one row per controller period."""
    rows = [TRAJECTORY_HEADER] + [",".join([f"{r[0]:.4f}"] + [f"{x:.6f}" for x in r[1:7]] + [f"{r[7]:.5f}", str(int(r[8]))])
                                  for r in samples]
    write_text_atomic(path, "\n".join(rows) + "\n")


def read_trajectory_csv(path) -> np.ndarray:
    """The rows of a trajectory CSV (n × 9); a wrong header or row is a ValueError naming the line."""
    lines = Path(path).read_text().splitlines()
    if not lines or lines[0].strip() != TRAJECTORY_HEADER:
        raise InvalidInputError(f"{path}:1: expected the header '{TRAJECTORY_HEADER}'")
    out = []
    for k, line in enumerate(lines[1:], start=2):
        parts = line.split(",")
        if len(parts) != 9:
            raise InvalidInputError(f"{path}:{k}: expected 9 values, got {len(parts)}")
        try:
            out.append([float(p) for p in parts])
        except ValueError as e:
            raise InvalidInputError(f"{path}:{k}: {e}") from None
    return np.array(out).reshape(-1, 9)


# ---------------------------------------------------------------- running it
@dataclass
class PickResult:
    success: bool
    report: dict
    samples: np.ndarray
    mjcf: str
    plan: dict = field(default_factory=dict)


def _body_pose(data, bid):
    return data.xpos[bid].copy(), data.xmat[bid].reshape(3, 3).copy()


def _on_table(v: np.ndarray, table_z: float, flat: float = 0.004) -> np.ndarray:
    """The reconstruction set down on the table: lowered (or raised) until its lowest
    point touches the plane — the scanner does not see what holds an object up (legs
    under a table top) — and the vertices within ``flat`` of it flattened onto it, the
    unseen contact patch an object stands on."""
    v = v.copy()
    v[:, 2] -= v[:, 2].min() - table_z
    v[v[:, 2] < table_z + flat, 2] = table_z
    return v


def pick(meshes: list, target: int, goal, table_z: float = 0.0, gripper: str | os.PathLike | None = None,
         physics: list | None = None, physics_target: int | None = None, table_box: tuple | None = None,
         density: float = 500.0, friction: float = 0.4, force: float | None = None, seed: int = 0,
         rate: float = 100.0, tolerance: float = 0.02, settle: float = 1.5,
         speeds: tuple = (0.4, 0.04, 0.05, 0.4, 0.04), release_gap: float = 0.0,
         progress=None) -> PickResult:
    """Picks ``meshes[target]`` (closed reconstructions ``(V, F)``, base frame, resting on
    the table ``z = table_z``) and places it so that its reference point — its centre of
    mass in x, y; the table's height in z — ends at ``goal``.

    ``physics``: the meshes the physics runs on (e.g. the scene's true objects, with
    ``physics_target`` the one picked); default: the reconstructions themselves, set down
    on the table and settled before planning. Returns the success, a report and the
    trajectory (n × 9). Success (the issue's rule): lifted by half the lift height or
    more, held — both jaws on it from the close to the release (no gap over 50 ms) — and
    released with the reference point within ``tolerance`` of ``goal``. The largest slip
    of its centre of mass in the gripper's frame is reported too. Also reported:
    ``stays_put`` — still within ``tolerance`` at rest, 1 s after the arm has backed off
    (an object that topples once let go fails it). ``progress(done, total)``: called as
    the physics steps through the motion."""
    import mujoco

    gtext = Path(gripper).read_text() if gripper else None
    from .interop import mesh_arrays

    meshes = [mesh_arrays(m) for m in meshes]
    if not 0 <= target < len(meshes):
        raise InvalidInputError(f"object {target} does not exist ({len(meshes)} objects)")
    goal = np.asarray(goal, dtype=np.float64)
    if goal.shape != (3,) or not np.all(np.isfinite(goal)):
        raise InvalidInputError("the goal must be three finite numbers x, y, z (m)")
    gdims = _gripper_dims(gtext)
    truth = physics is not None
    if physics is not None:
        phys = [mesh_arrays(m) for m in physics]
        pt = physics_target
        if pt is None or not 0 <= pt < len(phys):
            raise InvalidInputError("physics_target must name one of the physics meshes")
    else:
        phys = [(_on_table(v, table_z), f) for v, f in meshes]
        pt = target
    if table_box is None:
        pts = np.vstack([v for v, _ in phys] + [goal[None]])
        lo, hi = pts[:, :2].min(0) - 0.25, pts[:, :2].max(0) + 0.25
        table_box = (lo[0], lo[1], hi[0], hi[1])
    props = [mass_properties(v, f, density) for v, f in phys]
    mass = props[pt][0]
    if mass > gdims["payload"]:
        raise InvalidInputError(f"object {target} weighs {mass:.2f} kg, above the gripper's payload {gdims['payload']} kg")
    if force is None:  # holds it three times over by friction, within the PG 70's range
        need = 3.0 * mass * 9.81 / (2 * friction)
        force = float(np.clip(max(need, 0.5 * gdims["force"][1]), gdims["force"][0], gdims["force"][1]))
    xml = world_mjcf(phys, table_z, table_box, gtext, force, density, friction, props=props)
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    home = np.array(ARM.home)
    data.qpos[[model.jnt_qposadr[model.joint(f"j{i + 1}").id] for i in range(6)]] = home
    data.qpos[[model.jnt_qposadr[model.joint(f"f{k}").id] for k in (1, 2)]] = gdims["max_opening"] / 2
    data.ctrl[:6] = home
    data.ctrl[6] = gdims["max_opening"] / 2
    mujoco.mj_forward(model, data)
    bodies = [model.body(f"object{i}").id for i in range(len(phys))]
    start = [data.xpos[b].copy() for b in bodies]
    for _ in range(int(settle / model.opt.timestep)):  # the objects come to rest
        mujoco.mj_step(model, data)
    moved = [float(np.linalg.norm(data.xpos[b] - s)) for b, s in zip(bodies, start)]

    def posed(i):  # physics mesh i where it is now
        p, r = _body_pose(data, bodies[i])
        return (phys[i][0] - props[i][1]) @ r.T + p

    # plan on what the robot knows: the reconstructions (settled, when they are the physics)
    seen = meshes if truth else [(posed(i), f) for i, (_, f) in enumerate(phys)]
    v, f = seen[target]
    others = [m for i, m in enumerate(seen) if i != target]
    gp = plan_grasps((v, f), None, others, gripper, table_z, friction=friction, density=density, per_part=20, seed=seed)
    grasps = sorted(gp.grasps, key=lambda g: -g.score)
    if not grasps:
        raise InvalidInputError(f"object {target}: no collision-free antipodal grasp for the gripper")
    com_seen = np.asarray(gp.centre_of_mass)
    reference = np.array([com_seen[0], com_seen[1], table_z])
    plan = _lamina.plan_pick([(np.ascontiguousarray(a), np.ascontiguousarray(b)) for a, b in seen], target,
                             [(g.matrix, g.opening) for g in grasps],
                             reference.tolist(), goal.tolist(), table_z=table_z, start=home.tolist(),
                             gripper_toml=gtext, rate=rate, seed=seed, speeds=tuple(speeds),
                             release_gap=release_gap)
    samples = plan.samples
    # execute: the controller interpolates the trajectory's rows at the physics rate
    bt = bodies[pt]
    tcp = model.site("tcp").id
    arm_bodies = {model.body(f"link{i}").id for i in range(2, 7)} | {model.body("flange").id}
    arm_geoms = {g for g in range(model.ngeom) if model.geom_bodyid[g] in arm_bodies}
    fingers = {model.geom("finger1").id, model.geom("finger2").id}
    hit = set()
    lost = longest_lost = 0  # steps in a row without both jaws on the object
    t_end, ph_end = samples[-1, 0], plan.phase_end
    open_t = samples[(samples[:, 8] == 5) & (samples[:, 7] > 0)][0, 0]
    r_start = data.xmat[bt].reshape(3, 3).copy()
    rel0 = z0 = z_lift = at_release = tilt = None
    max_slip = 0.0
    steps = int(np.ceil((t_end + 1.0) / model.opt.timestep))
    for k in range(steps):
        t = k * model.opt.timestep
        if progress is not None and k % 500 == 0:
            progress(k, steps)  # simulated steps done of all
        row = [np.interp(t, samples[:, 0], samples[:, c]) for c in range(1, 8)]
        data.ctrl[:6] = row[:6]
        data.ctrl[6] = row[6] / 2
        mujoco.mj_step(model, data)
        in_tcp = data.site_xmat[tcp].reshape(3, 3).T @ (data.xpos[bt] - data.site_xpos[tcp])
        if rel0 is None and t >= ph_end[1]:
            rel0, z0 = in_tcp, data.xpos[bt][2]
        if rel0 is not None and t < open_t:
            max_slip = max(max_slip, float(np.linalg.norm(in_tcp - rel0)))
        if at_release is None and t >= open_t:
            # where it is let go: the reference point, and how far it turned since it stood
            p_now = posed(pt)
            at_release = np.array([data.xpos[bt][0], data.xpos[bt][1], p_now[:, 2].min()])
            c = (np.trace(r_start.T @ data.xmat[bt].reshape(3, 3)) - 1) / 2
            tilt = float(np.degrees(np.arccos(np.clip(c, -1, 1))))
        if z_lift is None and t >= ph_end[2]:
            z_lift = data.xpos[bt][2]
        touching = set()
        for c in data.contact[:data.ncon]:
            for a, b in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
                if a in arm_geoms and model.geom_bodyid[b] != bt:
                    hit.add(model.geom(b).name or model.body(model.geom_bodyid[b]).name)
                if a in fingers and model.geom_bodyid[b] == bt:
                    touching.add(a)
        if rel0 is not None and t < open_t:
            lost = 0 if touching == fingers else lost + 1
            longest_lost = max(longest_lost, lost)
    final = posed(pt)
    ref_now = np.array([data.xpos[bt][0], data.xpos[bt][1], final[:, 2].min()])
    err = float(np.linalg.norm(ref_now - goal))
    release_err = float(np.linalg.norm(at_release - goal)) if at_release is not None else float("inf")
    lift = None if z_lift is None or z0 is None else float(z_lift - z0)
    lifted = lift is not None and lift > 0.05
    held = longest_lost * model.opt.timestep <= 0.05  # never dropped: both jaws on it
    placed = release_err <= tolerance
    stays = err <= tolerance
    success = bool(lifted and held and placed)
    g = grasps[plan.grasp]
    report = {
        "success": success, "lifted": bool(lifted), "held": bool(held), "placed": bool(placed),
        "stays_put": bool(stays), "goal": goal.tolist(),
        "reference_at_release": None if at_release is None else at_release.tolist(), "release_error_m": release_err,
        "tilt_at_release_deg": tilt, "final_reference": ref_now.tolist(), "placement_error_m": err,
        "largest_slip_in_gripper_m": max_slip, "longest_without_both_jaws_s": longest_lost * model.opt.timestep,
        "lift_m": lift, "tolerance_m": tolerance,
        "arm_contacts_with_other_things": sorted(hit),
        "physics_objects": "given meshes (truth)" if truth else "the reconstructions, settled",
        "object": target, "mass_kg": mass, "grip_force_n": force, "settling_displacement_m": moved,
        "grasp": {"index": plan.grasp, "turned_180": plan.flipped, "score": g.score, "part": g.part,
                  "opening_m": g.opening, "tcp_matrix": plan.grasp_tcp},
        "grasps_passed_over": plan.rejected, "place_tcp_matrix": plan.place_tcp,
        "phases": [{"phase": i + 1, "name": PHASES[i + 1], "ends_s": ph_end[i]} for i in range(5)],
        "duration_s": float(t_end), "samples": int(len(samples)), "rate_hz": rate,
        "arm": ARM.name, "gripper": gdims["name"], "physics": f"MuJoCo {mujoco.__version__}",
    }
    return PickResult(success, report, samples, xml, {"grasp": plan.grasp, "flipped": plan.flipped, "phase_end": plan.phase_end})


def write_pick(r: PickResult, out_dir: str | os.PathLike) -> None:
    """``trajectory.csv``, ``report.json`` and ``world.xml`` (the MJCF) of a pick into
    ``out_dir``, all or nothing."""
    with staged(out_dir) as stage:
        write_trajectory_csv(stage / "trajectory.csv", r.samples)
        write_text_atomic(stage / "report.json", json.dumps(r.report, indent=1))
        write_text_atomic(stage / "world.xml", r.mjcf)


def pick_scene_dir(d, obj: int, goal, out_dir, table_z: float | None = None, physics: str = "reconstructed",
                   **kw) -> PickResult:
    """``lamina pick``: picks ``object_NN`` of the scene directory ``d`` (its
    ``closed/object_NN.ply`` as ``lamina demo`` writes them, or ``object_NN.ply`` in it;
    the table at ``table_z``, or the height of its segmentation's plane, else 0) to
    ``goal`` and writes the pick into ``out_dir`` (:func:`write_pick`).
    ``physics="truth"`` runs the physics on the scene's true objects (``truth/*.ply``,
    written by ``lamina simulate``/``demo``), the reconstructions being what the planner
    sees."""
    ws = Workspace(d)
    files = ws.scene_meshes()
    numbers = [f.number for f in files]
    if obj not in numbers:
        raise InvalidInputError(f"{d}: no {object_file_name(obj)} (objects: {', '.join(f.path.stem for f in files)})")
    meshes = [_lamina.read_mesh(os.fspath(f.path)) for f in files]
    tz = table_z if table_z is not None else ws.table_z()
    tz = tz if tz is not None else 0.0
    target = numbers.index(obj)
    if physics == "truth":
        tfiles = ws.truth_files()
        if not tfiles:
            raise FileNotFoundError(f"{d}: no truth/*.ply (written by lamina simulate and lamina demo)")
        true = [_lamina.read_mesh(os.fspath(p)) for p in tfiles]
        c = meshes[target][0].mean(0)[:2]
        pt = int(np.argmin([np.linalg.norm(v.mean(0)[:2] - c) for v, _ in true]))
        r = pick(meshes, target, goal, tz, physics=true, physics_target=pt, **kw)
        r.report["physics_object_file"] = os.fspath(tfiles[pt])
    elif physics == "reconstructed":
        r = pick(meshes, target, goal, tz, **kw)
    else:
        raise InvalidInputError(f"physics must be 'reconstructed' or 'truth', not {physics!r}")
    r.report["scene"] = os.fspath(d)
    r.report["object_file"] = os.fspath(files[target].path)
    write_pick(r, out_dir)
    return r
