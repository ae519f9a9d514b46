"""Active scanning (issue 17): every executed sweep checked pose by pose by the arm's own
forward kinematics; coverage recomputed by brute force; the run folder consistent with
its sweeps and usable by the rest of the chain; bad input refused. (What the strategies
are worth: bench/bench_active.py, docs/active.md.)"""

import json

import lamina
import numpy as np
import pytest
from conftest import json_result
from lamina import _lamina
from lamina.active import active_scan, fixed_sweeps, split_passes
from lamina.log import ScanLog, Trajectory


@pytest.fixture(scope="module")
def t_scan():
    return active_scan(lamina.load_scene("builtin:t"), strategy="nbv", sweeps=3, seed=2)


def _flange(pose_mm_deg):
    m = np.eye(4)
    m[:3, :3] = _lamina.zyz_to_matrix(*np.radians(pose_mm_deg[3:6]))
    m[:3, 3] = np.asarray(pose_mm_deg[:3]) * 1e-3
    return m


def test_every_planned_sweep_is_executable_sample_by_sample(t_scan):
    arm = _lamina.arm_model()
    scanner = _lamina.Scanner()
    planned = [s for s in t_scan.steps if s.kind == "nbv"]
    assert len(planned) == 2
    _, tv, _ = t_scan.scene.objects()[0]
    for b in t_scan.map.object_boxes(0.0):  # around pieces of the T, never beyond it
        assert np.all(b[:3] >= tv.min(axis=0) - 0.045) and np.all(b[3:] <= tv.max(axis=0) + 0.045)
    tool_from_laser = np.asarray(lamina.HandEye().matrix)
    for s in planned:
        lo, hi = np.asarray(s.target[:3]), np.asarray(s.target[3:])
        # the executed log's poses: every one has an IK solution within the limits,
        # continuing the previous one (the first: the arm's joints where the sweep starts);
        # the links stay above the table; the laser sees the object's box within the
        # scanner's range
        q = list(s.joints_start)
        for k, pose in enumerate(np.asarray(s.log.poses)):
            mm = np.r_[pose[:3] * 1e3, np.degrees(pose[3:])]
            sols = _lamina.arm_ik(_flange(mm).tolist(), q)
            assert sols, f"sweep {s.index} scan {k}: out of reach"
            q2 = sols[0]
            if not k:
                assert np.max(np.abs(np.subtract(q2, q))) < 1e-6, "the start is where the arm was sent"
            lim = np.asarray(arm.limits)
            assert np.all(q2 >= lim[:, 0]) and np.all(q2 <= lim[:, 1])
            if k:
                assert np.max(np.abs(np.subtract(q2, q))) < 0.35
            q = q2
            frames = [np.asarray(f) for f in _lamina.arm_frames(list(q))]
            assert np.allclose(frames[6], _flange(mm), atol=1e-6)
            assert min(f[2, 3] for f in frames[1:]) > 0.05, "a joint near the table"
            laser = frames[6] @ tool_from_laser
            o = laser[:3, 3]
            nearest = np.clip(o, lo, hi)
            far = max(np.linalg.norm(np.array([x, y, z]) - o) for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                      for z in (lo[2], hi[2]))
            assert np.linalg.norm(nearest - o) >= scanner.range_min - 1e-6 and far <= scanner.range_max
        assert s.predicted_cells > 0 and s.valid > 0 and s.valid <= s.candidates


def test_coverage_is_the_share_of_visible_samples_near_a_reading(t_scan):
    scene = t_scan.scene
    samples = _lamina.coverage_samples([(v, f) for _, v, f in scene.objects()], scene.table_height, seed=2)
    pts, vis = samples.object(0)
    assert 0.5 * len(pts) < vis.sum() < len(pts)  # the bottom rests on the table
    readings = np.asarray(t_scan.cloud.points)
    near = np.zeros(len(pts), bool)
    for a in range(0, len(readings), 4000):  # brute force, in chunks
        d = np.linalg.norm(pts[:, None, :] - readings[None, a:a + 4000], axis=2).min(axis=1)
        near |= d <= 0.005
    want = (near & vis).sum() / vis.sum()
    assert t_scan.steps[-1].coverage == pytest.approx([want], abs=1e-12)
    covs = [s.coverage[0] for s in t_scan.steps]
    assert covs == sorted(covs) and covs[-1] > covs[0] + 0.1


def test_fixed_is_todays_passes_and_the_run_folder_holds_the_sweeps(tmp_path):
    scene = lamina.load_scene("builtin:t")
    r = active_scan(scene, strategy="fixed", sweeps=2, seed=3, measure=False)
    passes = fixed_sweeps(scene)
    assert len(passes) == 8
    four = lamina.sim.sweep(scene, passes=4)
    assert sum(len(p.poses_mm_deg) for p in split_passes(four)) == len(four.poses_mm_deg)
    for s, p in zip(r.steps, passes):
        assert np.array_equal(s.trajectory.poses_mm_deg, p.poses_mm_deg)
        again = lamina.simulate(scene, p, seed=3000 + s.index)
        assert np.array_equal(s.log.ranges, again.log.ranges)
    files = r.write(tmp_path / "run")
    merged = ScanLog.read(files["log"])
    parts = [ScanLog.read(tmp_path / "run" / "sweeps" / f"sweep_{k:02d}.carmen") for k in range(2)]
    assert np.array_equal(merged.ranges, np.vstack([p.ranges for p in parts]))
    assert np.all(np.diff(merged.stamps) >= 0)
    # the cloud is the sweeps' clouds joined, scan indices those of the merged log: on the
    # simulated rig (a pose per scan) the merged log's own projection
    again = merged.to_cloud()
    assert np.array_equal(r.cloud.points, again.points) and np.array_equal(r.cloud.scan, again.scan)
    assert np.array_equal(r.cloud.ray, again.ray) and np.array_equal(r.cloud.viewpoints, again.viewpoints)
    path = Trajectory.read(files["path"])
    assert len(path.poses_mm_deg) == sum(len(s.trajectory.poses_mm_deg) for s in r.steps)
    summary = json.loads(files["summary"].read_text())
    assert [s["scans"] for s in summary["sweeps"]] == [len(p) for p in parts]
    assert summary["map"]["observed_cells"] == r.map.observed()


def test_lamina_scan_then_segment(cli, tmp_path):
    p = cli("scan", "--scene", "builtin:jug", "--sweeps", "2", "--out", str(tmp_path / "run"), "--json")
    d = json_result(p, "scan")
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert [w["kind"] for w in s["sweeps"]] == [w["kind"] for w in d["sweeps"]] == ["first", "nbv"]
    assert set(d["coverage"]) == {"jug"} and d["scans"] == len(lamina.ScanLog.read(tmp_path / "run" / "scan.carmen"))
    p = cli("segment", str(tmp_path / "run" / "scan.carmen"), "--out", str(tmp_path / "run" / "segment"))
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "run" / "segment" / "object_00.ply").exists()


def test_the_map_says_what_each_cell_holds_and_how_much_of_it_is_covered():
    # a floor patch read from 1 m straight above, rays 1 cm apart: one raster; by hand,
    # its lines lie 1 m · 0.02 rad apart, each covering 2 × 4 mm: 40 % covered, 60 % left
    m = _lamina.VoxelMap(voxel=0.01, band=0.05)
    xy = (np.stack(np.meshgrid(np.arange(10), np.arange(10)), -1).reshape(-1, 2) + 0.5) * 0.01
    pts = np.c_[xy, np.full(len(xy), 0.005)]
    m.integrate(pts + [0, 0, 1.0], pts, step=0.02, reach=0.004)
    keys = np.array([[4, 4, 0], [4, 4, 2], [4, 4, 10], [50, 50, 0]], np.int32)
    assert m.state(keys).tolist() == [2 + 4, 1, 0, 0]  # hit, passed, beyond the band, never reached
    u = m.uncovered(keys)
    assert u[0] == pytest.approx(0.6, abs=0.5 / 255) and u[3] == 1.0
    with pytest.raises(lamina.InvalidInputError, match="k × 3"):
        m.state(np.zeros((2, 2), np.int32))
    with pytest.raises(lamina.InvalidInputError, match="step"):
        m.integrate(pts, pts + 1, step=0.0)
    # the same raster scan by scan (one row of rays at a time, as a live sweep brings it):
    # hit and passed cells at once, the coverage when the sweep ends — then as above
    live = _lamina.VoxelMap(voxel=0.01, band=0.05)
    for row in range(10):
        sel = slice(10 * row, 10 * row + 10)
        live.add_scans(pts[sel] + [0, 0, 1.0], pts[sel], step=0.02, reach=0.004)
        assert live.open_sweep == 10 * row + 10
    assert live.state(keys).tolist() == [2 + 4, 1, 0, 0] and live.uncovered(keys)[0] == 1.0
    with pytest.raises(lamina.InvalidInputError, match="open"):
        live.integrate(pts + [0, 0, 1.0], pts)
    with pytest.raises(lamina.InvalidInputError, match="step"):
        live.add_scans(pts[:1] + [0, 0, 1.0], pts[:1], step=0.01)
    assert live.end_sweep() == 100 and live.open_sweep is None and live.end_sweep() == 0
    cells = m.occupied()
    assert np.array_equal(live.occupied(), cells) and np.array_equal(live.uncovered(cells), m.uncovered(cells))
    # a sweep's measured gain, in the planner's units: the drop of the uncovered share over
    # the occupied cells in the boxes — by hand, 100 cells from 1 to 0.6, then (read again)
    # from 0.6 to 0.36; a box that holds none of them measures nothing
    from lamina.active import measured_gain

    box = np.array([[0.0, 0.0, 0.0, 0.1, 0.1, 0.01]])
    fresh = _lamina.VoxelMap(voxel=0.01, band=0.05)
    occ0 = fresh.occupied()
    fresh.integrate(pts + [0, 0, 1.0], pts, step=0.02, reach=0.004)
    assert len(fresh.occupied()) == 100
    assert measured_gain(fresh, occ0, fresh.uncovered(occ0), box) == pytest.approx(100 * 0.4, abs=100 * 0.5 / 255)
    occ1 = fresh.occupied()
    u1 = fresh.uncovered(occ1)
    fresh.integrate(pts + [0, 0, 1.0], pts, step=0.02, reach=0.004)
    assert measured_gain(fresh, occ1, u1, box) == pytest.approx(100 * 0.24, abs=100 * 1.0 / 255)
    assert measured_gain(fresh, occ1, u1, np.array([[1.0, 1.0, 0.0, 1.1, 1.1, 0.1]])) == 0.0


def test_bad_input_is_refused(cli, tmp_path):
    scene = lamina.load_scene("builtin:t")
    with pytest.raises(lamina.InvalidInputError, match="strategy"):
        active_scan(scene, strategy="greedy")
    with pytest.raises(lamina.InvalidInputError, match="sweeps"):
        active_scan(scene, sweeps=0)
    with pytest.raises(lamina.InvalidInputError, match="objective"):
        active_scan(scene, objective="speed")
    with pytest.raises(lamina.InvalidInputError, match="until_coverage"):
        active_scan(scene, until_coverage=0.9, measure=False)
    m = _lamina.VoxelMap()
    with pytest.raises(lamina.InvalidInputError, match="origins"):
        m.integrate(np.zeros((3, 3)), np.zeros((2, 3)))
    with pytest.raises(lamina.InvalidInputError):
        _lamina.VoxelMap(voxel=0.0)
    with pytest.raises(lamina.InvalidInputError, match="boxes"):
        _lamina.plan_sweeps(m, np.array([[0, 0, 0, -1, 1, 1.0]]), [0.0] * 6)
    p = cli("scan", "--scene", "builtin:t", "--strategy", "greedy", "--out", str(tmp_path / "bad"))
    assert p.returncode == 1 and len(p.stderr.strip().splitlines()) == 1 and not (tmp_path / "bad").exists()


@pytest.mark.realtime
def test_lamina_scan_on_a_rig(cli, tmp_path):
    # `lamina scan --scanner … --arm …` (active_scan with rig_executor) against one
    # emulated rig for the whole run, as a real one — `lamina emulate --follow`'s, in this
    # process: each sweep driven on the emulated UR (URScript over its script port, RTDE
    # poses) from where the last one left the arm while the emulated LMS400 streams
    # (CoLa); coverage measured against the scene the emulator scans (--truth)
    from lamina.rig.emulate import EmulatedRig, fast_sweep

    scene = lamina.load_scene("builtin:t")
    with EmulatedRig(scene, fast_sweep(scene, None, speed=0.5, rate_hz=190.0), "lms400", noise=False,
                     urscript_port=0, follow=True) as rig:
        urls = ["--scanner", f"lms400://127.0.0.1:{rig.scanner_port}",
                "--arm", f"rtde://127.0.0.1:{rig.rtde_port}?script_port={rig.urscript_port}"]
        out = tmp_path / "run"
        p = cli("scan", "--scene", "builtin:t", *urls, "--truth", "--first-speed", "0.5", "--sweeps", "2",
                "--objective", "gain", "--out", str(out))
        assert p.returncode == 0, p.stderr
        assert rig.program_errors == [] and rig.motions == 2
        last = np.asarray(rig.trajectory.poses_mm_deg)   # the second motion, as the arm ran it
    # it went from the first sweep's end to the planned sweep's start, then along it
    p0, p1 = (np.asarray(Trajectory.read(out / "sweeps" / f"sweep_{k:02d}.path").poses_mm_deg) for k in range(2))
    assert np.abs(last[0, :3] - p0[-1, :3]).max() < 0.01 and np.abs(last[1:, :3] - p1[:, :3]).max() < 0.01
    summary = json.loads((out / "summary.json").read_text())
    assert [s["kind"] for s in summary["sweeps"]] == ["first", "nbv"]
    cov = [s["coverage"][0] for s in summary["sweeps"]]
    assert cov[1] > cov[0] + 0.1, cov
    for k in range(2):   # each sweep's acquisition, its raw capture, its logged scans
        acq = json.loads((out / "rig" / f"sweep_{k:02d}" / "summary.json").read_text())
        assert (out / "rig" / f"sweep_{k:02d}" / "raw").is_dir()
        assert acq["scans"] == summary["sweeps"][k]["scans"] and acq["telegrams_lost"] == 0
    assert summary["sweeps"][1]["measured_gain"] > 0 and summary["sweeps"][1]["predicted_gain"] > 0
    assert not [q for q in tmp_path.iterdir() if q.name.startswith(".")]   # no staging left
    # no rig answering: a one-line error, nothing written
    bad = cli("scan", "--scene", "builtin:t", "--scanner", "lms400://127.0.0.1:9", "--arm", "rtde://127.0.0.1:9",
              "--connect-timeout", "0.5", "--out", str(tmp_path / "none"))
    assert bad.returncode == 1 and len(bad.stderr.strip().splitlines()) == 1, bad.stderr
    assert not (tmp_path / "none").exists() and not [q for q in tmp_path.iterdir() if q.name.startswith(".")]
