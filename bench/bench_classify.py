"""Object classification (issues 7 and 16): the database of the built-in objects (each
scanned alone at 4 poses: yaw 0/90/180/270°, 1 or 2 passes, its own noise seed; and
among the others on two cluttered tables, `classify.TRAIN_CLUTTER`) against scans not
used to build it — 8 new poses per object alone (yaw 45…315°, new seeds, 1 or 2
passes), the five objects of the tabletop scene (segmented among the others, one pass,
three noise seeds), and four held-aside cluttered tables (`classify.clutter_layout`
seeds 301–304: two objects against the table's edge, the rest packed 6 cm apart, so
that neighbours hide parts of each other). Confusion matrices and accuracy with the
database of objects alone and with the one of objects alone and in clutter, and
ablations of the descriptor (without its size part, without μ, without D2, without the
parts graph).
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import lamina  # noqa: E402
from common import machine  # noqa: E402
from lamina import classify as C  # noqa: E402

TEST_CLUTTER = (301, 302, 303, 304)
TEST_POSES = [(45, 11, 1), (135, 12, 2), (225, 13, 1), (315, 14, 2), (20, 15, 2), (110, 16, 1), (200, 17, 2),
              (290, 18, 1)]


def ablated(x: dict, drop: str) -> dict:
    y = dict(x)
    if drop == "size":
        y["size"] = [1.0] * 5
    elif drop in ("mu", "d2"):
        y[drop] = [0.0] * len(x[drop])
    elif drop == "parts":
        y.pop("parts", None)
    return y


def run(db, queries, drop=None):
    labels = C.BUILTIN_CLASSES
    conf = {a: {b: 0 for b in labels} for a in labels}
    for truth, q in queries:
        qd = ablated(q, drop) if drop else q
        ds = sorted((C.distance(qd, ablated(e["descriptor"], drop) if drop else e["descriptor"]), e["label"])
                    for e in db.examples)
        conf[truth][ds[0][1]] += 1
    n = sum(sum(r.values()) for r in conf.values())
    acc = sum(conf[a][a] for a in labels) / n
    return conf, acc


def matrix(conf) -> str:
    labels = list(conf)
    lines = ["| truth \\ class | " + " | ".join(labels) + " |", "|---|" + "---|" * len(labels)]
    for a in labels:
        lines.append(f"| {a} | " + " | ".join(str(conf[a][b]) for b in labels) + " |")
    return "\n".join(lines)


def main() -> None:
    print(f"machine: {machine()}\n", flush=True)
    t0 = time.perf_counter()
    db = C.builtin_database()
    t_db = time.perf_counter() - t0
    alone = C.Database([e for e in db.examples if not e["source"].startswith("clutter")])
    queries = []
    with tempfile.TemporaryDirectory() as d:
        for name in C.BUILTIN_CLASSES:
            for yaw, seed, passes in TEST_POSES:
                v, f = C.scan_builtin(name, yaw, seed, passes, d)
                queries.append((name, C.descriptor(v, f)))
        # the tabletop: segmented objects, closed from their readings
        from lamina.reconstruct import reconstruct_dir
        from lamina.segmentation import segment

        table_q = []
        for seed in (0, 1, 2):
            scene = lamina.load_scene("builtin:tabletop")
            res = lamina.simulate(scene, seed=seed)
            seg = segment(res.cloud)
            out = Path(d) / f"seg{seed}"
            seg.write(out)
            meshes = reconstruct_dir(out, Path(d) / f"closed{seed}", res.cloud, method="watertight", floor=0.0,
                                     min_component=0.02)
            for _, m in meshes.items():
                table_q.append((res.object_under(m.vertices)[0], C.descriptor(m.vertices, m.faces)))
        clutter_q = [(name, C.descriptor(v, f)) for seed in TEST_CLUTTER for name, v, f in C.scan_clutter(seed, d)]
    t_all = time.perf_counter() - t0
    results = {}
    for drop in (None, "size", "mu", "d2", "parts"):
        conf, acc = run(db, queries, drop)
        results[drop or "full"] = {"accuracy": acc, "confusion": conf}
        print(f"held-aside single-object scans, descriptor {'full' if drop is None else 'without ' + drop}: "
              f"accuracy {acc:.3f} ({len(queries)} scans)", flush=True)
        if drop is None:
            print(matrix(conf) + "\n")
    for key, what, qs in (("tabletop", "tabletop objects (segmented among the others, 3 seeds)", table_q),
                          ("clutter", f"held-aside cluttered tables ({len(TEST_CLUTTER)} layouts)", clutter_q)):
        for dbk, base in (("", db), ("_alone", alone)):
            conf, acc = run(base, qs)
            results[key + dbk] = {"accuracy": acc, "confusion": conf}
            print(f"{what}, database {'alone + clutter' if not dbk else 'alone only'}: accuracy {acc:.3f} "
                  f"({len(qs)} objects)")
            print(matrix(conf) + "\n")
        for drop in ("size", "mu", "d2", "parts"):
            conf, acc = run(db, qs, drop)
            results[f"{key}_without_{drop}"] = {"accuracy": acc, "confusion": conf}
            print(f"{what}, without {drop}: accuracy {acc:.3f}")
        print()
    print(f"database: {len(db.examples)} examples ({len(alone.examples)} alone) in {t_db:.1f} s; "
          f"everything {t_all:.1f} s")
    (HERE / "out").mkdir(exist_ok=True)
    (HERE / "out" / "classify.json").write_text(json.dumps({"machine": machine(), **results}, indent=1))


if __name__ == "__main__":
    main()
