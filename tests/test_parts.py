"""`lamina parts`: the files it writes (labelled PLY with a part per face, one mesh per
part, the Reeb graph) are consistent with each other and with the mesh; bad input is
refused. (What the parts are worth on noisy scans: docs/parts.md.)"""

import json

import lamina
import numpy as np
import pytest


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


def _snowman(scale=0.6):
    """Two bulbs on z (radius 5 and 3 cm, a neck of 1 cm at z = 10 cm) times ``scale``."""
    z = np.linspace(0, 0.16, 121)[1:-1]
    r = np.where(z <= 0.1, np.maximum(0.05 * np.sin(np.pi * z / 0.1), 0.01),
                 np.maximum(0.03 * np.sin(np.pi * (z - 0.1) / 0.06), 0.01))
    n = 48
    v = [[0.0, 0.0, 0.0]] + [[ri * np.cos(2 * np.pi * k / n), ri * np.sin(2 * np.pi * k / n), zi]
                             for ri, zi in zip(r, z) for k in range(n)] + [[0.0, 0.0, 0.16]]
    rows = len(z)
    f = [[0, 1 + (k + 1) % n, 1 + k] for k in range(n)]
    for i in range(rows - 1):
        a, b = 1 + i * n, 1 + (i + 1) * n
        for k in range(n):
            f += [[a + k, a + (k + 1) % n, b + (k + 1) % n], [a + k, b + (k + 1) % n, b + k]]
    top, last = len(v) - 1, 1 + (rows - 1) * n
    f += [[last + k, last + (k + 1) % n, top] for k in range(n)]
    return scale * np.array(v), np.array(f, dtype=np.uint32)


def _areas(v, f, part, k):
    a = 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)
    return [float(a[part == q].sum()) for q in range(k)]


def test_parts_in_the_chain(cli, tmp_path):
    v, f = _snowman()
    lamina.write_mesh(str(tmp_path / "s.ply"), v, f)
    p = cli("parts", str(tmp_path / "s.ply"), "--out", str(tmp_path / "out"))
    assert p.returncode == 0, p.stderr
    assert "2 parts (" in p.stdout
    _, _, part = _read_labelled(tmp_path / "out" / "labelled.ply")
    g = json.loads((tmp_path / "out" / "reeb.json").read_text())
    truth = _areas(v, f, part, 2)
    assert [q["area"] for q in g["parts"]] == pytest.approx(truth, rel=1e-9)
    assert truth[0] > 0.05 * sum(truth) and truth[1] > 0.05 * sum(truth)
    # `lamina grasps` on the parts folder: grasps per part (every label one of the parts)
    p = cli("grasps", str(tmp_path / "out"), "--out", str(tmp_path / "g.json"), "--per-part", "4")
    assert p.returncode == 0, p.stderr
    o, = json.loads((tmp_path / "g.json").read_text())["objects"]
    assert o["file"] == "labelled.ply" and o["grasps"] and {x["part"] for x in o["grasps"]} <= {0, 1}
    assert max(sum(x["part"] == q for x in o["grasps"]) for q in (0, 1)) <= 4
    # a run folder: closed/object_00.ply with parts/object_00/ beside it → per part; the
    # same closing without parts → one part; parts of another mesh → a clear error
    from lamina.parts import segment_parts, write_parts

    run = tmp_path / "run"
    (run / "closed").mkdir(parents=True)
    lamina.write_mesh(str(run / "closed" / "object_00.ply"), v, f)
    p = cli("grasps", str(run / "closed"), "--out", str(tmp_path / "g0.json"), "--per-part", "4")
    assert p.returncode == 0, p.stderr
    single = json.loads((tmp_path / "g0.json").read_text())["objects"][0]["grasps"]
    assert {x["part"] for x in single} == {0} and len(single) <= 4
    write_parts(v, f, segment_parts(v, f), run / "parts" / "object_00")
    p = cli("grasps", str(run / "closed"), "--out", str(tmp_path / "g1.json"), "--per-part", "4")
    assert p.returncode == 0, p.stderr
    per = json.loads((tmp_path / "g1.json").read_text())["objects"][0]["grasps"]
    assert per == o["grasps"]
    v2, f2 = _capsule()
    write_parts(v2, f2, segment_parts(v2, f2), run / "parts" / "object_00")
    p = cli("grasps", str(run / "closed"), "--out", str(tmp_path / "g2.json"))
    assert p.returncode == 1 and "run `lamina parts` on it again" in p.stderr and not (tmp_path / "g2.json").exists()
    write_parts(v, f, segment_parts(v, f), run / "parts" / "object_00")
    # the report shows each closing's parts, coloured, with their areas
    p = cli("report", str(run), "--out", str(tmp_path / "r.html"), timeout=200)
    assert p.returncode == 0, p.stderr
    page = (tmp_path / "r.html").read_text()
    assert "<h2>Parts</h2>" in page and "object_00.ply: 2 parts" in page
    assert f"0: {1e4 * truth[0]:.1f} cm²" in page


def test_geodesic_distances_from_python():
    # a 20 × 20 flat grid, 1 m: from a corner the geodesic is the straight line (refined
    # within 1 %; the march alone never shorter than the refinement); bad sources are
    # lamina's errors
    from lamina.parts import geodesic_distances

    k = 20
    xs = np.linspace(0.0, 1.0, k + 1)
    v = np.array([[x, y, 0.0] for y in xs for x in xs])
    f = []
    for j in range(k):
        for i in range(k):
            a, b, c, d = j * (k + 1) + i, j * (k + 1) + i + 1, (j + 1) * (k + 1) + i + 1, (j + 1) * (k + 1) + i
            f += [[a, b, c], [a, c, d]] if (i + j) % 2 else [[a, b, d], [b, c, d]]
    f = np.array(f, dtype=np.uint32)
    refined = geodesic_distances(v, f, 0)
    march = geodesic_distances(v, f, 0, refine=False)
    truth = np.linalg.norm(v - v[0], axis=1)
    far = truth > 0.1
    assert np.all(np.abs(refined[far] - truth[far]) <= 0.01 * truth[far])
    assert np.all(march >= refined - 1e-12) and refined[0] == 0.0
    for bad in (-1, len(v)):
        with pytest.raises(ValueError):
            geodesic_distances(v, f, bad)
