"""Typed stub of the Rust extension module (crates/lamina-py)."""

from collections.abc import Sequence
from os import PathLike
from typing import ClassVar

import numpy as np
import numpy.typing as npt

__version__: str

F64 = npt.NDArray[np.float64]
U32 = npt.NDArray[np.uint32]
I64 = npt.NDArray[np.int64]
Path = str | PathLike[str]
Matrix4 = Sequence[Sequence[float]]

class LaminaError(Exception): ...
class ParseError(LaminaError): ...
class ConfigError(LaminaError): ...
class InvalidInputError(LaminaError, ValueError): ...
class TelegramError(LaminaError): ...

def zyz_to_matrix(alpha: float, beta: float, gamma: float) -> F64: ...
def matrix_to_zyz(r: F64) -> tuple[float, float, float]: ...
def rpy_to_matrix(roll: float, pitch: float, yaw: float) -> F64: ...
def matrix_to_rpy(r: F64) -> tuple[float, float, float]: ...
def quaternion_to_matrix(q: Sequence[float] | tuple[float, float, float, float]) -> F64: ...
def matrix_to_quaternion(r: F64) -> tuple[float, float, float, float]: ...
def interpolate_pose(a: F64, b: F64, f: float) -> F64: ...

class HandEye:
    def __init__(self, matrix: F64 | None = None, range_offset: float = 0.0) -> None: ...
    @property
    def range_offset(self) -> float: ...
    @staticmethod
    def load(path: str | PathLike[str]) -> HandEye: ...
    def save(self, path: str | PathLike[str]) -> None: ...
    def to_toml(self) -> str: ...
    @property
    def matrix(self) -> F64: ...

class Scanner:
    def __init__(
        self,
        start_deg: float = 55.0,
        end_deg: float = 125.0,
        step_deg: float = 0.5,
        range_min: float = 0.7,
        range_max: float = 3.0,
        rate_hz: float = 190.0,
    ) -> None: ...
    rays: int
    start_deg: float
    end_deg: float
    step_deg: float
    range_min: float
    range_max: float
    rate_hz: float
    def angles(self) -> F64: ...

class _Record:
    """Stub-only base of the frozen result records below (not in the module): read-only
    fields, their names in __match_args__, and to_dict()."""
    __match_args__: ClassVar[tuple[str, ...]]
    def to_dict(self) -> dict[str, object]: ...

# ------------------------------------------------------------------ clouds and files
class Cloud:
    def __init__(
        self,
        points: F64,
        normals: F64 | None = None,
        viewpoints: F64 | None = None,
        scan: U32 | None = None,
        ray: U32 | None = None,
        intensity: F64 | None = None,
    ) -> None: ...
    @property
    def points(self) -> F64: ...
    @property
    def normals(self) -> F64 | None: ...
    @property
    def viewpoints(self) -> F64 | None: ...
    @property
    def scan(self) -> U32 | None: ...
    @property
    def ray(self) -> U32 | None: ...
    @property
    def intensity(self) -> F64 | None: ...
    def __len__(self) -> int: ...

class PcdHeader(_Record):
    width: int
    height: int
    viewpoint: list[float]
    fields: list[str]
    encoding: str

def transform(
    ranges: F64, poses: F64, scanner: Scanner | None = None, hand_eye: HandEye | None = None, threads: int = 0
) -> Cloud: ...
def transform_rays(
    ranges: F64, first: F64, last: F64, scanner: Scanner | None = None, hand_eye: HandEye | None = None
) -> Cloud: ...
def read_carmen(path: Path) -> tuple[F64, F64, F64]: ...
def write_carmen(path: Path, ranges: F64, poses: F64, stamps: F64) -> None: ...
def read_path(path: Path) -> tuple[F64, F64]: ...
def write_path(path: Path, poses: F64, segments: F64) -> None: ...
def trajectory_duration(poses: F64, segments: F64) -> float: ...
def read_cloud(path: Path) -> Cloud: ...
def read_pcd(path: Path) -> tuple[Cloud, PcdHeader]: ...
def write_cloud(path: Path, cloud: Cloud, encoding: str = "binary") -> None: ...
def read_mesh(path: Path) -> tuple[F64, U32]: ...
def write_mesh(path: Path, vertices: F64, triangles: U32) -> None: ...
def scan_runs(scan: U32) -> list[tuple[int, int]]: ...

# ------------------------------------------------------------------ simulation
class Scene:
    @staticmethod
    def builtin(name: str, detail: float = 1.0) -> Scene: ...
    @staticmethod
    def load(path: Path) -> Scene: ...
    def ground_truth(self) -> tuple[F64, U32]: ...
    def objects(self) -> list[tuple[str, F64, U32]]: ...
    @property
    def table_height(self) -> float | None: ...

def sweep(
    scene: Scene,
    hand_eye: HandEye | None = None,
    passes: int = 1,
    spacing: float = 0.002,
    height: float | None = None,
    half_length: float | None = None,
    aim_ratio: float = 0.5,
    speed: float = 1.0,
) -> tuple[F64, F64]: ...
def calibration_trajectory(
    scene: Scene,
    hand_eye: HandEye | None = None,
    poses: int = 30,
    sweep: int = 10,
    spread_deg: float = 35.0,
    distance: tuple[float, float] = (0.75, 1.4),
    fan_deg: float = 25.0,
    offset: float = 0.6,
    speed: float = 20.0,
    seed: int = 0,
) -> tuple[F64, F64]: ...

class Simulation:
    def __init__(
        self,
        scene: Scene,
        poses: F64,
        segments: F64,
        scanner: Scanner | None = None,
        hand_eye: HandEye | None = None,
        noise: bool = True,
        seed: int = 0,
        noise_scale: float = 1.0,
    ) -> None: ...
    @property
    def n_scans(self) -> int: ...
    @property
    def rays(self) -> int: ...
    @property
    def poses(self) -> F64: ...
    @property
    def stamps(self) -> F64: ...
    @property
    def duration(self) -> float: ...
    @property
    def warnings(self) -> list[str]: ...
    def arm_pose(self, times: F64) -> F64: ...
    def run(self, start: int, stop: int, threads: int = 0, last_poses: F64 | None = None) -> F64: ...

class RayMesh:
    def __init__(self, vertices: F64, triangles: U32) -> None: ...
    def cast(self, origins: F64, directions: F64, t_max: float = ..., threads: int = 0) -> tuple[F64, I64]: ...

# ------------------------------------------------------------------ filters and segmentation
def knn(points: F64, k: int, queries: F64 | None = None, threads: int = 0) -> tuple[I64, F64]: ...
def pass_through(points: F64, axis: str = "z", min: float = ..., max: float = ..., negative: bool = False) -> I64: ...
def crop_box(points: F64, min: Sequence[float], max: Sequence[float], negative: bool = False) -> I64: ...
def statistical_outlier(
    points: F64, mean_k: int = 50, stddev_mul: float = 1.0, negative: bool = False, threads: int = 0
) -> tuple[I64, F64, float]: ...
def radius_outlier(points: F64, radius: float, min_neighbors: int, negative: bool = False, threads: int = 0) -> I64: ...
def voxel_grid(
    cloud: Cloud,
    leaf: Sequence[float],
    mode: str = "centroid",
    min_points_per_voxel: int = 0,
    filter_axis: str | None = None,
    filter_limits: tuple[float, float] | None = None,
    filter_negative: bool = False,
) -> Cloud: ...
def estimate_normals(
    points: F64,
    k: int | None = None,
    radius: float | None = None,
    viewpoints: F64 | None = None,
    viewpoint: Sequence[float] = ...,
    threads: int = 0,
) -> tuple[F64, F64]: ...
def moving_least_squares(
    points: F64,
    search_radius: float,
    polynomial_order: int = 2,
    upsampling: str = "none",
    upsampling_radius: float = 0.0,
    upsampling_step: float = 0.0,
    threads: int = 0,
) -> tuple[F64, F64, F64, I64]: ...
def ransac_plane(
    points: F64,
    threshold: float,
    iterations: int = 1000,
    probability: float = 0.99,
    optimize: bool = True,
    axis: Sequence[float] | None = None,
    eps_angle: float = 0.0,
    seed: int = 0,
    indices: I64 | None = None,
    threads: int = 0,
) -> tuple[list[float], I64] | None: ...
def convex_hull_2d(points: F64) -> I64: ...
def convex_hull_3d(points: F64) -> tuple[F64, U32]: ...
def project_on_plane(points: F64, coefficients: Sequence[float]) -> F64: ...
def polygonal_prism(
    points: F64, coefficients: Sequence[float], hull: F64, height_min: float = 0.0, height_max: float = ...,
    indices: I64 | None = None,
) -> I64: ...
def euclidean_clusters(
    points: F64, tolerance: float, min_size: int = 1, max_size: int = ..., indices: I64 | None = None
) -> list[I64]: ...
def pipeline_defaults() -> str: ...

class PlaneFit(_Record):
    coefficients: list[float]
    inliers: int
    rms: float

class StageTime(_Record):
    name: str
    points_in: int
    points_out: int
    seconds: float

class PipelineResult(_Record):
    filtered: Cloud
    planes: list[PlaneFit]
    table: Cloud | None
    table_hull: F64
    clusters: list[Cloud]
    stages: list[StageTime]
    config: str

def run_pipeline(
    cloud: Cloud, config: str | None = None, config_name: str = "config", sets: Sequence[tuple[str, str]] = ...,
    threads: int = 0,
) -> PipelineResult: ...

# ------------------------------------------------------------------ neighbours
class ProximityGraph:
    def __init__(self, v: int = 10, cell: float | None = None, cell_factor: float = 1.5, warmup_points: int = 2048) -> None: ...
    @staticmethod
    def from_cloud(
        cloud: Cloud, v: int = 10, cell: float | None = None, cell_factor: float = 1.5, warmup_points: int = 2048
    ) -> ProximityGraph: ...
    def insert_scan(self, points: F64, viewpoint: Sequence[float] | None = None) -> int: ...
    def flush(self) -> None: ...
    def knn(self, node: int, k: int) -> tuple[I64, F64]: ...
    def knn_point(self, xyz: Sequence[float], k: int) -> tuple[I64, F64]: ...
    def radius(self, node: int, r: float) -> tuple[I64, F64]: ...
    def knn_all(self, k: int, threads: int = 0) -> tuple[npt.NDArray[np.int64], F64]: ...
    def neighbors(self, node: int) -> I64: ...
    def remove(self, node: int) -> bool: ...
    def remove_many(self, nodes: I64) -> int: ...
    def __len__(self) -> int: ...
    @property
    def live(self) -> int: ...
    @property
    def v(self) -> int: ...
    @property
    def cell(self) -> float | None: ...
    @property
    def scans(self) -> int: ...
    def memory_bytes(self) -> int: ...

class ThesisGraph:
    def __init__(self, v: int = 10, m: int = 30, d: float = 0.02, w_s: int = 5, w_p: int = 5) -> None: ...
    def insert_scan(self, points: F64) -> int: ...
    def knn(self, node: int, k: int) -> tuple[I64, F64]: ...
    def knn_all(self, k: int, threads: int = 0) -> tuple[npt.NDArray[np.int64], F64]: ...
    def remove(self, node: int) -> bool: ...
    def __len__(self) -> int: ...
    @property
    def global_searches(self) -> int: ...
    def memory_bytes(self) -> int: ...

class KdTree:
    def __init__(self, points: F64) -> None: ...
    def knn(self, queries: F64, k: int, threads: int = 0) -> tuple[npt.NDArray[np.int64], F64]: ...
    def __len__(self) -> int: ...

# ------------------------------------------------------------------ meshes and their evaluation
class GridMesh(_Record):
    vertices: F64
    faces: U32
    source: I64
    pass_: U32
    max_edge: float
    passes: int
    rejected_edge: int
    rejected_view: int
    rejected_overlap: int
    zipped_seams: int
    zip_triangles: int
    open_seams: int

class ProximityMesh(_Record):
    vertices: F64
    faces: U32
    source: I64
    sites: int
    l_edges: int
    kept_edges: int

def scan_grid_mesh(
    cloud: Cloud, max_edge: float | None = None, min_view_cos: float = 0.1, overlap: float | None = None,
    pass_jump: float = 20.0, zip: bool = True,
) -> GridMesh: ...
def viewpoint_mesh(
    cloud: Cloud, max_edge: float | None = None, min_view_cos: float = 0.1, overlap: float | None = None,
    pass_jump: float = 20.0, zip: bool = True,
) -> GridMesh: ...
def proximity_mesh(cloud: Cloud, k: int = 8, h: int = 3, max_face: int = 6) -> ProximityMesh: ...
def watertight_mesh(
    cloud: Cloud, voxel: float = 0.0025, truncation: float = 0.01, floor: float | None = None,
    max_vertices: int = 64000000, shadow_depth: float = 0.03, min_component: float = 0.0, free: Cloud | None = None, close_gaps: float = 0.03,
) -> tuple[F64, U32]: ...
def mesh_mass_properties(vertices: F64, faces: U32) -> tuple[float, F64, F64]: ...
def mesh_sample_surface(vertices: F64, faces: U32, n: int, seed: int = 0) -> tuple[F64, F64]: ...

class Topology(_Record):
    vertices: int
    faces: int
    edges: int
    degenerate_faces: int
    components: int
    boundary_edges: int
    boundary_loops: int
    non_manifold_edges: int
    non_manifold_vertices: int
    edge_manifold: bool
    vertex_manifold: bool
    watertight: bool
    oriented: bool
    self_intersections: int
    genus: int | None
    euler_characteristic: int

class FScore(_Record):
    tau: float
    precision: float
    recall: float
    f: float

class MeshEvaluation(_Record):
    accuracy: float
    completeness: float
    chamfer_l1: float
    hausdorff: float
    fscore: list[FScore]
    normal_consistency: float | None
    diagonal: float
    mesh_samples: int
    truth_samples: int
    topology: Topology

def mesh_topology(vertices: F64, faces: U32) -> Topology: ...
def evaluate_mesh(
    vertices: F64,
    faces: U32,
    truth_vertices: F64,
    truth_faces: U32 | None = None,
    truth_normals: F64 | None = None,
    samples: int = 100000,
    seed: int = 0,
    taus: Sequence[float] = ...,
    threads: int = 0,
) -> MeshEvaluation: ...
def point_mesh_distance(points: F64, vertices: F64, triangles: U32, threads: int = 0) -> F64: ...

# ------------------------------------------------------------------ parts, grasps, the pick
class ReebNode(_Record):
    band: int
    mu: tuple[float, float]
    area: float
    centroid: list[float]
    part: int

class Parts(_Record):
    mu: F64
    face_part: U32
    parts: int
    persistence_threshold: float
    nodes: list[ReebNode]
    arcs: list[tuple[int, int]]

def segment_parts(vertices: F64, faces: U32, bases: int = 150, levels: int = 16, min_area: float = 0.03) -> Parts: ...
def geodesic_distances(vertices: F64, faces: U32, source: int, refine: bool = True) -> F64: ...

class Grasp(_Record):
    part: int
    score: float
    position: list[float]
    quaternion_xyzw: list[float]
    zyz_deg: list[float]
    matrix: list[list[float]]
    closing_axis: list[float]
    approach: list[float]
    opening: float
    width: float
    contacts: list[list[float]]
    normals: list[list[float]]
    friction_angle_deg: float
    force: float

class GraspPlan(_Record):
    grasps: list[Grasp]
    mass: float
    centre_of_mass: list[float]
    antipodal: int
    collision_free: int
    gripper: str

def default_gripper_toml() -> str: ...
def plan_grasps(
    vertices: F64,
    faces: U32,
    parts: U32 | None = None,
    obstacles: Sequence[tuple[F64, U32]] = ...,
    gripper_toml: str | None = None,
    gripper_file: str = "gripper",
    friction: float = 0.4,
    table_z: float | None = None,
    samples: int = 2000,
    approaches: int = 12,
    clearance: float = 0.005,
    density: float = 500.0,
    mass: float | None = None,
    per_part: int = 10,
    seed: int = 0,
) -> GraspPlan: ...
def gripper_boxes(opening: float, behind: float = 0.0, gripper_toml: str | None = None) -> list[tuple[list[float], list[float]]]: ...

class ArmModel(_Record):
    name: str
    dh: list[tuple[float, float, float, float]]
    limits: list[tuple[float, float]]
    max_speed: list[float]
    radii: list[float]
    home: list[float]

class PickPlan(_Record):
    samples: F64
    grasp: int
    flipped: bool
    grasp_tcp: Matrix4
    place_tcp: Matrix4
    phase_end: list[float]
    rejected: list[str]

def arm_model() -> ArmModel: ...
def arm_frames(q: Sequence[float]) -> list[Matrix4]: ...
def arm_ik(flange: Matrix4, reference: Sequence[float]) -> list[list[float]]: ...
def tcp_depth(gripper_toml: str | None = None) -> float: ...
def plan_pick(
    objects: Sequence[tuple[F64, U32]],
    target: int,
    grasps: Sequence[tuple[Matrix4, float]],
    reference: Sequence[float],
    goal: Sequence[float],
    table_z: float | None = None,
    start: Sequence[float] | None = None,
    gripper_toml: str | None = None,
    approach: float = 0.08,
    lift: float = 0.10,
    release_gap: float = 0.0,
    rate: float = 100.0,
    margin: float = 0.01,
    speeds: tuple[float, float, float, float, float] = ...,
    seed: int = 0,
    max_iterations: int = 4000,
    max_grasps: int = 12,
) -> PickPlan: ...

# ------------------------------------------------------------------ calibration
class Similarity(_Record):
    rotation: list[list[float]]
    translation: list[float]
    scale: float
    rms: float

class Direction(_Record):
    vector: list[float]
    ratio: float
    std: float | None
    kind: str
    description: str
    advice: str

class CalibrationReport(_Record):
    target: str
    centre: list[float] | None
    radius: float | None
    normal: list[float] | None
    d: float | None
    std_translation: list[float | None]
    std_rotation: list[float | None]
    std_range_offset: float | None
    rms: float
    initial_rms: float
    scans: int
    points: int
    rounds: int
    iterations: int
    converged: bool
    condition: float
    lever: float
    directions: list[Direction]

def absolute_orientation(
    src: F64, dst: F64, weights: F64 | None = None, scale: bool = False, method: str = "horn"
) -> Similarity: ...
def calibrate(
    ranges: F64,
    poses: F64,
    target: str = "plane",
    radius: float | None = None,
    initial: HandEye | None = None,
    scanner: Scanner | None = None,
    range_offset: bool = False,
    huber: float = 0.01,
    initial_band: float = 0.05,
    weak_std: float = 2.5e-4,
    seed: int = 0,
) -> tuple[HandEye, CalibrationReport]: ...

# ------------------------------------------------------------------ live
class LiveResult(_Record):
    vertices: F64
    faces: U32
    source: U32
    max_edge: float
    plane: list[float] | None
    objects: list[U32]

class LiveSession:
    def __init__(
        self,
        scanner: Scanner | None = None,
        hand_eye: HandEye | None = None,
        max_edge: float | None = None,
        v: int = 10,
        plane_threshold: float = 0.01,
        height: tuple[float, float] = (0.01, 0.5),
        tolerance: float = 0.02,
        min_object: int = 100,
        plane_sample: int = 20000,
        first_fit: int = 5000,
        dedup: float | None = None,
        jump: float = 20.0,
    ) -> None: ...
    @property
    def scans(self) -> int: ...
    @property
    def points(self) -> int: ...
    def push(self, ranges: F64, poses: F64, last_poses: F64 | None = None) -> F64: ...
    def objects(self) -> list[U32]: ...
    def plane(self) -> list[float] | None: ...
    def triangles(self) -> U32: ...
    def points_since(self, start: int) -> F64: ...
    def cloud(self) -> Cloud: ...
    def finish(self) -> LiveResult: ...

# ------------------------------------------------------------------ device codecs (rig)
class ColaDeframer:
    def __init__(self, dialect: str = "b", max_len: int = ...) -> None: ...
    def push(self, data: bytes) -> list[bytes]: ...
    @property
    def corrupt(self) -> int: ...
    @property
    def skipped(self) -> int: ...
    @property
    def pending(self) -> int: ...

def cola_frame(dialect: str, payload: bytes) -> bytes: ...
def sopas_command(dialect: str, kind: str, name: str, args: Sequence[object] = ...) -> bytes: ...
def sopas_split(payload: bytes) -> tuple[str, str, bytes]: ...
def sopas_error(dialect: str, args: bytes) -> tuple[int, str]: ...
def sopas_uints(dialect: str, args: bytes, widths: Sequence[int]) -> list[int]: ...
def sopas_ints(dialect: str, args: bytes, widths: Sequence[int]) -> list[int]: ...

class ScanTelegram:
    @property
    def version(self) -> int: ...
    @property
    def serial(self) -> int: ...
    @property
    def device_status(self) -> tuple[int, int]: ...
    @property
    def telegram_counter(self) -> int: ...
    @property
    def scan_counter(self) -> int: ...
    @property
    def time_since_startup_us(self) -> int: ...
    @property
    def time_of_transmission_us(self) -> int: ...
    @property
    def scan_hz(self) -> float: ...
    @property
    def measurement_hz(self) -> float: ...
    @property
    def encoders(self) -> list[tuple[int, int]]: ...
    @property
    def angles(self) -> tuple[float, float, int] | None: ...
    @property
    def channels(self) -> list[str]: ...
    @property
    def name(self) -> str | None: ...
    def ranges(self) -> F64 | None: ...
    def remission(self) -> F64 | None: ...

def lmd_decode(dialect: str, payload: bytes) -> ScanTelegram: ...
def lmd_telegram(
    dialect: str, ranges: F64, start_deg: float, step_deg: float, telegram_counter: int, scan_counter: int,
    t_start_us: int, t_tx_us: int, scan_hz: float, measurement_hz: float, remission: F64 | None = None,
    encoder: int | None = None, serial: int = 0,
) -> bytes: ...

class Lms400Telegram:
    @property
    def time_us(self) -> int: ...
    @property
    def telegram_counter(self) -> int: ...
    @property
    def scan_counter(self) -> int: ...
    @property
    def scan_hz(self) -> float: ...
    @property
    def encoder(self) -> tuple[int, int]: ...
    @property
    def angles(self) -> tuple[float, float, int]: ...
    def ranges(self) -> F64: ...
    def remission(self) -> F64 | None: ...

def lms400_is_measurement(payload: bytes) -> bool: ...
def lms400_decode(payload: bytes) -> Lms400Telegram: ...
def lms400_telegram(
    ranges: F64, start_deg: float, step_deg: float, scan_hz: float, time_us: int, scan_counter: int,
    telegram_counter: int, remission: F64 | None = None, encoder: int = 0,
) -> bytes: ...
def lms400_command(
    what: str, with_remission: bool = True, level: int = 3, hash: int = ..., freq_hz: float = 190.0,
    resolution_deg: float = 0.5, start_deg: float = 55.0, range_deg: float = 70.0,
) -> bytes: ...

class RtdeSplitter:
    def __init__(self) -> None: ...
    def push(self, data: bytes) -> list[tuple[int, bytes]]: ...

def rtde_package(kind: int, payload: bytes) -> bytes: ...
def rtde_request_protocol_version(version: int) -> bytes: ...
def rtde_setup_outputs(frequency_hz: float, names: Sequence[str]) -> bytes: ...
def rtde_parse_setup_outputs(payload: bytes, names: Sequence[str]) -> tuple[int, list[str]]: ...
def rtde_setup_outputs_answer(id: int, types: Sequence[str | None]) -> bytes: ...
def rtde_parse_data(payload: bytes, recipe_id: int, types: Sequence[str]) -> list[float]: ...
def rtde_data_package(recipe_id: int, types: Sequence[str], values: Sequence[float]) -> bytes: ...
def rtde_parse_version(payload: bytes) -> list[int]: ...
def rtde_parse_text(payload: bytes) -> tuple[int, str, str]: ...
def ur_pose_zyz(poses: F64, inverse: bool = False) -> F64: ...
def rsi_parse_rob(packet: bytes) -> tuple[list[float], int]: ...
def rsi_sen_answer(ipoc: int) -> bytes: ...
def rsi_parse_sen_ipoc(packet: bytes) -> int: ...
def rsi_rob_packet(rist: Sequence[float], ipoc: int) -> bytes: ...
def kuka_pose_zyz(pose: Sequence[float], inverse: bool = False) -> list[float]: ...
def smp_command(what: str, module_id: int, position_mm: float = 0.0) -> bytes: ...
def smp_decode(buf: bytes) -> tuple[int, int, int, bytes, int] | None: ...
def smp_answer(module_id: int, cmd: int, data: bytes) -> bytes: ...
def pose_line_parse(line: str) -> tuple[float, list[float]] | None: ...
def pose_line_format(stamp: float, pose: Sequence[float]) -> str: ...

class ClockFit:
    @property
    def offset(self) -> float: ...
    @property
    def device_ref(self) -> float: ...
    @property
    def drift(self) -> float: ...
    @property
    def samples(self) -> int: ...
    @property
    def residual_median(self) -> float: ...
    @property
    def residual_p99(self) -> float: ...
    @property
    def uncertainty(self) -> float: ...
    def host(self, device: F64) -> F64: ...

def fit_clock(device: F64, host: F64) -> ClockFit: ...

class PoseTrack:
    def __init__(self, stamps: F64, poses: F64) -> None: ...
    @property
    def period(self) -> float: ...
    @property
    def span(self) -> tuple[float, float]: ...
    def __len__(self) -> int: ...
    def at(self, times: F64) -> tuple[F64, npt.NDArray[np.bool_]]: ...

class OnlineSync:
    def __init__(
        self, first_ray_s: float, last_ray_s: float, window_s: float = 20.0, refit_s: float = 0.5,
        max_pending: int = 4096, scanner: Scanner | None = None, hand_eye: HandEye | None = None,
    ) -> None: ...
    def add_sample(self, stamp: float, host: float, pose: Sequence[float]) -> None: ...
    def add_scan(self, id: int, t_zero_dev: float, t_tx_dev: float, host: float, ranges: F64) -> None: ...
    def drain(
        self, now: float, project: bool = True
    ) -> tuple[npt.NDArray[np.uint64], F64, F64, F64, Cloud | None] | None: ...
    @property
    def pending(self) -> int: ...
    @property
    def dropped_no_pose(self) -> int: ...
    @property
    def dropped_backlog(self) -> int: ...
    @property
    def refits(self) -> int: ...
    @property
    def fits(self) -> tuple[ClockFit | None, ClockFit | None]: ...
