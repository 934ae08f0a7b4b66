"""The naive-grasp gate of the default (``methods/naive_gate.py``) and the naive pose."""

import numpy as np
import pytest
import steingrasp
from steingrasp.baselines import top_down, top_down_pose
from steingrasp.grasps import default_tcp, tq_from_pose
from steingrasp.grippers import load_gripper
from steingrasp.methods.models import get_core_model
from steingrasp.methods.rerank import NAIVE_GATE, NAIVE_GATE_GRIPPERS, PROPOSAL_POOL_MODELS

#: A box 4 × 6 × 8 cm on a table at z = 0, sampled on its top and sides.
BOX = np.random.default_rng(3).uniform([-0.02, -0.03, 0.0], [0.02, 0.03, 0.08], (300, 3))
KW = {"particles": 2, "iterations": 2, "seed": 0, "threads": 1, "table_z": 0.0}


def test_the_naive_pose_is_the_naive_baselines_grasp():
    pose = top_down_pose(BOX, 0.0, default_tcp())
    grasp = top_down(BOX, 0.0)
    np.testing.assert_allclose(pose, grasp.poses[0])
    # Straight down, closing along the box's narrow side (x), the TCP 3 cm under its top.
    np.testing.assert_allclose(pose[:3, 2], [0.0, 0.0, -1.0], atol=1e-12)
    assert abs(pose[0, 1]) == pytest.approx(1.0, abs=0.05)
    assert grasp.tcp[0, 2] == pytest.approx(BOX[:, 2].max() - 0.03)


def test_the_default_takes_the_released_margin_as_a_parameter():
    default = steingrasp.plan(BOX, **KW)
    same = steingrasp.plan(BOX, naive_gate=NAIVE_GATE, **KW)
    assert np.array_equal(default.poses, same.poses)


def test_the_gate_stays_off_for_a_hand_it_was_not_measured_for():
    assert "robotiq_2f85" not in NAIVE_GATE_GRIPPERS
    kw = {**KW, "gripper": "robotiq_2f85"}
    default = steingrasp.plan(BOX, **kw)
    off = steingrasp.plan(BOX, naive_gate=-np.inf, **kw)
    on = steingrasp.plan(BOX, naive_gate=np.inf, **kw)
    assert np.array_equal(default.poses, off.poses)
    assert len(on) == len(off) + 1  # where asked, the gate acts for it


def test_a_gate_that_always_passes_puts_a_free_naive_grasp_first():
    off = steingrasp.plan(BOX, naive_gate=-np.inf, **KW)
    on = steingrasp.plan(BOX, naive_gate=np.inf, **KW)
    naive = top_down(steingrasp.planning.prepare_cloud(BOX), 0.0)
    assert len(on) == len(off) + 1
    assert on.collision_free[0]
    assert on.widths[0] == pytest.approx(0.08)
    np.testing.assert_allclose(on.tcp[0], naive.tcp[0], atol=1e-6)
    np.testing.assert_allclose(on.poses[1:], off.poses, atol=1e-12)
    assert 0.0 <= on.scores[0] <= 1.0


def test_the_gate_keeps_the_order_where_the_naive_grasp_collides():
    # A slab 12 cm across its narrow side, wider than the hand opens: the naive grasp's
    # fingers come down on its top.
    slab = np.random.default_rng(0).uniform([-0.06, -0.1, 0.0], [0.06, 0.1, 0.05], (600, 3))
    off = steingrasp.plan(slab, naive_gate=-np.inf, **KW)
    on = steingrasp.plan(slab, naive_gate=np.inf, **KW)
    assert len(on) == len(off)
    np.testing.assert_allclose(on.poses, off.poses, atol=1e-12)


def test_energies_do_not_depend_on_the_batch_so_the_gate_scores_only_the_naive_grasp():
    grasps = steingrasp.plan(BOX, naive_gate=-np.inf, **KW)
    states = np.hstack(tq_from_pose(grasps.poses))
    cloud = steingrasp.planning.prepare_cloud(BOX)
    for name, _ in PROPOSAL_POOL_MODELS:
        ebm = get_core_model(name, load_gripper())[0]
        batch = ebm.energy(cloud, states, grasps.widths, threads=2)
        alone = ebm.energy(cloud, states[-1:], grasps.widths[-1:], threads=1)
        assert alone[0] == batch[-1]  # bit for bit
