"""Every command that reads a file, given a missing, empty, truncated or wrong-type one:
a non-zero exit, one clear line on stderr naming the file (no traceback, no "internal
error"), and nothing written where the output would go."""

import os

import lamina
import numpy as np
import pytest
from lamina import _lamina


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    """Valid inputs to truncate: a log, a cloud, a mesh (tiny: a few scans of the T)."""
    d = tmp_path_factory.mktemp("good")
    res = lamina.simulate(lamina.load_scene("builtin:t"), seed=0, spacing=0.01)
    res.log.write(d / "log.carmen")
    res.cloud.write(d / "cloud.ply")
    res.cloud.write(d / "cloud.pcd")
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], np.uint32)
    _lamina.write_mesh(str(d / "mesh.ply"), v, f)
    _lamina.write_mesh(str(d / "mesh.obj"), v, f)
    return d


# command line with IN for the input and OUT for the output (a file or a directory)
COMMANDS = {
    "transform": (["transform", "IN", "--out", "OUT/c.ply"], "log.carmen"),
    "segment": (["segment", "IN", "--out", "OUT/seg"], "cloud.ply"),
    "knn": (["knn", "IN", "--out", "OUT/nn.npz"], "cloud.pcd"),
    "reconstruct": (["reconstruct", "IN", "--out", "OUT/m.ply"], "log.carmen"),
    "eval": (["eval", "IN", "--truth", "IN"], "mesh.ply"),  # prints, writes nothing
    "calibrate": (["calibrate", "IN", "--target", "sphere:0.075", "--out", "OUT/he.toml"], "log.carmen"),
    "grasps": (["grasps", "IN", "--out", "OUT/g.json"], "mesh.obj"),
    "parts": (["parts", "IN", "--out", "OUT/parts"], "mesh.ply"),
    "live": (["live", "IN", "--rate", "max", "--out", "OUT/live"], "log.carmen"),
    "import": (["import", "IN", "--scan-topic", "/scan", "--base-frame", "b", "--out", "OUT/s.carmen"], "run.bag"),
}


def _bad(kind: str, good_file, d) -> str:
    name = os.path.basename(good_file)
    p = d / f"bad_{kind}_{name}"
    if kind == "missing":
        return str(p)
    if kind == "empty":
        p.write_bytes(b"")
    elif kind == "truncated":
        data = good_file.read_bytes() if good_file.exists() else b"#ROSBAG V2.0\n"
        p.write_bytes(data[: max(1, len(data) // 3)])
    elif kind == "wrong_type":
        p.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 4)
    return str(p)


@pytest.mark.parametrize("kind", ["missing", "empty", "truncated", "wrong_type"])
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_bad_input_one_line_nothing_written(command, kind, good, tmp_path, cli):
    args, src = COMMANDS[command]
    bad = _bad(kind, good / src, tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    argv = [a.replace("IN", bad).replace("OUT", str(out)) for a in args]
    r = cli(*argv, timeout=120)
    assert r.returncode != 0, (command, kind, r.stdout)
    lines = [x for x in r.stderr.strip().splitlines() if x.strip()]
    assert len(lines) == 1, (command, kind, r.stderr)
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr, (command, kind, r.stderr)
    assert os.path.basename(bad) in r.stderr or "no such file" in r.stderr, (command, kind, r.stderr)
    assert not any(out.iterdir()), (command, kind, list(out.iterdir()))
