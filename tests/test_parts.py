"""`lamina parts`: the files it writes (labelled PLY with a part per face, one mesh per
part, the Reeb graph) are consistent with each other and with the mesh; bad input is
refused. (What the parts are worth on noisy scans: docs/parts.md.)"""

import json

import lamina
import numpy as np


def _capsule():
    # one surface of revolution about z, written out here
    prof = [(0.02 * np.cos(a), -0.1 + 0.02 * np.sin(a)) for a in np.linspace(-np.pi / 2, 0, 13)]
    prof += [(0.02, z) for z in np.linspace(-0.1, 0.1, 41)[1:-1]]
    prof += [(0.02 * np.cos(a), 0.1 + 0.02 * np.sin(a)) for a in np.linspace(0, np.pi / 2, 13)]
    n = 48
    v, f = [], []
    ring = []
    for r, z in prof:
        if r < 1e-12:
            ring.append([len(v)])
            v.append([0.0, 0.0, z])
        else:
            ring.append(list(range(len(v), len(v) + n)))
            v += [[r * np.cos(2 * np.pi * k / n), r * np.sin(2 * np.pi * k / n), z] for k in range(n)]
    for a, b in zip(ring[:-1], ring[1:]):
        if len(a) == 1:
            f += [[a[0], b[(k + 1) % n], b[k]] for k in range(n)]
        elif len(b) == 1:
            f += [[a[k], a[(k + 1) % n], b[0]] for k in range(n)]
        else:
            for k in range(n):
                f += [[a[k], a[(k + 1) % n], b[(k + 1) % n]], [a[k], b[(k + 1) % n], b[k]]]
    return np.array(v), np.array(f, dtype=np.uint32)


def _read_labelled(path):
    data = path.read_bytes()
    head, body = data.split(b"end_header\n", 1)
    nv = int(head.split(b"element vertex ")[1].split()[0])
    nf = int(head.split(b"element face ")[1].split()[0])
    v = np.frombuffer(body[: 24 * nv], dtype="<f8").reshape(nv, 3)
    rec = np.frombuffer(body[24 * nv:], dtype=[("n", "u1"), ("i", "<u4", (3,)), ("part", "<u4")], count=nf)
    return v, rec["i"], rec["part"]


def test_parts_cli_files_agree(cli, tmp_path):
    v, f = _capsule()
    lamina.write_mesh(str(tmp_path / "c.ply"), v, f)
    p = cli("parts", str(tmp_path / "c.ply"), "--out", str(tmp_path / "out"))
    assert p.returncode == 0, p.stderr
    lv, lf, part = _read_labelled(tmp_path / "out" / "labelled.ply")
    assert np.allclose(lv, v) and np.array_equal(lf, f)
    g = json.loads((tmp_path / "out" / "reeb.json").read_text())
    k = len(g["parts"])
    assert 1 <= k <= 3 and set(np.unique(part)) == set(range(k))
    for q in g["parts"]:
        pv, pf = lamina.read_mesh(str(tmp_path / "out" / q["file"]))
        assert len(pf) == q["faces"] == int((part == q["id"]).sum())
    assert all(0.0 <= n["mu"][0] <= n["mu"][1] <= 1.0 for n in g["nodes"])
    assert all(0 <= a["from"] < len(g["nodes"]) and 0 <= a["to"] < len(g["nodes"]) for a in g["arcs"])
    # bad input: one line, nothing written
    (tmp_path / "bad.ply").write_text("not a mesh")
    p = cli("parts", str(tmp_path / "bad.ply"), "--out", str(tmp_path / "bad"))
    assert p.returncode == 1 and len(p.stderr.strip().splitlines()) == 1 and not (tmp_path / "bad").exists()
    # grasps per part from the labelled mesh
    p = cli("grasps", str(tmp_path / "out" / "labelled.ply"), "--out", str(tmp_path / "g.json"))
    assert p.returncode == 0, p.stderr
    gr = json.loads((tmp_path / "g.json").read_text())["objects"][0]["grasps"]
    assert gr and {x["part"] for x in gr} <= set(range(k))
    from lamina.parts import read_labelled_ply

    rv, rf, rp = read_labelled_ply(tmp_path / "out" / "labelled.ply")
    assert np.array_equal(rp, part) and np.array_equal(rf, f)
    (tmp_path / "trunc.ply").write_bytes((tmp_path / "out" / "labelled.ply").read_bytes()[:-7])
    try:
        read_labelled_ply(tmp_path / "trunc.ply")
        raise AssertionError("a truncated file was read")
    except ValueError as e:
        assert "truncated" in str(e)
