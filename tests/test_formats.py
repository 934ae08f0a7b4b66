"""Grasps in graspnetAPI's, ROS PoseArray-style and 4×4-pose formats, there and back, and the
frames checked against the hand's own geometry."""

from __future__ import annotations

import json

import numpy as np
import pytest
from steingrasp import formats
from steingrasp.grasps import GraspSet, pose_from_tq
from steingrasp.grippers import load_gripper


def _grasps(n: int = 6, seed: int = 0) -> GraspSet:
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return GraspSet(
        poses=pose_from_tq(rng.normal(scale=0.1, size=(n, 3)), q),
        widths=rng.uniform(0.01, 0.08, n),
        scores=np.linspace(1, 0, n),
        matching_errors=np.zeros(n),
        collision_free=np.ones(n, bool),
        energies=None,
    )


def test_graspnet_there_and_back():
    g = _grasps()
    a = formats.to_graspnet(g)
    assert a.shape == (6, 17) and a.dtype == np.float32
    back = formats.from_graspnet(a)
    np.testing.assert_allclose(back.poses, g.poses, atol=1e-6)
    np.testing.assert_allclose(back.widths, g.widths, atol=1e-7)
    np.testing.assert_allclose(back.scores, g.scores, atol=1e-7)
    assert not back.collision_free.any()  # unknown after an import


def test_graspnet_frame_agrees_with_the_hand():
    # graspnetAPI draws its fingertips at translation + depth · x and the fingers apart along y.
    g = _grasps(3, seed=1)
    a = formats.to_graspnet(g).astype(float)
    hand = load_gripper()
    top = float(np.asarray(hand.hull_vertices(6))[:, 2].max())
    inner = np.asarray(hand.inner_surface(6))
    pads = (inner[inner[:, 1] > 0].mean(axis=0), inner[inner[:, 1] < 0].mean(axis=0))
    for i in range(len(g)):
        r_g, t_g, depth = a[i, 4:13].reshape(3, 3), a[i, 13:16], a[i, 3]
        rot, t = g.poses[i, :3, :3], g.poses[i, :3, 3]
        tips = rot @ np.array([0.0, 0.0, top]) + t
        np.testing.assert_allclose(t_g + depth * r_g[:, 0], tips, atol=1e-6)
        np.testing.assert_allclose(r_g[:, 0], g.approach[i], atol=1e-6)  # approach = x
        between = rot @ (pads[0] - pads[1])
        assert abs(np.dot(between / np.linalg.norm(between), r_g[:, 1])) > 0.999  # closing = y
        assert np.linalg.det(r_g) == pytest.approx(1.0, abs=1e-5)


@pytest.mark.parametrize("frame", ["hand", "tcp"])
def test_posearray_there_and_back(frame):
    g = _grasps()
    d = json.loads(json.dumps(formats.to_posearray(g, frame)))
    p0 = d["poses"][0]
    assert set(p0["orientation"]) == {"x", "y", "z", "w"}
    expected = g.tcp[0] if frame == "tcp" else g.poses[0, :3, 3]
    np.testing.assert_allclose([p0["position"][k] for k in "xyz"], expected, atol=1e-12)
    back = formats.from_posearray(d)
    np.testing.assert_allclose(back.poses, g.poses, atol=1e-12)
    np.testing.assert_allclose(back.widths, g.widths)


def test_ros_orientation_order_is_xyzw():
    g = _grasps(1)
    g.poses[0, :3, :3] = np.eye(3)
    o = formats.to_posearray(g)["poses"][0]["orientation"]
    assert (o["w"], o["x"], o["y"], o["z"]) == pytest.approx((1.0, 0.0, 0.0, 0.0))


def test_save_every_format(tmp_path):
    g = _grasps()
    formats.save_grasps(g, tmp_path / "g.json")
    assert GraspSet.load(tmp_path / "g.json").poses.shape == (6, 4, 4)
    formats.save_grasps(g, tmp_path / "gn.npy", "graspnet")
    assert np.load(tmp_path / "gn.npy").shape == (6, 17)
    formats.save_grasps(g, tmp_path / "p.npy", "poses", frame="tcp")
    np.testing.assert_allclose(np.load(tmp_path / "p.npy")[:, :3, 3], g.tcp)
    formats.save_grasps(g, tmp_path / "pa.json", "posearray")
    assert len(json.loads((tmp_path / "pa.json").read_text())["poses"]) == 6
    with pytest.raises(ValueError, match="format"):
        formats.save_grasps(g, tmp_path / "x", "yaml")


def test_bad_arrays_are_clear_errors():
    with pytest.raises(ValueError, match=r"\(n, 17\)"):
        formats.from_graspnet(np.zeros((3, 16)))
    bad = formats.to_graspnet(_grasps(2))
    bad[0, 4:13] = 2.0
    with pytest.raises(ValueError, match="orthonormal"):
        formats.from_graspnet(bad)
    with pytest.raises(ValueError, match="PoseArray"):
        formats.from_posearray({"poses": [{"position": {}}]})
