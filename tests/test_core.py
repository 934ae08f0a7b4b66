"""Tests for the Rust bindings ``steingrasp._core``: gripper model, costs, gradients, checks."""

from __future__ import annotations

import json
import shutil

import gripper_geometry as geo
import numpy as np
import pytest
from steingrasp import _core
from steingrasp.grasps import pose_from_tq, tq_from_pose
from steingrasp.views import look_at

PRESHAPES = [0.01, 0.021667, 0.033333, 0.045, 0.056667, 0.068333, 0.08]
IDENTITY = np.array([[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]])


def tangent_directions(q: np.ndarray, rng) -> np.ndarray:
    """Random unit directions in the tangent plane of each unit quaternion row of ``q``."""
    u = rng.normal(size=q.shape)
    u -= np.einsum("ij,ij->i", u, q)[:, None] * q
    return u / np.linalg.norm(u, axis=1, keepdims=True)


def states_of(poses: np.ndarray) -> np.ndarray:
    t, q = tq_from_pose(poses)
    return np.hstack([t, q])


@pytest.fixture(scope="module")
def grasp_states(mustard_cloud) -> np.ndarray:
    """The 6 best poses of a short plan on the mustard cloud, as (m, 7) states."""
    import steingrasp

    gs = steingrasp.plan(
        mustard_cloud, method="as-icp", particles=3, iterations=30, seed=4, threads=2
    )
    return states_of(gs.poses[:6])


# -------------------------------------------------------------------------------------------
# gripper model


def test_gripper_loads_with_its_preshapes(gripper, gripper_json):
    d = json.loads(gripper_json.read_text())
    assert gripper.name == "franka_panda"
    assert len(gripper.widths) == 7
    np.testing.assert_allclose(gripper.widths, PRESHAPES, atol=1e-9)
    np.testing.assert_allclose(gripper.widths, d["preshapes"], atol=0)
    assert min(gripper.widths) == pytest.approx(0.01)
    assert max(gripper.widths) == pytest.approx(0.08) == gripper.max_width
    assert np.all(np.diff(gripper.widths) > 0)
    np.testing.assert_allclose(gripper.tcp, [0.0, 0.0, 0.1029])
    np.testing.assert_allclose(gripper.closing_axis, [0.0, 1.0, 0.0])


def test_gripper_grid_cache(gripper_json, tmp_path):
    d = json.loads(gripper_json.read_text())
    d["sdf"]["resolution"] = 0.01  # coarse: quick to build
    path = tmp_path / "gripper.json"
    path.write_text(json.dumps(d))
    cache = tmp_path / "cache" / "sdf.bin"
    g = _core.Gripper(str(path), str(cache))
    assert g.widths == pytest.approx(PRESHAPES) and not g.sdf_from_cache
    assert cache.is_file()
    again = _core.Gripper(str(path), str(cache))
    assert again.sdf_from_cache
    pts = np.random.default_rng(0).uniform(-0.05, 0.12, (500, 3))
    np.testing.assert_array_equal(g.signed_distance(pts, 2)[0], again.signed_distance(pts, 2)[0])
    # a cache of another description is not used
    d["sdf"]["padding"] = 0.03
    path.write_text(json.dumps(d))
    assert not _core.Gripper(str(path), str(cache)).sdf_from_cache


@pytest.mark.parametrize("index", range(7))
def test_hull_vertices_match_the_description(gripper, index):
    ours = np.concatenate(geo.part_vertices(PRESHAPES[index]))
    hv = gripper.hull_vertices(index)
    assert hv.ndim == 2 and hv.shape[1] == 3
    np.testing.assert_allclose(hv.min(axis=0), ours.min(axis=0), atol=1e-9)
    np.testing.assert_allclose(hv.max(axis=0), ours.max(axis=0), atol=1e-9)
    # every Rust hull vertex is on or inside our convex parts
    assert geo.penetration(hv, np.eye(4), PRESHAPES[index]).min() > -1e-9


def test_inner_surface_opens_with_the_preshape(gripper):
    spans = []
    for i in range(7):
        s = gripper.inner_surface(i)
        assert s.shape[1] == 3 and len(s) > 20
        spans.append(np.ptp(s[:, 1]))
    # the finger pads move apart by the difference of the openings
    assert spans[-1] - spans[0] == pytest.approx(PRESHAPES[-1] - PRESHAPES[0], abs=1e-6)


def _probe_points(index: int, n: int, seed: int) -> np.ndarray:
    v = np.concatenate(geo.part_vertices(PRESHAPES[index]))
    lo, hi = v.min(axis=0) - 0.01, v.max(axis=0) + 0.01
    return np.random.default_rng(seed).uniform(lo, hi, (n, 3))


@pytest.mark.parametrize("index", [0, 3, 6])
def test_signed_distance_grid_vs_exact(gripper, index):
    pts = _probe_points(index, 30_000, index)
    exact = gripper.exact_signed_distance(pts, index)
    grid, grad = gripper.signed_distance(pts, index)
    assert grid.shape == (len(pts),) and grad.shape == (len(pts), 3)
    near = np.abs(exact) < 0.005
    assert near.sum() > 1000
    assert np.abs(grid - exact)[near].max() < 1.5e-3
    inside, outside = exact < -0.002, exact > 0.002
    assert inside.sum() > 500 and outside.sum() > 500
    assert np.all(grid[inside] < 0)
    assert np.all(grid[outside] > 0)
    # gradient of a distance field: close to unit length near the surface
    g = np.linalg.norm(grad[near & (exact > 0.001)], axis=1)
    assert np.median(g) == pytest.approx(1.0, abs=0.1)


@pytest.mark.parametrize("index", [0, 4, 6])
def test_signed_distance_sign_agrees_with_numpy_model(gripper, index):
    pts = _probe_points(index, 20_000, 100 + index)
    pen = geo.penetration(pts, np.eye(4), PRESHAPES[index])
    grid, _ = gripper.signed_distance(pts, index)
    exact = gripper.exact_signed_distance(pts, index)
    deep, far = pen > 0.002, pen < -0.002
    assert deep.sum() > 500 and far.sum() > 500
    assert np.all(grid[deep] < 0) and np.all(exact[deep] < 0)
    assert np.all(grid[far] > 0) and np.all(exact[far] > 0)
    # inside, both are the depth to the nearest face of the deepest part
    inside = exact < 0
    np.testing.assert_allclose(-exact[inside], pen[inside], atol=1e-9)


def test_numpy_model_moves_with_the_pose(gripper):
    pts = _probe_points(3, 5000, 7)
    pose = pose_from_tq([0.1, -0.2, 0.3], [0.3, 0.5, -0.2, 0.7])
    world = pts @ pose[:3, :3].T + pose[:3, 3]
    np.testing.assert_allclose(
        geo.penetration(world, pose, PRESHAPES[3]),
        geo.penetration(pts, np.eye(4), PRESHAPES[3]),
        atol=1e-12,
    )
    hv = gripper.hull_vertices(3)
    assert geo.lowest_z(pose, PRESHAPES[3]) == pytest.approx(
        (hv @ pose[:3, :3].T + pose[:3, 3])[:, 2].min(), abs=1e-12
    )


# -------------------------------------------------------------------------------------------
# gradients


@pytest.mark.parametrize("preshape", [1, 4])
def test_matching_cost_gradient_in_t(gripper, mustard_cloud, grasp_states, preshape):
    cost, grad = _core.matching_cost(mustard_cloud, gripper, preshape, grasp_states)
    assert cost.shape == (len(grasp_states),) and grad.shape == (len(grasp_states), 7)
    assert np.all(cost < 4.0)  # something is matched: (cutoff / L)^2 = 4 is the worst
    assert np.all(np.linalg.norm(grad[:, :3], axis=1) > 1.0)
    h = 1e-7
    for k in range(3):
        plus, minus = grasp_states.copy(), grasp_states.copy()
        plus[:, k] += h
        minus[:, k] -= h
        fd = (
            _core.matching_cost(mustard_cloud, gripper, preshape, plus)[0]
            - _core.matching_cost(mustard_cloud, gripper, preshape, minus)[0]
        ) / (2 * h)
        np.testing.assert_allclose(grad[:, k], fd, rtol=1e-4, atol=1e-4)


@pytest.mark.parametrize("preshape", [1, 4])
def test_matching_cost_gradient_in_q(gripper, mustard_cloud, grasp_states, preshape):
    _, grad = _core.matching_cost(mustard_cloud, gripper, preshape, grasp_states)
    rng = np.random.default_rng(preshape)
    q = grasp_states[:, 3:]
    h = 1e-6
    for _ in range(3):
        u = tangent_directions(q, rng)
        plus, minus = grasp_states.copy(), grasp_states.copy()
        plus[:, 3:] += h * u
        minus[:, 3:] -= h * u
        fd = (
            _core.matching_cost(mustard_cloud, gripper, preshape, plus)[0]
            - _core.matching_cost(mustard_cloud, gripper, preshape, minus)[0]
        ) / (2 * h)
        analytic = np.einsum("ij,ij->i", grad[:, 3:], u)
        assert np.abs(fd).max() > 0.1
        np.testing.assert_allclose(analytic, fd, rtol=1e-4, atol=1e-5)


@pytest.fixture(scope="module")
def colliding_states(grasp_states, mustard_cloud) -> np.ndarray:
    """Planned poses pushed 5 cm along their approach axis, kept if they hit the object."""
    poses = pose_from_tq(grasp_states[:, :3], grasp_states[:, 3:])
    out = grasp_states.copy()
    out[:, :3] += 0.05 * poses[:, :3, 2]
    hit = [
        geo.penetration(mustard_cloud, pose_from_tq(s[:3], s[3:]), PRESHAPES[3]).max() > 0.003
        for s in out
    ]
    assert sum(hit) >= 3
    return out[hit]


@pytest.mark.parametrize("table", [False, True])
def test_collision_gradient(gripper, mustard_cloud, colliding_states, table):
    table_z = float(mustard_cloud[:, 2].min()) + 0.05 if table else None
    pre = 3

    def penalty(states):
        return _core.collision(mustard_cloud, gripper, pre, states, table_z=table_z)[0]

    pen, grad, obj, tab = _core.collision(
        mustard_cloud, gripper, pre, colliding_states, table_z=table_z
    )
    assert np.all(pen > 0) and np.all(obj < 0)
    if table:
        assert np.sum(tab < 0.004) >= 2  # the table term is active
    else:
        assert np.all(np.isinf(tab))
    h = 1e-8
    for k in range(3):
        plus, minus = colliding_states.copy(), colliding_states.copy()
        plus[:, k] += h
        minus[:, k] -= h
        fd = (penalty(plus) - penalty(minus)) / (2 * h)
        np.testing.assert_allclose(grad[:, k], fd, rtol=1e-5, atol=1e-6)
    rng = np.random.default_rng(11)
    for _ in range(3):
        u = tangent_directions(colliding_states[:, 3:], rng)
        plus, minus = colliding_states.copy(), colliding_states.copy()
        plus[:, 3:] += h * u
        minus[:, 3:] -= h * u
        fd = (penalty(plus) - penalty(minus)) / (2 * h)
        analytic = np.einsum("ij,ij->i", grad[:, 3:], u)
        np.testing.assert_allclose(analytic, fd, rtol=1e-5, atol=1e-6)


def test_collision_clearances_agree_with_numpy_model(gripper, mustard_cloud, colliding_states):
    pre = 3
    table_z = float(mustard_cloud[:, 2].min())
    _, _, obj, tab = _core.collision(mustard_cloud, gripper, pre, colliding_states, table_z=table_z)
    for i, s in enumerate(colliding_states):
        pose = pose_from_tq(s[:3], s[3:])
        deepest = geo.penetration(mustard_cloud, pose, PRESHAPES[pre]).max()
        assert deepest > 0.002
        assert obj[i] == pytest.approx(-deepest, abs=1.5e-3)
        assert tab[i] == pytest.approx(geo.lowest_z(pose, PRESHAPES[pre]) - table_z, abs=1e-9)


def test_collision_margin_zero_without_contact(gripper, mustard_cloud):
    far = IDENTITY.copy()
    far[0, :3] = [1.0, 1.0, 1.0]
    pen, grad, obj, tab = _core.collision(mustard_cloud, gripper, 0, far, table_z=0.0)
    assert pen[0] == 0.0 and np.all(grad == 0.0)
    assert obj[0] == np.inf or obj[0] > 0.5
    assert tab[0] > 0.9


# -------------------------------------------------------------------------------------------
# SVGD, downsampling, rendering


def test_svgd_two_particles_repel():
    q = [1.0, 0.0, 0.0, 0.0]
    particles = np.array([[0.0, 0.0, 0.0, *q], [0.01, 0.0, 0.0, *q]])
    phi = _core.svgd_direction(particles, np.zeros((2, 7)), bandwidth_t=0.02, h_q=1.0)
    assert phi.shape == (2, 7)
    assert phi[0, 0] < 0 < phi[1, 0]
    assert phi[0, 0] == pytest.approx(-phi[1, 0])
    np.testing.assert_allclose(phi[:, 1:], 0.0, atol=1e-15)


def test_svgd_score_term_scales_with_gamma():
    rng = np.random.default_rng(0)
    q = rng.normal(size=(4, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    particles = np.hstack([rng.normal(0, 0.01, (4, 3)), q])
    scores = rng.normal(size=(4, 7))
    rep = _core.svgd_direction(particles, np.zeros((4, 7)), h_q=0.5)
    off = _core.svgd_direction(particles, scores, h_q=0.5, gamma=0.0)
    half = _core.svgd_direction(particles, scores, h_q=0.5, gamma=0.5)
    full = _core.svgd_direction(particles, scores, h_q=0.5, gamma=1.0)
    np.testing.assert_allclose(off, rep, atol=1e-12)
    np.testing.assert_allclose(full - rep, 2 * (half - rep), atol=1e-9)
    assert np.abs(full - rep).max() > 1e-3
    # the quaternion part is tangent to each particle's q
    np.testing.assert_allclose(np.einsum("ij,ij->i", full[:, 3:], q), 0.0, atol=1e-12)


def test_voxel_downsample_bounds_and_centroids():
    rng = np.random.default_rng(3)
    pts = rng.uniform(-0.05, 0.05, (5000, 3))
    voxel = 0.01
    out = _core.voxel_downsample(pts, voxel)
    keys = np.floor(pts / voxel).astype(np.int64)
    uniq, inverse = np.unique(keys, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    assert out.shape == (len(uniq), 3) and len(out) <= len(pts)
    assert np.all(out >= pts.min(axis=0) - 1e-12) and np.all(out <= pts.max(axis=0) + 1e-12)
    # one point per occupied voxel, each the centroid of its voxel, lexicographic order
    expected = np.stack([pts[inverse == i].mean(axis=0) for i in range(len(uniq))])
    np.testing.assert_allclose(out, expected, atol=1e-12)
    assert np.array_equal(np.floor(out / voxel).astype(np.int64), uniq)
    one = _core.voxel_downsample(pts, 1.0)
    assert len(one) <= 8
    assert len(_core.voxel_downsample(pts, 1e-6)) == len(pts)


def test_render_depth_box_sees_only_visible_faces():
    import trimesh

    box = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    cam = look_at(np.array([-3.0, 0.3, 2.0]), np.zeros(3))
    pts = _core.render_depth(
        np.asarray(box.vertices, float), np.asarray(box.faces, np.int64), cam, 64, 48
    )
    assert len(pts) > 100
    assert np.all(np.abs(pts) <= 0.5 + 1e-9)
    front = np.abs(pts[:, 0] + 0.5) < 1e-9
    top = np.abs(pts[:, 2] - 0.5) < 1e-9
    assert np.all(front | top)
    assert front.sum() > 20 and top.sum() > 20
    # all points face the camera and lie within its depth range
    depth = (pts - cam[:3, 3]) @ cam[:3, 2]
    assert np.all(depth > 0) and np.all(depth < 5.0)
    far = _core.render_depth(
        np.asarray(box.vertices, float),
        np.asarray(box.faces, np.int64),
        cam,
        64,
        48,
        max_depth=1.0,
    )
    assert len(far) == 0


def test_annealing_schedule():
    assert _core.annealing(99, 100) == 1.0
    assert _core.annealing(0, 100) < 1e-9
    assert _core.annealing(9, 100) == pytest.approx(1.0)
    assert _core.annealing(10, 100) < 1e-9


# -------------------------------------------------------------------------------------------
# bad inputs: ValueError naming the argument, never a crash or another exception type

GOOD = np.random.default_rng(0).uniform(-0.05, 0.05, (200, 3))
BOX = (
    np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float),
    np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]], np.int64),
)


def _bad_cases():
    nan = GOOD.copy()
    nan[5, 1] = np.nan
    inf = GOOD.copy()
    inf[7, 2] = np.inf
    empty = np.zeros((0, 3))
    zero_q = IDENTITY.copy()
    zero_q[0, 3] = 0.0
    pair = np.vstack([IDENTITY, IDENTITY])

    def sd(pts, pre=0):
        return lambda g: g.signed_distance(pts, pre)

    def mc(cloud=GOOD, poses=IDENTITY, pre=0, **kw):
        return lambda g: _core.matching_cost(cloud, g, pre, poses, **kw)

    def col(cloud=GOOD, poses=IDENTITY, pre=0, **kw):
        return lambda g: _core.collision(cloud, g, pre, poses, **kw)

    def plan(params=None, **kw):
        return lambda g: _core.plan_as_icp(GOOD, g, params=params, **kw)

    def finish(pre):
        return lambda g: _core.SteinIcp(
            GOOD, g, [0], params={"particles": 2, "iterations": 1}
        ).finish(pre)

    def case(label, call, name):
        return pytest.param(call, name, id=label)

    return [
        case("sd-n2", sd(np.zeros((5, 2))), "points_local"),
        case("sd-n31", sd(np.zeros((5, 3, 1))), "points_local"),
        case("sd-1d", sd(np.zeros(3)), "points_local"),
        case("sd-nan", sd(nan), "points_local"),
        case("sd-inf", sd(inf), "points_local"),
        case("sd-empty", sd(empty), "points_local"),
        case("sd-preshape", sd(GOOD, 7), "preshape"),
        case("sd-preshape-neg", sd(GOOD, -1), "preshape"),
        case("exact-preshape", lambda g: g.exact_signed_distance(GOOD, 99), "preshape"),
        case("inner-preshape", lambda g: g.inner_surface(7), "preshape"),
        case("hull-preshape", lambda g: g.hull_vertices(7), "preshape"),
        case("mc-cloud-n2", mc(cloud=np.zeros((5, 2))), "cloud"),
        case("mc-cloud-empty", mc(cloud=empty), "cloud"),
        case("mc-cloud-nan", mc(cloud=nan), "cloud"),
        case("mc-poses-6", mc(poses=np.zeros((1, 6))), "poses"),
        case("mc-zero-q", mc(poses=zero_q), "poses"),
        case("mc-poses-nan", mc(poses=np.full((1, 7), np.nan)), "poses"),
        case("mc-preshape", mc(pre=7), "preshape"),
        case("mc-cutoff-0", mc(cutoff=0.0), "cutoff"),
        case("mc-length-nan", mc(length_scale=np.nan), "length_scale"),
        case("col-cloud-inf", col(cloud=inf), "cloud"),
        case("col-zero-q", col(poses=zero_q), "poses"),
        case("col-preshape", col(pre=7), "preshape"),
        case("col-table-nan", col(table_z=np.nan), "table_z"),
        case("svgd-scores", lambda g: _core.svgd_direction(pair, np.zeros((3, 7))), "scores"),
        case("svgd-zero-q", lambda g: _core.svgd_direction(zero_q, np.zeros((1, 7))), "particles"),
        case(
            "svgd-bandwidth",
            lambda g: _core.svgd_direction(pair, np.zeros((2, 7)), bandwidth_t=0.0),
            "bandwidth_t",
        ),
        case("voxel-0", lambda g: _core.voxel_downsample(GOOD, 0.0), "voxel"),
        case("voxel-nan", lambda g: _core.voxel_downsample(GOOD, np.nan), "voxel"),
        case("voxel-empty", lambda g: _core.voxel_downsample(empty, 0.01), "points"),
        case("plan-unknown-param", plan({"bogus": 1}), "bogus"),
        case("plan-negative-particles", plan({"particles": -3}), "particles"),
        case("plan-zero-particles", plan({"particles": 0}), "particles"),
        case("plan-float-iterations", plan({"iterations": 2.5}), "iterations"),
        case("plan-negative-seed", plan({"seed": -1}), "seed"),
        case("plan-nan-lr", plan({"learning_rate": np.nan}), "learning_rate"),
        case("plan-threads-0", plan({"particles": 2, "iterations": 1}, threads=0), "threads"),
        case(
            "plan-threads-neg",
            plan({"particles": 2, "iterations": 1}, threads=-1),
            "threads",
        ),
        case("plan-table-nan", plan({"particles": 2}, table_z=np.nan), "table_z"),
        case("plan-cloud-empty", lambda g: _core.plan_as_icp(empty, g), "cloud"),
        case("icp-no-preshapes", lambda g: _core.SteinIcp(GOOD, g, []), "preshape"),
        case("icp-bad-preshape", lambda g: _core.SteinIcp(GOOD, g, [0, 9]), "preshape"),
        case("finish-empty", finish([]), "preshapes"),
        case("finish-bad-preshape", finish([9]), "preshape"),
        case(
            "render-face-index",
            lambda g: _core.render_depth(BOX[0], BOX[1] + 4, np.eye(4), 8, 8),
            "face",
        ),
        case(
            "render-negative-face",
            lambda g: _core.render_depth(BOX[0], -BOX[1], np.eye(4), 8, 8),
            "faces",
        ),
        case(
            "render-pose-shape",
            lambda g: _core.render_depth(BOX[0], BOX[1], np.eye(3), 8, 8),
            "cam_to_world",
        ),
        case(
            "render-pose-scaled",
            lambda g: _core.render_depth(BOX[0], BOX[1], 2 * np.eye(4), 8, 8),
            "orthonormal",
        ),
    ]


@pytest.mark.parametrize(("call", "name"), _bad_cases())
def test_bad_input_raises_value_error(gripper, call, name):
    with pytest.raises(ValueError, match=name):
        call(gripper)


def test_icp_step_rejects_bad_extra_scores(gripper):
    run = _core.SteinIcp(GOOD, gripper, [0, 1], params={"particles": 2, "iterations": 3})
    for extra in (np.zeros((3, 7)), np.zeros((4, 6)), np.full((4, 7), np.nan)):
        with pytest.raises(ValueError, match="extra_score"):
            run.step(extra)
    assert run.iteration == 0
    run.step(np.zeros((4, 7)))
    assert run.iteration == 1 and run.states.shape == (4, 7)


def test_refinement_runs_after_svgd(gripper):
    """``refine_iterations`` (the paper's SGD after SVGD): off by default, run by ``run()`` after
    the SVGD iterations, rejected when negative."""
    assert _core.default_params()["refine_iterations"] == 0
    params = {"particles": 2, "iterations": 3, "seed": 1}
    plain = _core.SteinIcp(GOOD, gripper, [0, 1], params=params)
    refined = _core.SteinIcp(GOOD, gripper, [0, 1], params={**params, "refine_iterations": 4})
    plain.run()
    refined.run()
    assert (plain.iteration, refined.iteration) == (3, 7)
    assert not np.array_equal(plain.states, refined.states)
    with pytest.raises(ValueError, match="refine_iterations"):
        _core.SteinIcp(GOOD, gripper, [0], params={"refine_iterations": -1})


def test_missing_gripper_file(tmp_path):
    # The I/O error's kind picks the exception, not its message's wording.
    with pytest.raises(FileNotFoundError, match="nonexistent"):
        _core.Gripper("/nonexistent.json")
    with pytest.raises(FileNotFoundError, match="nonexistent"):
        _core.Ebm("/nonexistent.safetensors")
    with pytest.raises(OSError) as info:
        _core.Gripper(str(tmp_path))  # a folder: readable name, not a file
    assert not isinstance(info.value, FileNotFoundError)


@pytest.mark.parametrize("fraction", [0.0, 0.001, 0.5, 0.999])
def test_truncated_gripper_file(gripper_json, tmp_path, fraction):
    path = tmp_path / "gripper.json"
    shutil.copy(gripper_json, path)
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * fraction)])
    with pytest.raises(ValueError, match="gripper.json"):
        _core.Gripper(str(path))


@pytest.mark.parametrize(
    "edit",
    [
        lambda d: d.update(format="steingrasp.gripper/0"),
        lambda d: d.update(parts=[]),
        lambda d: d["parts"][1].update(vertices=[[0.0, 0.0, 0.0]]),
        lambda d: d.update(preshapes=[0.01, 0.5]),
        lambda d: d.update(closing_axis=[0.0, 2.0, 0.0]),
        lambda d: d.pop("tcp"),
        lambda d: d["inner_surface"].update(closing_sign=[0]),
    ],
    ids=["format", "no-parts", "flat-part", "too-wide", "axis", "no-tcp", "signs"],
)
def test_invalid_gripper_description(gripper_json, tmp_path, edit):
    d = json.loads(gripper_json.read_text())
    edit(d)
    path = tmp_path / "gripper.json"
    path.write_text(json.dumps(d))
    with pytest.raises(ValueError, match="gripper.json"):
        _core.Gripper(str(path))
