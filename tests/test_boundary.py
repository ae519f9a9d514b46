"""The typed boundary: clouds checked once when made, results as frozen records."""

import json

import lamina
import numpy as np
import pytest
from lamina import _lamina


def test_cloud_checks_one_entry_per_point_and_shares_its_arrays():
    p = np.zeros((4, 3))
    with pytest.raises(lamina.InvalidInputError, match="scan needs one entry per point: 3 for 4 points"):
        _lamina.Cloud(p, scan=np.zeros(3, dtype=np.uint32))
    with pytest.raises(lamina.InvalidInputError, match="normals must be 4 × 3, got 4 × 2"):
        _lamina.Cloud(p, normals=np.zeros((4, 2)))
    with pytest.raises(lamina.InvalidInputError, match="points must be 4 × 3"):
        _lamina.Cloud(np.zeros((4, 4)))
    with pytest.raises(lamina.InvalidInputError, match="points must be n × 3"):
        lamina.Cloud(np.zeros(5))._core()
    c = _lamina.Cloud(p, ray=np.arange(4, dtype=np.uint32))
    assert len(c) == 4 and c.points is p and c.normals is None   # shared, not copied
    with pytest.raises(AttributeError):
        c.points = p  # frozen


def test_records_are_frozen_attributes_with_a_plain_dict():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float64)
    f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], dtype=np.uint32)
    t = _lamina.mesh_topology(v, f)
    # a tetrahedron, by hand: 4 vertices, 6 edges, 4 faces, closed, χ = 2, genus 0
    assert (t.vertices, t.edges, t.faces, t.euler_characteristic, t.genus) == (4, 6, 4, 2, 0)
    assert t.watertight and t.oriented
    assert t.__match_args__[:3] == ("vertices", "faces", "edges")
    match t:
        case _lamina.Topology(vertices=4, watertight=True):
            pass
        case _:
            pytest.fail("pattern matching on the record's fields")
    d = t.to_dict()
    assert list(d) == list(t.__match_args__) and d["genus"] == 0
    with pytest.raises(AttributeError):
        t.genus = 1
    # nested records and arrays become plain JSON values
    from lamina.grasping import plan_grasps

    plan = plan_grasps((v * 0.05, f), samples=300)
    j = json.loads(json.dumps(plan.to_dict()))
    assert j["gripper"] == plan.gripper and len(j["grasps"]) == len(plan.grasps)
    if plan.grasps:
        assert j["grasps"][0]["matrix"] == [list(r) for r in plan.grasps[0].matrix]
