"""Classification: a small database of the built-in objects (2 noisy scans each) and one
scan of each at a pose not in it; the database round-trips through JSON; bad files are
refused. (The full confusion matrix — 8 held-aside poses per object — is bench/bench_classify.py.)"""

import json

import lamina
import pytest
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
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert r[0]["file"] == "jug.ply" and r[0]["label"] == "jug"
    (tmp_path / "bad.json").write_text('{"examples": [{"label": "x"}]}')
    p = cli("classify", str(tmp_path / "jug.ply"), "--db", str(tmp_path / "bad.json"))
    assert p.returncode == 1 and "not a lamina class database" in p.stderr
    p = cli("classify", str(tmp_path / "jug.ply"), "--db", str(tmp_path / "none.json"))
    assert p.returncode == 1 and "no such file" in p.stderr
