"""Tests of the hybrid Stein update and the learned planning methods."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

import gripper_geometry as geo  # noqa: E402
import steingrasp  # noqa: E402
from steingrasp import _core  # noqa: E402
from steingrasp.assets import asset_dir  # noqa: E402
from steingrasp.ebm.checkpoint import model_paths  # noqa: E402
from steingrasp.grippers import load_gripper  # noqa: E402
from steingrasp.views import View  # noqa: E402

LEARNED = (
    "ebm",
    "hybrid-metrics",
    "hybrid",
    "hybrid+cost",
    "hybrid+fallback",
    "hybrid+cost+fallback",
)
needs_model = pytest.mark.skipif(
    not model_paths("ycb_group")[0].is_file(), reason="no bundled model"
)


def soup_view() -> View:
    return View.load(asset_dir() / "objects/005_tomato_soup_can/views/yaw000_h0.70")


def stand_in_run(view: View, iterations: int = 60):
    gripper = load_gripper("franka_panda")
    run = _core.SteinIcp(
        steingrasp.planning.prepare_cloud(view.points), gripper, [6], view.table_z, None,
        {"particles": 16, "iterations": iterations, "seed": 3},
    )  # fmt: skip
    return run, np.asarray(gripper.tcp)


def tcp_of(states: np.ndarray, tcp_local: np.ndarray) -> np.ndarray:
    from steingrasp.ebm.model import quat_to_matrix

    rot = quat_to_matrix(torch.as_tensor(states[:, 3:])).numpy()
    return states[:, :3] + rot @ tcp_local


def test_particles_move_towards_a_stand_in_energy_minimum():
    # E = ‖t − target‖² / s² on the hand origin: its gradient pulls every particle to target.
    view = soup_view()
    run, _ = stand_in_run(view)
    start = np.asarray(run.states)
    target = start[:, :3].mean(axis=0) + np.array([0.0, 0.0, 0.05])
    while run.iteration < 60:
        st = np.asarray(run.states)
        grad = np.zeros_like(st)
        grad[:, :3] = 2.0 * (st[:, :3] - target) / 0.01**2
        run.step_hybrid(grad)
    end = np.asarray(run.states)
    before = np.linalg.norm(start[:, :3] - target, axis=1).mean()
    after = np.linalg.norm(end[:, :3] - target, axis=1).mean()
    assert after < 0.5 * before, (before, after)
    assert np.isfinite(end).all()


def test_hybrid_step_stays_finite_when_a_gradient_vanishes():
    run, _ = stand_in_run(soup_view(), iterations=5)
    for _ in range(5):
        run.step_hybrid(np.zeros((len(run.states), 7)))
    assert np.isfinite(np.asarray(run.states)).all()
    with pytest.raises(ValueError, match="energy_grad"):
        run.step_hybrid(np.zeros((3, 7)))
    with pytest.raises(ValueError, match="energy_grad"):
        run.step_hybrid(np.full((len(run.states), 7), np.nan))


def test_unknown_method_lists_the_learned_ones():
    with pytest.raises(ValueError, match="hybrid"):
        steingrasp.plan(soup_view().points, method="magic")


@needs_model
@pytest.mark.parametrize("method", LEARNED)
def test_learned_methods_flag_collisions_truthfully(method):
    view = soup_view()
    g = steingrasp.plan(view.points, method=method, table_z=view.table_z,
                        viewpoint=view.camera_pose[:3, 3], iterations=40)  # fmt: skip
    assert g.method == method and g.energies is not None and np.isfinite(g.energies).all()
    free = g[g.collision_free]
    # The plain hybrids may end with no free particle (the energy pulls into the object); the
    # methods with AS-ICP's grasps in their pool have free grasps on this view.
    if method in ("hybrid-metrics", "hybrid+fallback", "hybrid+cost+fallback"):
        assert len(free) >= 1
    cloud = steingrasp.planning.prepare_cloud(view.points)
    for i in range(min(3, len(free))):
        assert geo.penetration(cloud, free.poses[i], free.widths[i]).max() < 1e-3
        assert geo.lowest_z(free.poses[i], free.widths[i]) > view.table_z - 1e-3
    # Collision-free grasps come first and the scores agree with the order.
    assert not np.any(np.diff(g.collision_free.astype(int)) > 0)
    assert np.all(np.diff(g.scores[g.collision_free]) <= 1e-12)
    for key in ("ebm_load_s", "energy_s", "svgd_s", "total_s"):
        assert key in g.timing_s


@needs_model
def test_hybrid_is_deterministic():
    view = soup_view()
    kw = dict(method="hybrid", table_z=view.table_z, viewpoint=view.camera_pose[:3, 3],
              iterations=20, seed=5)  # fmt: skip
    a, b = steingrasp.plan(view.points, **kw), steingrasp.plan(view.points, **kw)
    assert np.array_equal(a.poses, b.poses) and np.array_equal(a.energies, b.energies)


@needs_model
def test_collision_free_grasps_are_ordered_by_energy():
    view = soup_view()
    g = steingrasp.plan(view.points, method="hybrid", table_z=view.table_z,
                        viewpoint=view.camera_pose[:3, 3], iterations=20)  # fmt: skip
    free = g[g.collision_free]
    assert np.all(np.diff(free.energies) >= 0)  # ERROR_WEIGHT = 0: the energy alone


@needs_model
@pytest.mark.parametrize("name", ["energy_weight", "energy_decay", "error_weight"])
@pytest.mark.parametrize("value", [-1.0, float("nan")])
def test_bad_hybrid_weights_are_clear_errors(name, value):
    view = soup_view()
    with pytest.raises(ValueError, match=name):
        steingrasp.plan(view.points, method="hybrid", table_z=view.table_z, iterations=2,
                        **{name: value})  # fmt: skip


@needs_model
def test_fallback_adds_as_icp_grasps_only_when_no_particle_is_free():
    view = soup_view()
    kw = dict(table_z=view.table_z, viewpoint=view.camera_pose[:3, 3], iterations=10,
              particles=4, seed=2)  # fmt: skip
    plain = steingrasp.plan(view.points, method="hybrid", **kw)
    assert plain.collision_free.any()
    same = steingrasp.plan(view.points, method="hybrid+fallback", **kw)
    assert np.array_equal(same.poses, plain.poses) and same.timing_s["fallback_s"] == 0.0
    # A clearance no grasp can keep: nothing is free, so AS-ICP's 7 x 4 grasps join the pool.
    pooled = steingrasp.plan(view.points, method="hybrid+fallback", object_clearance=1.0, **kw)
    assert len(pooled) == 4 + 7 * 4 and not pooled.collision_free.any()
    assert pooled.timing_s["fallback_s"] > 0 and np.all(np.diff(pooled.energies) >= 0)
