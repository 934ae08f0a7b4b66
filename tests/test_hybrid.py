"""Tests of the hybrid Stein update and the learned planning methods."""

from __future__ import annotations

import gripper_geometry as geo
import numpy as np
import pytest
import steingrasp
import torch
from steingrasp import _core
from steingrasp.assets import asset_dir
from steingrasp.ebm.checkpoint import model_paths
from steingrasp.grippers import load_gripper
from steingrasp.views import View

LEARNED = (
    "ebm",
    "hybrid-metrics",
    "hybrid",
    "hybrid+cost",
    "hybrid+fallback",
    "hybrid+cost+fallback",
    "hybrid+rerank",
    "hybrid+rerank3",
    "as-icp+ebm",
    "as-icp+proposals+ebm",
)
needs_model = pytest.mark.skipif(
    not model_paths("ycb_group")[0].is_file(), reason="no bundled model"
)


def soup_view() -> View:
    return View.load(asset_dir() / "objects/005_tomato_soup_can/views/yaw000_h0.70")


def soup_side_view() -> View:
    """The can from the side, low: every learned method ends with several collision-free grasps
    here (5 or more at 40 iterations), so the checks on them have something to check. From
    above (:func:`soup_view`) the plain hybrids end with none or one."""
    return View.load(asset_dir() / "objects/005_tomato_soup_can/views/yaw000_h0.10")


def stand_in_run(view: View, iterations: int = 60):
    gripper = load_gripper("franka_panda")
    run = _core.SteinIcp(
        steingrasp.planning.prepare_cloud(view.points),
        gripper,
        [6],
        view.table_z,
        None,
        {"particles": 16, "iterations": iterations, "seed": 3},
    )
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
    view = soup_side_view()
    g = steingrasp.plan(
        view.points,
        method=method,
        table_z=view.table_z,
        viewpoint=view.camera_pose[:3, 3],
        iterations=40,
    )
    assert g.method == method and g.energies is not None and np.isfinite(g.energies).all()
    free = g[g.collision_free]
    # Several free grasps and some that are not: else the checks below check nothing.
    assert len(free) >= 3 and not g.collision_free.all(), g.collision_free
    cloud = steingrasp.planning.prepare_cloud(view.points)
    for i in range(3):
        assert geo.penetration(cloud, free.poses[i], free.widths[i]).max() < 1e-3
        assert geo.lowest_z(free.poses[i], free.widths[i]) > view.table_z - 1e-3
    # Collision-free grasps come first (hybrid+rerank*: those its looser gate passes, score > 0)
    # and the scores agree with the order.
    first = g.scores > 0 if method.startswith("hybrid+rerank") else g.collision_free
    assert first.sum() >= 2
    assert not np.any(np.diff(first.astype(int)) > 0)
    assert np.all(np.diff(g.scores[first]) <= 1e-12)
    for key in ("ebm_load_s", "energy_s", "svgd_s", "total_s"):
        assert key in g.timing_s


def seeded_kwargs(view) -> dict:
    """Keyword arguments of a small, seeded plan on ``view`` (4 particles, 20 iterations)."""
    return dict(
        table_z=view.table_z, viewpoint=view.camera_pose[:3, 3], iterations=20, particles=4, seed=3
    )


@needs_model
def test_the_default_reorders_as_icp_and_the_proposals_by_the_ensemble():
    view = soup_view()
    kw = seeded_kwargs(view)
    base = steingrasp.plan(view.points, method="as-icp+proposals", **kw)
    ens = steingrasp.plan(view.points, **kw)
    assert ens.method == "as-icp+proposals+ebm"
    assert pose_set(base) == pose_set(ens)  # the same pool (AS-ICP's 28 grasps and the proposals)
    assert len(ens) > 7 * 4
    order = steingrasp.plan(view.points, method="as-icp+ebm", **kw)
    assert len(order) == 7 * 4  # AS-ICP's grasps alone
    free = ens.collision_free
    assert not np.any(np.diff(free.astype(int)) > 0)
    assert np.all(np.diff(ens.scores[free]) <= 1e-12)


@needs_model
def test_pool_rank_reorders_as_icp_by_the_ensemble():
    view = soup_view()
    kw = seeded_kwargs(view)
    base = steingrasp.plan(view.points, method="as-icp", **kw)
    ens = steingrasp.plan(view.points, method="as-icp+ebm", **kw)
    assert pose_set(base) == pose_set(ens)  # the same grasps, another order
    from steingrasp.methods.models import get_core_model
    from steingrasp.methods.ordering import norm01 as _norm01
    from steingrasp.methods.rerank import POOL_MODELS

    cloud = steingrasp.planning.prepare_cloud(view.points)
    t, q = steingrasp.grasps.tq_from_pose(ens.poses)
    tq = np.hstack([t, q])
    mean = sum(
        w * _norm01(get_core_model(m)[0].energy(cloud, tq, ens.widths)) for m, w in POOL_MODELS
    ) / sum(w for _, w in POOL_MODELS)
    free = ens.collision_free
    assert not np.any(np.diff(free.astype(int)) > 0)
    assert np.all(np.diff(mean[free]) >= -1e-9) and np.all(np.diff(mean[~free]) >= -1e-9)
    one = steingrasp.plan(view.points, method="as-icp+ebm", model="ycb_group", **kw)
    e = get_core_model("ycb_group")[0].energy(
        cloud, np.hstack(steingrasp.grasps.tq_from_pose(one.poses)), one.widths
    )
    assert np.all(np.diff(e[one.collision_free]) >= -1e-9)


@needs_model
def test_hybrid_is_deterministic():
    view = soup_view()
    kw = dict(
        method="hybrid",
        table_z=view.table_z,
        viewpoint=view.camera_pose[:3, 3],
        iterations=20,
        seed=5,
    )
    a, b = steingrasp.plan(view.points, **kw), steingrasp.plan(view.points, **kw)
    assert np.array_equal(a.poses, b.poses) and np.array_equal(a.energies, b.energies)


@needs_model
def test_collision_free_grasps_are_ordered_by_energy():
    view = soup_side_view()
    g = steingrasp.plan(
        view.points,
        method="hybrid",
        table_z=view.table_z,
        viewpoint=view.camera_pose[:3, 3],
        iterations=20,
    )
    free = g[g.collision_free]
    assert len(free) >= 3  # an order to check (5 on this view)
    assert np.all(np.diff(free.energies) >= 0)  # ERROR_WEIGHT = 0: the energy alone


@needs_model
@pytest.mark.parametrize("name", ["energy_weight", "energy_decay", "error_weight"])
@pytest.mark.parametrize("value", [-1.0, float("nan")])
def test_bad_hybrid_weights_are_clear_errors(name, value):
    view = soup_view()
    with pytest.raises(ValueError, match=name):
        steingrasp.plan(
            view.points, method="hybrid", table_z=view.table_z, iterations=2, **{name: value}
        )


def small_plan(method: str, view: View | None = None, **extra):
    """A short plan (4 particles, 10 iterations, seed 2) on ``view``, the soup can from above by
    default."""
    view = soup_view() if view is None else view
    return steingrasp.plan(
        view.points,
        method=method,
        table_z=view.table_z,
        viewpoint=view.camera_pose[:3, 3],
        iterations=10,
        particles=4,
        seed=2,
        **extra,
    )


def pose_set(g) -> list:
    """The grasps' poses as a sorted list, to compare pools regardless of their order."""
    return sorted(map(tuple, np.round(g.poses.reshape(len(g), -1), 12)))


@needs_model
def test_fallback_adds_as_icp_grasps_only_when_no_particle_is_free():
    plain = small_plan("hybrid")
    assert plain.collision_free.any()
    same = small_plan("hybrid+fallback")
    assert np.array_equal(same.poses, plain.poses) and same.timing_s["fallback_s"] == 0.0
    # A clearance no grasp can keep: nothing is free, so AS-ICP's 7 x 4 grasps join the pool.
    pooled = small_plan("hybrid+fallback", object_clearance=1.0)
    assert len(pooled) == 4 + 7 * 4 and not pooled.collision_free.any()
    assert pooled.timing_s["fallback_s"] > 0 and np.all(np.diff(pooled.energies) >= 0)


def gate_inputs(**over) -> dict:
    """Three grasps that pass the rerank gate, with ``over`` replacing fields."""
    d = {
        "poses": np.tile([0.0, 0, 0, 1, 0, 0, 0], (3, 1)),
        "table_clearance": np.full(3, 0.01),
        "object_clearance": np.full(3, 0.002),
        "occluded_depth": np.full(3, -np.inf),
    }
    return {**d, **over}


def test_rerank_gate_tolerates_shallow_contact_but_not_the_table():
    from steingrasp.methods.ordering import RERANK_OBJECT_TOLERANCE as TOL
    from steingrasp.methods.ordering import RERANK_OCCLUSION_TOLERANCE as OCC
    from steingrasp.methods.ordering import rerank_gate

    assert rerank_gate(gate_inputs()).all()
    oc = np.array([-0.5 * TOL, -2 * TOL, 0.0])
    assert rerank_gate(gate_inputs(object_clearance=oc)).tolist() == [True, False, True]
    tc = np.array([0.01, -0.001, 0.0])
    assert rerank_gate(gate_inputs(table_clearance=tc)).tolist() == [True, False, False]
    assert not rerank_gate(gate_inputs(), table_clearance=0.02).any()  # a plan's own clearance
    occ = np.array([0.5 * OCC, 2 * OCC, np.nan])  # NaN (nothing seen on the ray) passes
    assert rerank_gate(gate_inputs(occluded_depth=occ)).tolist() == [True, False, True]
    poses = gate_inputs()["poses"].copy()
    poses[2, 0] = np.nan
    assert rerank_gate(gate_inputs(poses=poses)).tolist() == [True, True, False]


def test_rerank_orders_gated_grasps_first_by_the_weighted_energies():
    from steingrasp.methods.ordering import by_ensemble, rerank_gate

    def _rerank(result, energies, weights):
        return by_ensemble(result, energies, weights, rerank_gate(result))

    result = gate_inputs(object_clearance=np.array([0.002, -1.0, 0.002]), index=np.arange(3))
    plan_e, other_e = np.array([0.0, -5.0, 1.0]), np.array([1.0, -5.0, 0.0])
    # Equal weights tie 0 and 2; a heavier second model puts 2 first; 1 fails the gate.
    heavy = _rerank(dict(result), [plan_e, other_e], [1.0, 3.0])
    assert heavy["index"].tolist() == [2, 0, 1]
    assert heavy["energy"].tolist() == [1.0, 0.0, -5.0]  # the plan model's energies
    assert heavy["score"][2] == 0.0 and heavy["score"][0] > heavy["score"][1] > 0.0
    light = _rerank(dict(result), [plan_e, other_e], [1.0, 0.2])
    assert light["index"].tolist() == [0, 2, 1]


@needs_model
def test_rerank_reorders_the_pool_of_hybrid_fallback():
    for extra in ({}, {"object_clearance": 1.0}):  # without and with AS-ICP's grasps
        base = small_plan("hybrid+fallback", **extra)
        re = small_plan("hybrid+rerank", **extra)
        assert pose_set(re) == pose_set(base) and re.timing_s["rerank_s"] > 0
    with pytest.raises(ValueError, match="weight of ycb_group must be finite"):
        small_plan("hybrid+rerank", rerank_models=[("ycb_group", -1.0)])
    with pytest.raises(ValueError, match="at least one model"):
        small_plan("hybrid+rerank", rerank_models=[])
    with pytest.raises(ValueError, match="pairs"):
        small_plan("hybrid+rerank", rerank_models=["ycb_group"])


@needs_model
def test_rerank3_orders_the_same_pool_by_three_models():
    from steingrasp.methods.models import get_core_model
    from steingrasp.methods.ordering import norm01
    from steingrasp.methods.rerank import RERANK3_MODELS

    # From the side nothing ends free, so AS-ICP's grasps join: a pool of 32, 8 through the gate.
    view = soup_side_view()
    three, two = small_plan("hybrid+rerank3", view), small_plan("hybrid+rerank", view)
    # Same seed, same particles: the same pool, and the third model changes its order.
    assert pose_set(three) == pose_set(two) and len(three) > 4
    assert not np.array_equal(three.poses, two.poses)
    # The order is the one of the three models' energies, computed here from the models: the
    # gated grasps (score > 0) first, each part by the weighted mean of the min-max normalised
    # energies of the plan's model (three.energies) and RERANK3_MODELS.
    cloud = steingrasp.planning.prepare_cloud(view.points)
    tq = np.hstack(steingrasp.grasps.tq_from_pose(three.poses))
    energies = [three.energies]
    energies += [get_core_model(m)[0].energy(cloud, tq, three.widths) for m, _ in RERANK3_MODELS]
    weights = [1.0] + [w for _, w in RERANK3_MODELS]
    mean = sum(w * norm01(e) for w, e in zip(weights, energies, strict=True)) / sum(weights)
    gated = int((three.scores > 0).sum())
    assert 2 <= gated < len(three)
    assert np.all(np.diff(mean[:gated]) >= -1e-9) and np.all(np.diff(mean[gated:]) >= -1e-9)
    np.testing.assert_allclose(three.scores[:gated], 1.0 - mean[:gated], atol=1e-9)


def _torch_costs(tq, cloud, tcp, width):
    """The costs of ``hybrid+cost`` written with torch: the autograd reference."""
    from steingrasp.ebm.model import quat_to_matrix
    from steingrasp.methods import hybrid as h

    x = torch.as_tensor(tq, dtype=torch.float64).requires_grad_(True)
    rot = quat_to_matrix(x[:, 3:])
    partial = torch.relu(rot[:, 2, 2] - h.PARTIAL_ERROR_ONSET) ** 2
    pts = torch.as_tensor(cloud, dtype=torch.float64)
    local = torch.einsum("jik,jni->jnk", rot, pts[None] - x[:, None, :3]) - torch.as_tensor(tcp)
    half = torch.tensor([0.01, width / 2, 0.02], dtype=torch.float64)
    inside = torch.sigmoid((half - local.abs()) / 0.002).prod(dim=2)
    total = h.PARTIAL_ERROR_WEIGHT * partial - h.POINT_IN_GRASP_WEIGHT * inside.mean(dim=1)
    (g,) = torch.autograd.grad(total.sum(), x)
    return g.numpy()


def test_cost_gradients_match_autograd():
    from steingrasp.methods.hybrid import cost_gradients

    gripper = load_gripper("franka_panda")
    rng = np.random.default_rng(0)
    cloud = rng.normal(0.0, 0.02, (300, 3)) + [0.0, 0.0, 0.05]
    t = rng.normal(0.0, 0.02, (6, 3)) + [0.0, 0.0, 0.05 - 0.1034]
    q = rng.normal(size=(6, 4)) * [1.0, 0.3, 0.3, 0.3] + [2.0, 0.0, 0.0, 0.0]
    q[0] = [0.0, 1.0, 0.0, 0.0]  # pointing up: PartialError active
    q[1] *= 1.7  # unnormalised
    tq = np.hstack([t, q])
    tcp = np.asarray(gripper.tcp, float)
    ours = cost_gradients(tq, cloud, gripper, 0.08)
    reference = _torch_costs(tq, cloud, tcp, 0.08)
    assert np.abs(reference).max() > 1e-3  # the test point is not a flat spot
    np.testing.assert_allclose(ours, reference, rtol=1e-9, atol=1e-12)


def test_the_enclosing_key_puts_grasps_that_close_on_points_first_among_the_free_ones():
    from steingrasp.methods.ordering import by_ensemble, encloses_points

    result = {
        "index": np.arange(4),
        "collision_free": np.array([True, True, False, True]),
        "points_in_grasp": np.array([0, 5, 9, 1]),
    }
    energies = [np.array([0.0, 1.0, -1.0, 2.0])]  # the empty grasp 0 has the best energy
    plain = by_ensemble(result, energies, [1.0], result["collision_free"])
    assert list(plain["index"]) == [0, 1, 3, 2]
    keyed = by_ensemble(result, energies, [1.0], result["collision_free"], encloses_points(result))
    assert list(keyed["index"]) == [1, 3, 0, 2]  # free and enclosing, free, then in collision
    assert list(encloses_points(result, min_points=6)) == [False, False, True, False]


def test_the_default_takes_the_enclosing_key_as_a_parameter():
    import steingrasp
    from steingrasp.methods.rerank import ENCLOSING_FIRST

    cloud = np.random.default_rng(3).uniform([-0.02, -0.03, 0.0], [0.02, 0.03, 0.08], (300, 3))
    kw = {"particles": 2, "iterations": 2, "seed": 0, "threads": 1}
    default = steingrasp.plan(cloud, **kw)
    same = steingrasp.plan(cloud, enclosing_first=ENCLOSING_FIRST, **kw)
    keyed = steingrasp.plan(cloud, enclosing_first=not ENCLOSING_FIRST, **kw)
    assert np.array_equal(default.poses, same.poses)
    assert len(keyed) == len(default)
