"""`--rerun` without a display: the recording is saved to an .rrd file, read back here
by the same rerun-sdk (its local server and catalog, as the SDK's docs read a recording) — the frames, the flange path, the scan profile, the
cloud growing chunk by chunk on the scan timeline (every point logged once), the table,
the objects, the meshes, the parts and the grasps."""

import os

import pytest

rr = pytest.importorskip("rerun")
import lamina  # noqa: E402
from conftest import box_mesh  # noqa: E402
from lamina import _lamina  # noqa: E402


class _Recording:
    """An .rrd read back: its entities, and the points logged under a prefix on the scan
    timeline."""

    def __init__(self, path):
        with rr.server.Server(datasets={"rec": [str(path)]}) as server:
            ds = server.client().get_dataset("rec")
            self.entities = {c.entity_path for c in ds.schema().component_columns()}
            self.table = ds.reader(index="scan").to_arrow_table() if self._has_scan(ds) else None

    @staticmethod
    def _has_scan(ds) -> bool:
        return any(c.name == "scan" for c in ds.schema().index_columns())

    def points(self, prefix: str) -> int:
        t = self.table
        return sum(sum(len(x) for x in t.column(c).to_pylist() if x is not None)
                   for c in t.column_names if c.startswith(prefix) and c.endswith(":Points3D:positions"))


def _entities(path):
    rec = _Recording(path)
    return rec, rec.entities


def _cli_no_display(cli, *args, timeout=200):
    env = dict(os.environ)
    env.pop("DISPLAY", None)
    env.pop("WAYLAND_DISPLAY", None)
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "lamina.cli", *args], capture_output=True, text=True, timeout=timeout,
                          env=env)


@pytest.mark.timeout(300)
def test_rerun_recordings(tmp_path, cli):
    d = tmp_path / "run"
    r = _cli_no_display(cli, "simulate", "--scene", "builtin:jug", "--out", str(d), "--rerun")
    assert r.returncode == 0, r.stderr
    assert "Rerun recording saved" in r.stdout
    rec, ents = _entities(d / "lamina.rrd")
    for e in ("/world/base", "/world/flange", "/world/flange/laser", "/world/flange/laser/profile", "/world/path",
              "/world/cloud/0000", "/world/truth/00"):
        assert e in ents, (e, sorted(ents)[:20])
    log = lamina.ScanLog.read(d / "scan.carmen")
    chunks = sorted(e for e in ents if e.startswith("/world/cloud/"))
    assert len(chunks) == -(-len(log) // 64)
    # every point of the cloud logged once, on the scan timeline
    assert rec.points("/world/cloud/") == len(lamina.Cloud.read(d / "cloud.ply"))
    # segment, reconstruct, live
    r = _cli_no_display(cli, "segment", str(d / "cloud.ply"), "--out", str(d / "seg"), "--rerun")
    assert r.returncode == 0, r.stderr
    _, ents = _entities(d / "seg" / "lamina.rrd")
    assert {"/world/filtered", "/world/table", "/world/objects/00"} <= ents
    r = _cli_no_display(cli, "reconstruct", str(d / "seg"), "--from", str(d / "scan.carmen"), "--out", str(d / "m"),
                        "--rerun")
    assert r.returncode == 0, r.stderr
    _, ents = _entities(d / "m" / "lamina.rrd")
    assert "/world/meshes/00" in ents
    r = _cli_no_display(cli, "live", str(d / "scan.carmen"), "--rate", "max", "--out", str(d / "live"), "--rerun")
    assert r.returncode == 0, r.stderr
    rec, ents = _entities(d / "live" / "lamina.rrd")
    assert {"/world/mesh/00", "/world/cloud/0000", "/world/objects/00"} <= ents
    # streamed while it ran: each point once, in chunks along the scan timeline
    import json

    n_live = json.loads((d / "live" / "summary.json").read_text())["points"]
    n = rec.points("/world/cloud/")
    assert n == n_live and len([e for e in ents if e.startswith("/world/cloud/")]) > 1


def test_rerun_parts_and_grasps(tmp_path, cli):
    v, f = box_mesh((-0.02, 0.87, 0.0), (0.02, 0.93, 0.08))
    _lamina.write_mesh(str(tmp_path / "box.ply"), v, f)
    r = _cli_no_display(cli, "grasps", str(tmp_path / "box.ply"), "--table-z", "0", "--out", str(tmp_path / "g.json"),
                        "--rerun-file", str(tmp_path / "g.rrd"))
    assert r.returncode == 0, r.stderr
    _, ents = _entities(tmp_path / "g.rrd")
    assert "/world/grasps/00/gripper" in ents
    m = lamina.simulate(lamina.load_scene("builtin:t"), seed=0)
    from lamina.reconstruct import watertight

    w = watertight(m.cloud, floor=0.0)
    _lamina.write_mesh(str(tmp_path / "t.ply"), w.vertices, w.faces)
    r = _cli_no_display(cli, "parts", str(tmp_path / "t.ply"), "--out", str(tmp_path / "p"), "--rerun")
    assert r.returncode == 0, r.stderr
    _, ents = _entities(tmp_path / "p" / "lamina.rrd")
    assert "/world/parts" in ents
