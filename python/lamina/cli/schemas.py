"""The JSON that ``--json`` prints, per command, as JSON Schema (draft 2020-12): what
``lamina schema COMMAND`` prints and tests/test_cli_json.py validates every command's
output against. Every result is one object whose ``command`` names the command; paths
are strings, non-finite numbers null. Objects may grow new keys (additionalProperties);
the keys listed as required are kept from one version to the next."""

from __future__ import annotations

from typing import Any

INT: dict[str, Any] = {"type": "integer", "minimum": 0}
NUM: dict[str, Any] = {"type": "number"}
NUM_OR_NULL: dict[str, Any] = {"type": ["number", "null"]}
STR: dict[str, Any] = {"type": "string"}
PATH: dict[str, Any] = {"type": "string", "minLength": 1}
PATH_OR_NULL: dict[str, Any] = {"type": ["string", "null"]}
BOOL: dict[str, Any] = {"type": "boolean"}
VEC3: dict[str, Any] = {"type": "array", "items": NUM, "minItems": 3, "maxItems": 3}
FILES: dict[str, Any] = {"type": "object", "additionalProperties": {"anyOf": [PATH, {"type": "array", "items": PATH}]}}


def obj(required: dict[str, Any], optional: dict[str, Any] | None = None) -> dict[str, Any]:
    return {"type": "object", "required": sorted(required), "properties": {**required, **(optional or {})}}


def arr(items: dict[str, Any], min_items: int = 0) -> dict[str, Any]:
    return {"type": "array", "items": items, "minItems": min_items}


STAGE = obj({"name": STR, "points_in": INT, "points_out": INT, "seconds": NUM})
PLANE = obj({"coefficients": {"type": "array", "items": NUM, "minItems": 4, "maxItems": 4}, "inliers": INT, "rms": NUM})
CLUSTER = obj({"file": PATH, "size": INT, "centroid": VEC3, "bbox_min": VEC3, "bbox_max": VEC3})
GRASP = obj({"part": INT, "score": NUM, "position": VEC3, "quaternion_xyzw": arr(NUM, 4), "matrix": arr(arr(NUM, 4), 4),
             "approach": VEC3, "closing_axis": VEC3, "opening": NUM, "width": NUM, "force": NUM})
SCANNER = obj({"start_deg": NUM, "end_deg": NUM, "step_deg": NUM, "range_min": NUM, "range_max": NUM, "rate_hz": NUM})

RESULTS: dict[str, dict[str, Any]] = {
    "simulate": obj({"scans": INT, "points": INT, "seconds": NUM, "files": FILES, "warnings": arr(STR)}),
    "transform": obj({"scans": INT, "points": INT, "out": PATH}),
    "segment": obj({"out": PATH, "input": STR, "points": INT, "stages": arr(STAGE, 1), "planes": arr(PLANE),
                    "clusters": arr(CLUSTER), "hand_eye": PATH_OR_NULL, "scanner": PATH_OR_NULL}),
    "knn": obj({"method": {"enum": ["graph", "kdtree", "thesis"]}, "points": INT, "k": INT, "seconds_build": NUM,
                "seconds_query": NUM, "out": PATH}),
    "reconstruct": obj({"method": STR, "out": PATH, "from": PATH_OR_NULL,
                        "meshes": arr(obj({"file": PATH, "triangles": INT, "vertices": INT}), 1)}),
    "calibrate": obj({"out": PATH, "target": {"enum": ["sphere", "plane"]}, "scans": INT, "points": INT}),
    "live": obj({"source": STR, "scans": INT, "points": INT, "wall_s": NUM, "behind": {"type": ["integer", "null"]},
                 "core_ms_median": NUM_OR_NULL, "core_ms_p99": NUM_OR_NULL, "triangles": INT,
                 "objects": arr(INT), "plane": {"anyOf": [{"type": "null"}, arr(NUM, 4)]}, "files": FILES}),
    "report": obj({"out": PATH, "bytes": INT}),
    "import": obj({"files": FILES, "scans": INT, "rays": INT, "points": INT, "bag_version": {"enum": [1, 2]},
                   "laser_frame": STR, "flange_frame": STR, "base_frame": STR, "scanner": SCANNER,
                   "msgtype": {"enum": ["sensor_msgs/msg/LaserScan", "sensor_msgs/msg/PointCloud2"]},
                   "per_ray_time": BOOL}),
    "pick": obj({"object": INT, "goal": VEC3, "success": BOOL, "report": obj({"success": BOOL, "lifted": BOOL,
                                                                              "held": BOOL, "placed": BOOL}),
                 "files": FILES}),
    "grasps": obj({"out": PATH, "table_z": NUM_OR_NULL, "gripper": STR,
                   "objects": arr(obj({"file": PATH, "grasps": arr(GRASP), "mass": NUM}))}),
    "classify": obj({"results": arr(obj({"file": PATH, "label": STR, "score": NUM, "distance": NUM}))},
                    {"database": PATH, "examples": INT, "labels": arr(STR)}),
    "parts": obj({"mesh": PATH, "parts": INT, "areas_m2": arr(NUM), "nodes": INT, "arcs": INT, "files": FILES}),
    "eval": obj({"truth": STR, "diagonal": NUM, "relative": {"type": "object", "additionalProperties": NUM},
                 "fscore": arr({"type": "object"}, 1), "accuracy": NUM, "completeness": NUM, "chamfer_l1": NUM,
                 "hausdorff": NUM}),
    "demo": obj({"out": PATH, "seconds": {"type": "object", "additionalProperties": NUM}, "gripper": STR,
                 "meshes": arr(obj({"file": PATH, "scene_object": STR})),
                 "objects": arr(obj({"file": PATH, "scene_object": STR, "label": STR, "score": NUM,
                                     "part_areas_m2": arr(NUM), "grasps": INT, "pick": {"type": ["boolean", "null"]},
                                     "pick_error": {"type": ["string", "null"]}}))}),
    "acquire": obj({"scans": INT, "scans_received": INT}),
    "scan": obj({"sweeps": arr(obj({"index": INT, "kind": STR, "scans": INT, "arm_seconds": NUM}), 1), "scans": INT,
                 "points": INT, "arm_seconds": NUM, "seconds": NUM,
                 "coverage": {"anyOf": [{"type": "null"}, {"type": "object", "additionalProperties": NUM}]},
                 "files": FILES}),
    "path export": obj({"robot": {"enum": ["ur", "comau", "kuka"]}, "lines": INT, "out": PATH}),
    "gripper": obj({"state": obj({"position_mm": NUM, "velocity": NUM, "current": NUM, "state": INT})}),
    "export": obj({"path": PATH, "format": {"enum": ["ros2-mcap", "las"]}, "points": {"type": ["integer", "null"]},
                   "topics": {"type": "object", "additionalProperties": obj({"type": STR, "messages": INT})}}),
    "batch": obj({"out": PATH, "engine": {"enum": ["local", "ray"]}, "workers": INT, "seconds": NUM, "tasks": INT,
                  "dashboard": {"type": ["string", "null"]},
                  "logs": arr(obj({"name": STR, "log": PATH, "status": {"enum": ["done", "failed", "interrupted"]},
                                   "error": {"type": ["string", "null"]}, "stages_run": arr(STR),
                                   "stages_skipped": arr(STR),
                                   "seconds": {"type": "object", "additionalProperties": NUM}}))}),
    "robot": obj({"urdf": PATH_OR_NULL, "mjcf": PATH_OR_NULL, "joints": arr(STR, 7), "text": {"type": ["string", "null"]}}),
}


def schema(command: str) -> dict[str, Any]:
    """The JSON Schema of ``lamina COMMAND --json``."""
    body = RESULTS[command]
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": f"lamina {command} --json",
            **body, "required": ["command", *body["required"]],
            "properties": {"command": {"const": command}, **body["properties"]}}
