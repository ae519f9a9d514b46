"""The run folder (lamina.workspace) and the chain in one call (lamina.pipeline): the
chain run in memory gives what the stages give from each other's files."""

from __future__ import annotations

import json

import lamina
import numpy as np
import pytest
from lamina import pipeline
from lamina.classify import Database
from lamina.grasping import grasps_for_dir
from lamina.reconstruct import reconstruct_dir
from lamina.workspace import Workspace, object_file_name, object_files


def test_object_files_by_number_from_the_name_only(tmp_path):
    for n in ("object_02.ply", "object_10.ply", "object_100.ply", "object_7.ply", "object_ab.ply",
              "object_03.ply.bak", "xobject_04.ply", "object_05.pcd"):
        (tmp_path / n).write_text("")
    got = [(o.number, o.name) for o in object_files(tmp_path)]
    assert got == [(2, "object_02.ply"), (7, "object_7.ply"), (10, "object_10.ply"), (100, "object_100.ply")]
    assert object_file_name(3) == "object_03.ply" and object_file_name(123) == "object_123.ply"
    (tmp_path / "object_002.ply").write_text("")
    with pytest.raises(lamina.InvalidInputError, match="both object 2"):
        object_files(tmp_path)


def test_workspace_finds_meshes_and_the_table(tmp_path):
    ws = Workspace(tmp_path)
    with pytest.raises(FileNotFoundError, match="no closed/object_NN.ply"):
        ws.scene_meshes()
    (tmp_path / "object_01.ply").write_text("")
    assert [o.number for o in ws.scene_meshes()] == [1]
    ws.closed.mkdir()
    (ws.closed / "object_04.ply").write_text("")
    assert [o.path for o in ws.scene_meshes()] == [ws.closed / "object_04.ply"]   # closed/ first
    assert ws.table_z() is None
    # a level plane 2 z − 0.1 = 0 (normalised: z = 0.05); a steep one is no table
    (tmp_path / "summary.json").write_text(json.dumps({"planes": [{"coefficients": [0.0, 0.0, 1.0, -0.05]}]}))
    assert ws.table_z() == pytest.approx(0.05)
    ws.segment.mkdir()
    (ws.segment / "summary.json").write_text(json.dumps({"planes": [{"coefficients": [0.6, 0.0, 0.8, -0.4]}]}))
    assert ws.table_z() is None                    # segment/'s summary is read first
    assert ws.pick_dir(3) == tmp_path / "pick" / "object_03"


def test_run_is_the_stages_from_their_files(tmp_path):
    db = Database()
    for name in ("jug", "t"):
        (_, v, f), = lamina.load_scene(f"builtin:{name}").objects()
        db.add(name, v, f, name)
    seen = []
    r = pipeline.run(tmp_path / "run", "builtin:jug", pick=False, samples=5000, database=db,
                     on_stage=lambda stage, run: seen.append(stage))
    ws = r.workspace
    n = len(r.segmentation.clusters)
    assert seen == ["acquired", "segmented", "meshed"] + ["object"] * n + ["done"] and n >= 1
    # what `lamina demo --json` prints of a run, against its schema
    import jsonschema
    from lamina.cli._common import _plain
    from lamina.cli.demo import demo_result
    from lamina.cli.schemas import schema

    d = json.loads(json.dumps({"command": "demo", **_plain(demo_result(r))}, allow_nan=False))
    jsonschema.validate(d, schema("demo"))
    assert [o["file"] for o in d["objects"]] == [o.file for o in r.objects] and d["out"] == str(ws.root)
    for p in (ws.log, ws.cloud_ply, ws.cloud_obj, ws.path, ws.ground_truth, ws.grasps, ws.classes):
        assert p.is_file(), p
    assert len(ws.truth_files()) == 1
    for folder in (ws.segment, ws.meshes, ws.closed):
        assert [o.number for o in object_files(folder)] == list(range(n)), folder
    assert not ws.pick.exists()
    # the meshes again, from the files the segmentation wrote and the log: the same
    raw = lamina.ScanLog.read(ws.log).to_cloud()
    again = reconstruct_dir(ws.segment, tmp_path / "again", raw)
    assert list(again) == [m.file for m in r.meshes]
    for m, a in zip(r.meshes, again.values()):
        assert np.array_equal(m.mesh.vertices, a.vertices) and np.array_equal(m.mesh.faces, a.faces)
        assert m.scene_object == "jug" and m.evaluation["accuracy"] < 0.003
    # the grasps again, from the closed meshes on disk: the same file
    g = grasps_for_dir(ws.closed, table_z=0.0, per_part=5)
    assert json.loads(json.dumps(g)) == json.loads(ws.grasps.read_text())
    # the table: the segmentation's plane, as the summary on disk gives it, at z = 0 (the scene's)
    a, b, c, d = r.segmentation.planes[0].coefficients
    assert r.segmentation.table_z == pytest.approx(-d / c) and ws.table_z() == pytest.approx(-d / c)
    assert abs(r.segmentation.table_z) < 0.003
    for o in r.objects:
        assert o.label in ("jug", "t") and 0 <= o.score <= 1 and o.parts >= 1 and o.grasps["grasps"]
        assert o.pick is None and o.pick_error is None
        # its parts on disk: the labels its grasps were planned with, the areas it reports
        from lamina.parts import read_labelled_ply

        lv, lf, lab = read_labelled_ply(ws.parts_dir(o.number) / "labelled.ply")
        v, f = o.closed.vertices, o.closed.faces
        assert np.array_equal(lf, f) and np.array_equal(lv, v)
        a = 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)
        assert o.part_areas == pytest.approx([a[lab == k].sum() for k in range(o.parts)], rel=1e-9)
        assert {g["part"] for g in o.grasps["grasps"]} <= set(range(o.parts))
    assert r.objects[0].label == "jug"             # the body, the largest cluster
