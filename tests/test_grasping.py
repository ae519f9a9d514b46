"""`lamina grasps` and lamina.grasping: grasps on meshes the simulator knows exactly,
checked independently (contacts on the surface, forces inside the friction cones of the
true normals, the gripper's boxes free of the object's surface samples and above the
table); and on a reconstructed tabletop, every object gets a grasp."""

import json
import math

import lamina
import numpy as np
from conftest import box_mesh as _box_mesh
from lamina.grasping import DEFAULT_GRIPPER, plan_grasps


def _gripper_boxes(opening, behind=0.05):
    """The PG 70's boxes in the gripper frame, written out from docs/grasping.md."""
    t, w, L, pad, palm = 0.012, 0.020, 0.060, 0.020, (0.110, 0.060, 0.090)
    length = L + behind
    zc = pad / 2 - length / 2
    x = opening / 2 + t / 2
    base = pad / 2 - L
    pz = palm[2] + behind
    return [((-x, 0, zc), (t / 2, w / 2, length / 2)), ((x, 0, zc), (t / 2, w / 2, length / 2)),
            ((0, 0, base - pz / 2), (palm[0] / 2, palm[1] / 2, pz / 2))]


def test_box_grasps_checked_independently():
    hx, hy, h = 0.02, 0.03, 0.1
    v, f = _box_mesh((-hx, -hy, 0), (hx, hy, h))
    r = plan_grasps((v, f), table_z=0.0, samples=1500)
    assert r.grasps and r.gripper == "Schunk PG 70"
    # dense samples of the box surface, 2.5 mm apart
    g = np.linspace
    xs, ys, zs = g(-hx, hx, 17), g(-hy, hy, 25), g(0, h, 41)
    pts = [np.array([[a, b, c] for a in xs for b in ys]) for c in (0, h)]
    pts += [np.array([[a, b, c] for a in xs for c in zs]) for b in (-hy, hy)]
    pts += [np.array([[a, b, c] for b in ys for c in zs]) for a in (-hx, hx)]
    surf = np.vstack(pts)
    cone = math.atan(0.4)
    for gr in r.grasps:
        p1, p2 = np.array(gr.contacts)
        for p in (p1, p2):  # on the surface
            d = min(abs(abs(p[0]) - hx), abs(abs(p[1]) - hy), abs(p[2]), abs(p[2] - h))
            assert d < 1e-9
        a = (p2 - p1) / np.linalg.norm(p2 - p1)
        for p, s in ((p1, 1), (p2, -1)):  # the true normal of the face the contact is on
            d = [abs(abs(p[0]) - hx), abs(abs(p[1]) - hy), abs(p[2]), abs(p[2] - h)]
            k = int(np.argmin(d))
            n = [np.array([np.sign(p[0]), 0, 0]), np.array([0, np.sign(p[1]), 0]), np.array([0, 0, -1.0]),
                 np.array([0, 0, 1.0])][k]
            assert math.acos(np.clip(np.dot(s * a, -n), -1, 1)) <= cone + 1e-9
        m = np.array(gr.matrix)
        local = (surf - m[:3, 3]) @ m[:3, :3]
        corners = []
        for c, e in _gripper_boxes(gr.opening):
            inside = np.all(np.abs(local - np.array(c)) < np.array(e) - 1e-9, axis=1)
            assert not inside.any(), "the gripper overlaps the box"
            for sx in (-1, 1):
                for sy in (-1, 1):
                    for sz in (-1, 1):
                        corners.append(m[:3, :3] @ (np.array(c) + np.array(e) * [sx, sy, sz]) + m[:3, 3])
        assert min(c[2] for c in corners) >= 0.0
        assert abs(gr.quaternion_xyzw[3]) <= 1.0 and len(gr.zyz_deg) == 3
    best = r.grasps[0]
    assert abs(best.closing_axis[0]) > 0.98 and abs(best.width - 0.04) < 0.002


def test_grasps_cli_on_a_reconstructed_tabletop(cli, tmp_path):
    d = tmp_path
    assert cli("simulate", "--scene", "builtin:tabletop", "--out", str(d / "run")).returncode == 0
    assert cli("segment", str(d / "run" / "scan.carmen"), "--out", str(d / "seg")).returncode == 0
    p = cli("reconstruct", str(d / "seg"), "--from", str(d / "run" / "scan.carmen"), "--method", "watertight",
            "--out", str(d / "meshes"))
    assert p.returncode == 0, p.stderr
    p = cli("grasps", str(d / "meshes"), "--table-z", "0", "--per-part", "3", "--out", str(d / "grasps.json"),
            timeout=300)
    assert p.returncode == 0, p.stderr
    r = json.loads((d / "grasps.json").read_text())
    assert len(r["objects"]) == 5 and r["table_z"] == 0.0
    for o in r["objects"]:
        assert 1 <= len(o["grasps"]) <= 3, o["file"]
        assert 0 < o["mass"] < 1.0
        for g in o["grasps"]:
            assert g["opening"] <= 0.070 + 1e-12 and 0 <= g["score"] <= 1


def test_grasps_cli_options_and_errors(cli, tmp_path):
    p = cli("grasps", "x.ply", "--print-gripper")
    assert p.returncode == 0 and p.stdout == DEFAULT_GRIPPER and "max_opening = 0.07" in p.stdout
    v, f = _box_mesh((-0.02, -0.03, 0), (0.02, 0.03, 0.1))
    lamina.write_mesh(str(tmp_path / "box.ply"), v, f)
    # a narrower gripper: 30 mm stroke cannot take the 40 mm faces
    (tmp_path / "g.toml").write_text("name = 'small'\nmax_opening = 0.03\n")
    p = cli("grasps", str(tmp_path / "box.ply"), "--gripper", str(tmp_path / "g.toml"), "--out", str(tmp_path / "s.json"))
    assert p.returncode == 0, p.stderr
    assert json.loads((tmp_path / "s.json").read_text())["objects"][0]["grasps"] == []
    for args in (["--gripper", str(tmp_path / "missing.toml")], ["--friction", "-1"]):
        out = tmp_path / "bad.json"
        p = cli("grasps", str(tmp_path / "box.ply"), *args, "--out", str(out))
        assert p.returncode == 1 and len(p.stderr.strip().splitlines()) == 1, p.stderr
        assert not out.exists()
    (tmp_path / "bad.toml").write_text("colour = 'red'\n")
    p = cli("grasps", str(tmp_path / "box.ply"), "--gripper", str(tmp_path / "bad.toml"), "--out", str(tmp_path / "b.json"))
    assert p.returncode == 1 and "colour" in p.stderr
    p = cli("grasps", str(tmp_path / "none.ply"), "--out", str(tmp_path / "n.json"))
    assert p.returncode == 1 and "no such file" in p.stderr
