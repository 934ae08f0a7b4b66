"""The grasp-near-the-middle term (``methods/middle_prior.py``) and its place in the order."""

import numpy as np
import pytest
import steingrasp
from steingrasp.grasps import default_tcp
from steingrasp.methods.middle_prior import MIDDLE_ELONGATION, long_axis, middle_offsets
from steingrasp.methods.ordering import by_ensemble
from steingrasp.methods.rerank import MIDDLE_WEIGHT

#: A bar 24 × 3 × 2 cm along y on a table at z = 0, centred at (0.1, 0.2).
BAR = np.random.default_rng(1).uniform([0.085, 0.08, 0.0], [0.115, 0.32, 0.02], (800, 3))
#: A cube 5 cm a side: not long.
CUBE = np.random.default_rng(2).uniform([-0.025, -0.025, 0.0], [0.025, 0.025, 0.05], (500, 3))
KW = {"particles": 2, "iterations": 2, "seed": 0, "threads": 1, "table_z": 0.0}


def poses_with_tcp_at(points) -> np.ndarray:
    """Straight-down hand poses ``(m, 4, 4)`` whose TCP lies at each of ``points`` ``(m, 3)``."""
    tcp = default_tcp()
    rot = np.diag([1.0, -1.0, -1.0])
    out = np.tile(np.eye(4), (len(points), 1, 1))
    out[:, :3, :3] = rot
    out[:, :3, 3] = np.asarray(points, float) - rot @ tcp
    return out


def test_long_axis_of_a_bar_is_its_length():
    centroid, axis, half_length, half_width = long_axis(BAR)
    np.testing.assert_allclose(centroid, [0.1, 0.2], atol=0.005)
    assert abs(axis[1]) == pytest.approx(1.0, abs=1e-3)
    assert half_length == pytest.approx(0.12 * 0.96, rel=0.05)  # 2nd-98th percentile
    assert half_length > MIDDLE_ELONGATION * half_width


def test_offset_grows_from_the_middle_to_the_end_of_a_long_cloud():
    centroid = BAR.mean(axis=0)
    along = [centroid + [0.0, dy, 0.0] for dy in (0.0, 0.03, 0.06, 0.2)]
    across = [centroid + [0.01, 0.0, 0.0]]
    d = middle_offsets(BAR, poses_with_tcp_at(along + across), default_tcp())
    assert d[0] == pytest.approx(0.0, abs=0.02)
    assert d[1] == pytest.approx(0.03 / 0.115, abs=0.03)
    assert d[0] < d[1] < d[2] < d[3] == 1.0  # clipped beyond the end
    assert d[4] == pytest.approx(0.0, abs=0.02)  # across the bar is not off the middle


def test_no_term_on_a_cloud_that_is_not_long_or_without_poses():
    far = poses_with_tcp_at([[0.02, 0.02, 0.03]])
    np.testing.assert_array_equal(middle_offsets(CUBE, far, default_tcp()), [0.0])
    assert middle_offsets(BAR, np.zeros((0, 4, 4)), default_tcp()).shape == (0,)


def test_the_term_reorders_grasps_of_equal_energy():
    pool = {"poses": np.arange(3.0), "energy": np.zeros(3), "score": np.zeros(3)}
    free = np.ones(3, bool)
    plain = by_ensemble(pool, [np.array([0.0, 0.1, 1.0])], [1.0], free)
    shifted = by_ensemble(pool, [np.array([0.0, 0.1, 1.0])], [1.0], free, None, [0.5, 0.0, 0.0])
    assert list(plain["poses"]) == [0.0, 1.0, 2.0]
    assert list(shifted["poses"]) == [1.0, 0.0, 2.0]


def test_the_default_takes_the_released_weight_as_a_parameter_and_a_weight_acts():
    default = steingrasp.plan(BAR, **KW)
    same = steingrasp.plan(BAR, middle_weight=MIDDLE_WEIGHT, **KW)
    assert np.array_equal(default.poses, same.poses)
    off = steingrasp.plan(BAR, middle_weight=0.0, naive_gate=-np.inf, **KW)
    on = steingrasp.plan(BAR, middle_weight=5.0, naive_gate=-np.inf, **KW)
    assert sorted(map(bytes, off.poses)) == sorted(map(bytes, on.poses))  # the same pool
    d_off = middle_offsets(BAR, off.poses[off.collision_free], default_tcp())
    d_on = middle_offsets(BAR, on.poses[on.collision_free], default_tcp())
    assert d_on[0] <= d_off[0]
    assert d_on[0] == pytest.approx(d_on.min(), abs=0.2)  # a weight this large: middle first
