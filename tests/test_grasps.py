"""Tests for steingrasp.grasps: GraspSet, pose helpers and the grasp JSON file."""

from __future__ import annotations

import copy
import json
import math
import os

import numpy as np
import pytest
from steingrasp.grasps import GRASP_FORMAT, GraspSet, pose_from_tq, tq_from_pose


def random_quaternions(rng, n: int) -> np.ndarray:
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def make_grasps(n: int = 5, rng_seed: int = 0, **kwargs) -> GraspSet:
    rng = np.random.default_rng(rng_seed)
    poses = pose_from_tq(rng.uniform(-0.3, 0.3, (n, 3)), random_quaternions(rng, n))
    fields = dict(
        poses=poses,
        widths=rng.uniform(0.0, 0.08, n),
        scores=rng.normal(size=n),
        matching_errors=rng.uniform(0, 0.01, n),
        collision_free=rng.uniform(size=n) > 0.5,
        energies=rng.normal(size=n),
        seed=rng_seed,
        timing_s={"total": 1.25, "icp": 0.5},
        meta={"object": "mug", "params": {"iters": 30}},
    )
    fields.update(kwargs)
    return GraspSet(**fields)


def assert_same(a: GraspSet, b: GraspSet, tol: float = 1e-12) -> None:
    np.testing.assert_allclose(a.poses, b.poses, atol=tol, rtol=0)
    np.testing.assert_allclose(a.widths, b.widths, atol=tol, rtol=0)
    np.testing.assert_allclose(a.scores, b.scores, atol=tol, rtol=0)
    np.testing.assert_allclose(a.matching_errors, b.matching_errors, atol=tol, rtol=0)
    np.testing.assert_array_equal(a.collision_free, b.collision_free)
    np.testing.assert_allclose(a.tcp_local, b.tcp_local, atol=tol, rtol=0)
    if a.energies is None:
        assert b.energies is None
    else:
        np.testing.assert_allclose(a.energies, b.energies, atol=tol, rtol=0)
    for name in ("gripper", "method", "seed", "frame", "timing_s", "meta"):
        assert getattr(a, name) == getattr(b, name), name


# --------------------------------------------------------------------------------------------
# pose helpers


def test_pose_quaternion_round_trip():
    rng = np.random.default_rng(1)
    t, q = rng.normal(size=(200, 3)), random_quaternions(rng, 200)
    poses = pose_from_tq(t, q)
    assert poses.shape == (200, 4, 4)
    r = poses[:, :3, :3]
    np.testing.assert_allclose(
        r.transpose(0, 2, 1) @ r, np.broadcast_to(np.eye(3), r.shape), atol=1e-12
    )
    np.testing.assert_allclose(np.linalg.det(r), 1.0, atol=1e-12)
    t2, q2 = tq_from_pose(poses)
    np.testing.assert_allclose(t2, t, atol=1e-15)
    assert np.all(q2[:, 0] >= 0)
    np.testing.assert_allclose(q2, q * np.sign(q[:, :1]), atol=1e-12)  # q and -q: same rotation
    np.testing.assert_allclose(pose_from_tq(t2, q2), poses, atol=1e-12)


def test_quaternion_convention_is_wxyz():
    pose = pose_from_tq([1.0, 2.0, 3.0], [math.cos(math.pi / 4), math.sin(math.pi / 4), 0, 0])
    np.testing.assert_allclose(pose[:3, :3], rot_x(math.pi / 2), atol=1e-15)
    np.testing.assert_allclose(pose[:3, 3], [1, 2, 3])
    # Unnormalised input is normalised.
    np.testing.assert_allclose(pose_from_tq([0, 0, 0], [2.0, 0, 0, 0]), np.eye(4))


@pytest.mark.parametrize(
    "q",
    [
        [1, 0, 0, 0],
        [0, 1, 0, 0],  # 180 deg about x: each Shepperd branch in turn
        [0, 0, 1, 0],
        [0, 0, 0, 1],
        [1e-9, 0.6, 0.8, 0],
        [-0.5, 0.5, -0.5, 0.5],  # w < 0 must come back flipped
    ],
)
def test_tq_from_pose_all_branches(q):
    q = np.array(q, dtype=float)
    q /= np.linalg.norm(q)
    _, q2 = tq_from_pose(pose_from_tq(np.zeros(3), q))
    expected = -q if q[0] < 0 else q
    np.testing.assert_allclose(q2, expected, atol=1e-12)


def test_pose_helpers_reject_bad_input():
    with pytest.raises(ValueError, match="q"):
        pose_from_tq(np.zeros((2, 3)), np.zeros((2, 4)))
    with pytest.raises(ValueError, match=r"\(2, 4\)"):
        pose_from_tq(np.zeros((2, 3)), np.ones((3, 4)))
    with pytest.raises(ValueError, match=r"\(n, 4, 4\)"):
        tq_from_pose(np.zeros((2, 3, 3)))


# --------------------------------------------------------------------------------------------
# GraspSet


def test_tcp_of_rotated_pose():
    pose = np.eye(4)
    pose[:3, :3] = rot_x(math.pi / 2)  # hand +z (approach) points along world -y
    pose[:3, 3] = [0.1, 0.2, 0.3]
    gs = GraspSet(pose[None], [0.04], [1.0], [np.nan], np.array([True]))
    np.testing.assert_allclose(gs.tcp, [[0.1, 0.2 - 0.1029, 0.3]], atol=1e-15)
    np.testing.assert_allclose(gs.approach, [[0, -1, 0]], atol=1e-15)
    np.testing.assert_allclose(gs.positions, [[0.1, 0.2, 0.3]])
    s = math.sin(math.pi / 4)
    np.testing.assert_allclose(gs.quaternions, [[s, s, 0, 0]], atol=1e-15)


def test_defaults_and_properties():
    gs = make_grasps(4)
    assert len(gs) == 4
    assert gs.gripper == "franka_panda" and gs.method == "as-icp" and gs.frame == "world"
    np.testing.assert_array_equal(gs.tcp_local, [0, 0, 0.1029])
    assert gs.tcp.shape == gs.positions.shape == gs.approach.shape == (4, 3)
    assert gs.quaternions.shape == (4, 4) and np.all(gs.quaternions[:, 0] >= 0)
    np.testing.assert_allclose(np.linalg.norm(gs.approach, axis=1), 1.0)
    np.testing.assert_allclose(gs.tcp, gs.positions + 0.1029 * gs.approach, atol=1e-15)


def test_indexing_and_sorting():
    gs = make_grasps(6, scores=np.array([0.1, 3.0, -1.0, 2.0, 3.0, 0.5]))
    order = [1, 4, 3, 5, 0, 2]  # descending, ties (1 and 4) keep their order
    best = gs.sorted_by_score()
    np.testing.assert_array_equal(best.scores, gs.scores[order])
    np.testing.assert_array_equal(best.poses, gs.poses[order])
    np.testing.assert_array_equal(best.energies, gs.energies[order])
    # top(k) keeps the set's own (best-first) order; it does not re-sort.
    top = gs.top(2)
    assert len(top) == 2 and list(top.scores) == [0.1, 3.0]
    np.testing.assert_array_equal(top.widths, gs.widths[[0, 1]])
    assert list(best.top(2).scores) == [3.0, 3.0]
    assert len(gs.top(100)) == 6 and len(gs.top(0)) == 0

    one = gs[-1]
    assert isinstance(one, GraspSet) and len(one) == 1
    np.testing.assert_array_equal(one.poses[0], gs.poses[5])
    assert len(gs[1:4]) == 3
    np.testing.assert_array_equal(gs[np.array([5, 0])].scores, gs.scores[[5, 0]])
    mask = gs.scores > 1
    np.testing.assert_array_equal(gs[mask].collision_free, gs.collision_free[mask])
    assert gs[[2]].meta == gs.meta and gs[[2]].meta is not gs.meta
    with pytest.raises(IndexError):
        gs[6]
    with pytest.raises(ValueError, match="k"):
        gs.top(-1)


@pytest.mark.parametrize(
    ("change", "field_name"),
    [
        ({"widths": np.zeros(4)}, "widths"),
        ({"widths": -np.ones(5)}, "widths"),
        ({"scores": np.array([0, 1, np.nan, 2, 3.0])}, "scores"),
        ({"matching_errors": np.array([0, 1, np.inf, 2, 3.0])}, "matching_errors"),
        ({"collision_free": np.ones(5)}, "collision_free"),
        ({"collision_free": np.ones(4, dtype=bool)}, "collision_free"),
        ({"energies": np.zeros(6)}, "energies"),
        ({"poses": np.zeros((5, 3, 4))}, "poses"),
        ({"tcp_local": np.zeros(2)}, "tcp_local"),
        ({"gripper": ""}, "gripper"),
        ({"seed": 1.5}, "seed"),
        ({"seed": True}, "seed"),
        ({"timing_s": {"total": "fast"}}, "timing_s"),
        ({"meta": {"x": object()}}, "meta"),
    ],
)
def test_post_init_rejects(change, field_name):
    with pytest.raises(ValueError, match=field_name):
        make_grasps(5, **change)


def test_post_init_rejects_bad_poses():
    good = make_grasps(3).poses
    bad = good.copy()
    bad[1, :3, :3] *= 1.01
    with pytest.raises(ValueError, match=r"poses\[1\].*orthonormal"):
        make_grasps(3, poses=bad)
    bad = good.copy()
    bad[2, 3, 0] = 0.5
    with pytest.raises(ValueError, match=r"poses\[2\].*last row"):
        make_grasps(3, poses=bad)
    bad = good.copy()
    bad[0, :3, 0] *= -1  # orthonormal but a reflection
    with pytest.raises(ValueError, match=r"poses\[0\].*reflection"):
        make_grasps(3, poses=bad)
    bad = good.copy()
    bad[0, 0, 3] = np.nan
    with pytest.raises(ValueError, match=r"poses\[0\]"):
        make_grasps(3, poses=bad)


def test_nan_matching_error_allowed_and_numpy_seed_converted():
    gs = make_grasps(3, matching_errors=np.full(3, np.nan), seed=np.int64(7))
    assert np.isnan(gs.matching_errors).all()
    assert gs.seed == 7 and type(gs.seed) is int


def test_empty_grasp_set_round_trip(tmp_path):
    gs = GraspSet(np.empty((0, 4, 4)), [], [], [], np.empty(0, dtype=bool))
    path = tmp_path / "none.json"
    gs.save(path)
    back = GraspSet.load(path)
    assert len(back) == 0 and back.energies is None
    np.testing.assert_array_equal(back.tcp_local, [0, 0, 0.1029])


# --------------------------------------------------------------------------------------------
# file round trip


def test_file_round_trip(tmp_path):
    gs = make_grasps(8)
    path = tmp_path / "grasps.json"
    gs.save(path)
    assert os.listdir(tmp_path) == ["grasps.json"]  # no leftover temporary file
    back = GraspSet.load(path)
    assert_same(gs, back)
    np.testing.assert_allclose(back.tcp, gs.tcp, atol=1e-12)


def test_file_layout_and_nulls(tmp_path):
    gs = make_grasps(3, energies=None, seed=None)
    gs.matching_errors[1] = np.nan
    path = tmp_path / "g.json"
    gs.save(path)
    text = path.read_text()
    assert "NaN" not in text and text.startswith('{\n  "format"')  # indent=2, standard JSON
    d = json.loads(text)
    assert d["format"] == GRASP_FORMAT == "steingrasp.grasps/1"
    assert set(d) == {
        "format",
        "frame",
        "gripper",
        "method",
        "seed",
        "grasps",
        "timing_s",
        "meta",
    }
    assert d["seed"] is None
    g = d["grasps"][1]
    assert set(g) == {
        "pose",
        "tcp",
        "width",
        "score",
        "matching_error",
        "energy",
        "collision_free",
    }
    assert g["matching_error"] is None and g["energy"] is None
    assert isinstance(g["collision_free"], bool)
    assert np.array(g["pose"]).shape == (4, 4)
    np.testing.assert_allclose(g["pose"], gs.poses[1], atol=0)  # row-major
    np.testing.assert_allclose(g["tcp"], gs.tcp[1], atol=0)

    back = GraspSet.load(path)
    assert back.energies is None and back.seed is None
    assert np.isnan(back.matching_errors[1])
    assert_same(gs, back)


def test_meta_omitted_when_empty():
    d = make_grasps(2, meta={}).to_dict()
    assert "meta" not in d
    assert GraspSet.from_dict(d).meta == {}


def test_custom_tcp_local_recovered():
    gs = make_grasps(4, tcp_local=np.array([0.01, -0.02, 0.2]), gripper="robotiq_2f85")
    back = GraspSet.from_dict(json.loads(json.dumps(gs.to_dict())))
    np.testing.assert_allclose(back.tcp_local, [0.01, -0.02, 0.2], atol=1e-12)
    assert back.gripper == "robotiq_2f85"


def test_save_is_atomic_on_failure(tmp_path, monkeypatch):
    path = tmp_path / "g.json"
    make_grasps(2).save(path)
    before = path.read_bytes()

    def boom(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(os, "fsync", boom)
    with pytest.raises(OSError):
        make_grasps(5, seed=3).save(path)
    assert path.read_bytes() == before
    assert os.listdir(tmp_path) == ["g.json"]


# --------------------------------------------------------------------------------------------
# malformed files


def _good_dict() -> dict:
    return make_grasps(4, energies=None).to_dict()


def _mutations():
    def setter(*keys_and_value):
        *keys, value = keys_and_value

        def apply(d):
            target = d
            for k in keys[:-1]:
                target = target[k]
            target[keys[-1]] = value

        return apply

    def deleter(*keys):
        def apply(d):
            target = d
            for k in keys[:-1]:
                target = target[k]
            del target[keys[-1]]

        return apply

    def scale_rotation(d):
        d["grasps"][3]["pose"][0][0] *= 1.1

    return [
        (setter("format", "steingrasp.grasps/2"), "format"),
        (deleter("format"), "format"),
        (deleter("timing_s"), "timing_s"),
        (deleter("grasps", 1, "collision_free"), "grasp 1.*collision_free"),
        (setter("grasps", 2, "pose", [[1, 0, 0, 0]] * 3), "grasp 2: 'pose' must be a 4x4 list"),
        (setter("grasps", 2, "pose", np.eye(4).ravel().tolist()), "grasp 2: 'pose' must be a 4x4"),
        (setter("grasps", 0, "pose", [[1, 0, 0, 0]] * 3 + [[0, 0, 0, "1"]]), "grasp 0: 'pose'"),
        (scale_rotation, "grasp 3: 'pose'.*orthonormal"),
        (setter("grasps", 0, "tcp", [0, 0]), "grasp 0: 'tcp'"),
        (setter("grasps", 1, "tcp", [9.0, 9.0, 9.0]), "grasp 1: 'tcp' is inconsistent"),
        (setter("grasps", 0, "width", "wide"), "grasp 0: 'width'"),
        (setter("grasps", 0, "score", True), "grasp 0: 'score'"),
        (setter("grasps", 0, "collision_free", 1), "grasp 0: 'collision_free'"),
        (setter("grasps", 0, "energy", "low"), "grasp 0: 'energy'"),
        (setter("grasps", 0, "extra", 1), "grasp 0 has unknown key"),
        (setter("grasps", 0, [1, 2]), "grasp 0: must be a JSON object"),
        (setter("grasps", {}), "'grasps' must be a list"),
        (setter("seed", "42"), "seed"),
        (setter("frame", 3), "frame"),
        (setter("timing_s", {"total": None}), "timing_s"),
        (setter("meta", [1]), "meta"),
        (setter("colour", "red"), "unknown key"),
    ]


@pytest.mark.parametrize(("mutate", "pattern"), _mutations())
def test_from_dict_rejects(mutate, pattern):
    d = _good_dict()
    GraspSet.from_dict(copy.deepcopy(d))  # the unmodified dict is fine
    mutate(d)
    with pytest.raises(ValueError, match=pattern):
        GraspSet.from_dict(d)


def test_from_dict_rejects_non_dict():
    with pytest.raises(ValueError, match="JSON object"):
        GraspSet.from_dict([1, 2, 3])


@pytest.mark.parametrize(
    ("content", "fragment"),
    [
        (b"", "invalid JSON"),
        (b"{not json", "invalid JSON"),
        (b"\xff\xfe\x00garbage", "cannot load grasp file"),
        (b"[]", "JSON object"),
        (b'{"format": "other/1"}', "format"),
    ],
)
def test_load_rejects_bad_files(tmp_path, content, fragment):
    path = tmp_path / "bad.json"
    path.write_bytes(content)
    with pytest.raises(ValueError, match=fragment) as info:
        GraspSet.load(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


def test_load_rejects_truncated_file(tmp_path):
    path = tmp_path / "g.json"
    make_grasps(3).save(path)
    raw = path.read_bytes()
    for cut in (len(raw) // 3, len(raw) // 2, len(raw) - 3):
        path.write_bytes(raw[:cut])
        with pytest.raises(ValueError, match="invalid JSON") as info:
            GraspSet.load(path)
        assert str(path) in str(info.value)


def test_load_rejects_nan_constant(tmp_path):
    d = _good_dict()
    d["grasps"][0]["matching_error"] = float("nan")
    path = tmp_path / "nan.json"
    path.write_text(json.dumps(d))  # Python writes the non-standard NaN token
    with pytest.raises(ValueError, match="NaN"):
        GraspSet.load(path)


def test_load_missing_file(tmp_path):
    with pytest.raises(ValueError, match="missing.json"):
        GraspSet.load(tmp_path / "missing.json")
