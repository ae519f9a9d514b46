"""Classification: a small database of the built-in objects (2 noisy scans each) and one
scan of each at a pose not in it; the database round-trips through JSON; bad files are
refused. (The full confusion matrix — 8 held-aside poses per object — is bench/bench_classify.py.)"""

import json

import lamina
import pytest
from conftest import json_result
from lamina.classify import BUILTIN_CLASSES, Database, classify, distance, scan_builtin


@pytest.fixture(scope="module")
def small_db(tmp_path_factory):
    d = tmp_path_factory.mktemp("cls")
    db = Database()
    for name in BUILTIN_CLASSES:
        for yaw, seed, passes in ((0, 1, 1), (180, 3, 2)):
            v, f = scan_builtin(name, yaw, seed, passes, d)
            db.add(name, v, f, f"{name} {yaw}")
    return d, db


def test_held_aside_scans_are_recognised(small_db):
    d, db = small_db
    right = 0
    for name in BUILTIN_CLASSES:
        v, f = scan_builtin(name, 100, 21, 1, d)
        r = classify(v, f, db)
        assert 0.0 <= r["score"] <= 1.0 and r["nearest"][0][0] == r["label"]
        right += r["label"] == name
    assert right >= 4, right  # the benchmark: 39 of 40 on 8 poses per object


def test_descriptor_distance_properties(small_db):
    _, db = small_db
    a, b = db.examples[0]["descriptor"], db.examples[3]["descriptor"]
    assert distance(a, a) == 0.0 and distance(a, b) == pytest.approx(distance(b, a)) and distance(a, b) > 0
    assert sum(a["mu"]) == pytest.approx(1.0) and sum(a["d2"]) == pytest.approx(1.0)


def test_database_files_and_cli(small_db, cli, tmp_path):
    d, db = small_db
    path = tmp_path / "db.json"
    db.save(path)
    back = Database.load(path)
    assert back.labels() == sorted(BUILTIN_CLASSES) and len(back.examples) == 10
    v, f = scan_builtin("jug", 60, 31, 1, d)
    lamina.write_mesh(str(tmp_path / "jug.ply"), v, f)
    p = cli("classify", str(tmp_path / "jug.ply"), "--db", str(path), "--json")
    r = json_result(p, "classify")["results"]
    assert r[0]["file"] == "jug.ply" and r[0]["label"] == "jug"
    (tmp_path / "bad.json").write_text('{"format": 1, "descriptor_version": 1, "examples": [{"label": "x"}]}')
    p = cli("classify", str(tmp_path / "jug.ply"), "--db", str(tmp_path / "bad.json"))
    assert p.returncode == 1 and "not a lamina class database" in p.stderr
    # a database of other descriptors (or of the versions before they were recorded): refused,
    # with the command that rebuilds it
    saved = json.loads(path.read_text())
    assert (saved["format"], saved["descriptor_version"], saved["lamina"]) == (1, 1, lamina.__version__)
    for name, patch in (("old.json", {"examples": saved["examples"]}), ("other.json", {**saved, "descriptor_version": 2})):
        (tmp_path / name).write_text(json.dumps(patch))
        p = cli("classify", str(tmp_path / "jug.ply"), "--db", str(tmp_path / name))
        assert p.returncode == 1 and f"lamina classify --db {tmp_path / name} --build-db" in p.stderr, p.stderr
        assert len(p.stderr.strip().splitlines()) == 1
    p = cli("classify", str(tmp_path / "jug.ply"), "--db", str(tmp_path / "none.json"))
    assert p.returncode == 1 and "no such file" in p.stderr


def test_graph_distance_by_hand():
    from lamina.classify import graph_distance

    one = [[1.0, 1.0]]
    halves = [[0.5, 0.5], [0.5, 0.5]]
    assert graph_distance(one, one) == pytest.approx(0.0)
    # one pair: ½ min(1, ½) + ½ min(1, ½) = ½
    assert graph_distance(one, halves) == pytest.approx(0.5)
    # greedy, most similar first: (0.6, 0.2)↔(0.6, 0.3) scores 0.4, (0.4, 0.8)↔(0.4, 0.7) 0.55
    assert graph_distance([[0.6, 0.2], [0.4, 0.8]], [[0.4, 0.7], [0.6, 0.3]]) == pytest.approx(0.05)
    assert graph_distance([], one) == 1.0


def test_clutter_layouts_keep_their_promises(tmp_path):
    # the scene as loaded (the simulator's own placement): every object in the swept x
    # range and on the table, footprints ≥ 6 cm apart, the first two 5 mm from an edge
    from lamina.classify import SWEPT_X, TABLE_CENTRE, TABLE_HALF, clutter_layout, clutter_scene

    for seed in (201, 301, 7):
        lay = clutter_layout(seed)
        objs = lamina.load_scene(str(clutter_scene(seed, tmp_path))).objects()
        assert [n for n, *_ in objs] == [n for n, *_ in lay] and sorted(n for n, *_ in lay) == sorted(BUILTIN_CLASSES)
        boxes = [(v[:, :2].min(0), v[:, :2].max(0)) for _, v, _ in objs]
        y0, y1 = TABLE_CENTRE[1] - TABLE_HALF[1], TABLE_CENTRE[1] + TABLE_HALF[1]
        for lo, hi in boxes:
            assert lo[0] >= TABLE_CENTRE[0] - SWEPT_X - 1e-4 and hi[0] <= TABLE_CENTRE[0] + SWEPT_X + 1e-4
            assert lo[1] >= y0 and hi[1] <= y1
        for i in range(len(boxes)):
            for j in range(i):
                (a0, a1), (b0, b1) = boxes[i], boxes[j]
                gap = max(b0[0] - a1[0], a0[0] - b1[0], b0[1] - a1[1], a0[1] - b1[1])
                assert gap >= 0.06 - 1e-4, (seed, i, j, gap)
        for lo, hi in boxes[:2]:
            assert min(lo[1] - y0, y1 - hi[1]) == pytest.approx(0.005, abs=1e-4)
