"""CLI manners (issue 18, item 2): ``--json`` on every result command — one JSON object on
stdout, nothing else, valid against the schema ``lamina schema COMMAND`` prints and
docs/cli.md documents, and holding what the command wrote — plus ``-q``, the exit
statuses of docs/cli.md, ``python -m lamina`` and ``lamina --version``.

The commands that need a rig, a long run or physics have their ``--json`` checked where
they are tested: calibrate (test_calibration), classify (test_classify), demo
(test_pipeline: the same dict from a run), scan (test_active), pick (test_pick),
acquire and gripper (test_rig)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import lamina
import numpy as np
import pytest
from conftest import json_result
from lamina.cli.schemas import RESULTS


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    """A run folder: the jug simulated, segmented, meshed and closed."""
    from conftest import run_cli

    d = tmp_path_factory.mktemp("run")
    for args in (["simulate", "--scene", "builtin:jug", "--out", str(d)],
                 ["segment", str(d / "scan.carmen"), "--out", str(d / "segment")],
                 ["reconstruct", str(d / "segment"), "--out", str(d / "meshes")],
                 ["reconstruct", str(d / "segment"), "--method", "watertight", "--out", str(d / "closed")]):
        r = run_cli(*args)
        assert r.returncode == 0, r.stderr
    return d


def test_every_result_command_has_json_and_a_schema(cli) -> None:
    from lamina.cli import app

    names = {(c.name or c.callback.__name__) for c in app.registered_commands}
    # every command but the servers (emulate) and `schema` itself, and the sub-app's `path export`
    assert set(RESULTS) == (names - {"emulate", "schema"}) | {"path export"}
    for name in names - {"emulate", "schema"}:
        r = cli(name, "--help")
        assert "--json" in r.stdout, name
    r = cli("schema")
    assert r.stdout.splitlines() == list(RESULTS)
    r = cli("schema", "knn")
    s = json.loads(r.stdout)
    assert s["properties"]["command"] == {"const": "knn"} and "seconds_query" in s["required"]
    r = cli("schema", "nonsense")
    assert r.returncode == 1 and "no --json result for 'nonsense'" in r.stderr


def test_json_of_the_chain(run: Path, cli, tmp_path: Path) -> None:
    d = json_result(cli("simulate", "--scene", "builtin:jug", "--out", str(tmp_path / "sim"), "--json"), "simulate")
    log = lamina.ScanLog.read(tmp_path / "sim" / "scan.carmen")
    assert d["scans"] == len(log) and d["points"] == len(lamina.Cloud.read(tmp_path / "sim" / "cloud.ply"))
    assert Path(d["files"]["cloud.ply"]).exists() if "cloud.ply" in d["files"] else all(Path(p).exists() for p in d["files"].values())

    d = json_result(cli("transform", str(run / "scan.carmen"), "--out", str(tmp_path / "t.ply"), "--json"), "transform")
    assert d["points"] == len(lamina.Cloud.read(tmp_path / "t.ply")) and d["out"] == str(tmp_path / "t.ply")

    d = json_result(cli("segment", str(run / "scan.carmen"), "--out", str(tmp_path / "seg"), "--json"), "segment")
    summary = json.loads((tmp_path / "seg" / "summary.json").read_text())
    assert d["clusters"] == summary["clusters"] and d["planes"] == summary["planes"]

    d = json_result(cli("knn", str(run / "scan.carmen"), "--k", "4", "--out", str(tmp_path / "nn.npz"), "--json"), "knn")
    with np.load(tmp_path / "nn.npz") as z:
        assert z["indices"].shape == (d["points"], 4) and d["k"] == 4

    d = json_result(cli("reconstruct", str(run / "segment"), "--out", str(tmp_path / "m"), "--json"), "reconstruct")
    assert [m["file"] for m in d["meshes"]] == sorted(p.name for p in (tmp_path / "m").glob("object_*.ply"))
    assert d["from"] == str(run / "scan.carmen")  # found from the segmentation's summary
    v, f = lamina.read_mesh(str(tmp_path / "m" / d["meshes"][0]["file"]))
    assert (d["meshes"][0]["vertices"], d["meshes"][0]["triangles"]) == (len(v), len(f))

    d = json_result(cli("eval", str(run / "closed" / "object_00.ply"), "--truth", str(run / "ground_truth.ply"),
                        "--samples", "3000", "--json"), "eval")
    assert 0 <= d["accuracy"] < 0.01

    d = json_result(cli("grasps", str(run / "closed" / "object_01.ply"), "--table-z", "0", "--per-part", "2",
                        "--out", str(tmp_path / "g.json"), "--json", timeout=300), "grasps")
    assert {k: v for k, v in d.items() if k not in ("command", "out")} == json.loads((tmp_path / "g.json").read_text())

    d = json_result(cli("parts", str(run / "closed" / "object_01.ply"), "--out", str(tmp_path / "parts"), "--json",
                        timeout=300), "parts")
    assert d["parts"] == len(d["areas_m2"]) == len(list((tmp_path / "parts").glob("part_*.ply")))

    d = json_result(cli("report", str(run), "--out", str(tmp_path / "r.html"), "--json", timeout=300), "report")
    assert d["bytes"] == (tmp_path / "r.html").stat().st_size

    d = json_result(cli("live", str(run / "scan.carmen"), "--rate", "max", "--max-scans", "80", "--json"), "live")
    assert d["scans"] == 80 and d["behind"] is None

    d = json_result(cli("export", str(run), "--out", str(tmp_path / "bag"), "--json"), "export")
    assert d["topics"]["/tf"]["messages"] == len(lamina.ScanLog.read(run / "scan.carmen"))
    d = json_result(cli("robot", "--json"), "robot")
    assert d["text"].startswith("<?xml") and d["urdf"] is None

    d = json_result(cli("path", "export", str(run / "sweep.path"), "--robot", "ur", "--out", str(tmp_path / "s.script"),
                        "--json"), "path export")
    assert d["lines"] == (tmp_path / "s.script").read_text().count("\n")


def test_json_of_a_bag_import(tmp_path: Path, cli) -> None:
    pytest.importorskip("rosbags", reason="rosbags is in the ros extra")
    from test_bag import N, write_bag

    write_bag(tmp_path / "b", 2, cloud=True)
    d = json_result(cli("import", str(tmp_path / "b"), "--scan-topic", "/scan", "--base-frame", "base_link",
                        "--out", str(tmp_path / "o" / "scan.carmen"), "--json"), "import")
    assert (d["rays"], d["msgtype"], d["per_ray_time"]) == (N, "sensor_msgs/msg/PointCloud2", True)


def test_quiet_exit_statuses_and_entry_points(run: Path, cli, tmp_path: Path) -> None:
    r = cli("-q", "transform", str(run / "scan.carmen"), "--out", str(tmp_path / "t.ply"))
    assert (r.returncode, r.stdout, r.stderr) == (0, "", "") and (tmp_path / "t.ply").exists()
    r = cli("transform", str(run / "scan.carmen"), "--out", str(tmp_path / "t2.ply"))
    assert r.returncode == 0 and "points" in r.stdout
    # 1: bad input, one line; 2: usage; 3: ran but failed is pick's (test_pick)
    r = cli("transform", str(tmp_path / "missing.carmen"), "--out", str(tmp_path / "x.ply"))
    assert r.returncode == 1 and r.stderr.count("\n") == 1 and "missing.carmen: no such file" in r.stderr
    r = cli("transform", "--no-such-option")
    assert r.returncode == 2
    env = {**os.environ, "COLUMNS": "400"}
    r = subprocess.run([sys.executable, "-m", "lamina", "--help"], capture_output=True, text=True, timeout=60, env=env)
    assert r.returncode == 0 and "Exit status" in r.stdout and "export" in r.stdout
    r = subprocess.run([sys.executable, "-m", "lamina", "--version"], capture_output=True, text=True, timeout=60)
    assert r.stdout.strip() == f"lamina {lamina.__version__}"
