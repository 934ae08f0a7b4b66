"""Clouds in the camera frame and depth images: the extrinsics, back-projection, the CLI."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from steingrasp.assets import example_cloud
from steingrasp.camera_input import (
    camera_to_world,
    cloud_from_depth,
    load_depth,
    read_pose,
)
from steingrasp.views import View

VIEW = example_cloud("025_mug", "yaw090_h0.70").parent


def test_read_pose_from_numbers_and_files(tmp_path):
    pose = View.load(VIEW).camera_pose
    np.testing.assert_array_equal(read_pose(pose.ravel().tolist()), pose)
    np.save(tmp_path / "p.npy", pose)
    (tmp_path / "p.json").write_text(json.dumps(pose.tolist()))
    np.savetxt(tmp_path / "p.txt", pose)
    for name in ("p.npy", "p.json", "p.txt"):
        np.testing.assert_allclose(read_pose(tmp_path / name), pose, atol=1e-12)
    with pytest.raises(ValueError, match="16 numbers"):
        read_pose([1.0, 2.0])
    bad = pose.copy()
    bad[:3, :3] *= 2
    with pytest.raises(ValueError, match="orthonormal"):
        read_pose(bad)
    with pytest.raises(ValueError, match="not found"):
        read_pose(tmp_path / "missing.npy")


def test_camera_frame_points_come_back_to_the_world():
    view = View.load(VIEW)
    t = view.camera_pose
    cam = (view.points - t[:3, 3]) @ t[:3, :3]  # world -> camera
    assert cam[:, 2].min() > 0  # in front of an OpenCV camera: +z forward
    np.testing.assert_allclose(camera_to_world(cam, t), view.points, atol=1e-12)


def test_depth_back_projection(tmp_path):
    from PIL import Image

    h, w, fx, fy, cx, cy = 48, 64, 60.0, 50.0, 31.5, 23.5
    depth_mm = np.full((h, w), 500, dtype=np.uint16)
    depth_mm[:4] = 0  # no measurement
    Image.fromarray(depth_mm).save(tmp_path / "d.png")
    d = load_depth(tmp_path / "d.png")
    assert d.shape == (h, w) and d.max() == 500
    mask = np.zeros((h, w), bool)
    mask[10:20, 30:40] = True
    pts = cloud_from_depth(d, (fx, fy, cx, cy), depth_scale=0.001, mask=mask)
    assert len(pts) == 100 and np.allclose(pts[:, 2], 0.5)
    # Pixel (u=30, v=10): x = (30 − cx) z / fx, y = (10 − cy) z / fy.
    np.testing.assert_allclose(pts[0], [(30 - cx) * 0.5 / fx, (10 - cy) * 0.5 / fy, 0.5])
    assert len(cloud_from_depth(d, (fx, fy, cx, cy), 0.001)) == (h - 4) * w
    with pytest.raises(ValueError, match="intrinsics"):
        cloud_from_depth(d, (fx, fy, cx), 0.001)
    with pytest.raises(ValueError, match="mask"):
        cloud_from_depth(d, (fx, fy, cx, cy), 0.001, mask=np.ones((2, 2)))


def _plan(*args):
    cmd = [
        sys.executable,
        "-m",
        "steingrasp.cli",
        "plan",
        *map(str, args),
        "--method",
        "as-icp",
        "--particles",
        "4",
        "--iterations",
        "10",
        "-q",
    ]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def test_plan_from_a_camera_frame_cloud_and_a_depth_image(tmp_path):
    view = View.load(VIEW)
    t = view.camera_pose
    cam = (view.points - t[:3, 3]) @ t[:3, :3]
    np.save(tmp_path / "cam.npy", cam)
    pose = ",".join(f"{v:.17g}" for v in t.ravel())
    out = _plan(
        tmp_path / "cam.npy",
        "--camera-pose",
        pose,
        "--table-z",
        view.table_z,
        "-o",
        tmp_path / "g.json",
    )
    assert out.returncode in (0, 3), out.stderr
    g = json.loads((tmp_path / "g.json").read_text())
    np.testing.assert_allclose(g["meta"]["viewpoint"], t[:3, 3])  # the camera sees the object
    lo, hi = view.points.min(axis=0) - 0.05, view.points.max(axis=0) + 0.05
    tcp = np.array([x["tcp"] for x in g["grasps"]])
    assert np.all((tcp > lo) & (tcp < hi))  # grasps in the world, at the object
    # The same points as a depth image: project them with pinhole intrinsics.
    fx = fy = 300.0
    cx, cy = 160.0, 120.0
    u = np.round(cam[:, 0] / cam[:, 2] * fx + cx).astype(int)
    v = np.round(cam[:, 1] / cam[:, 2] * fy + cy).astype(int)
    depth = np.zeros((240, 320))
    ok = (u >= 0) & (u < 320) & (v >= 0) & (v < 240)
    depth[v[ok], u[ok]] = cam[ok, 2]
    np.save(tmp_path / "d.npy", depth)
    np.save(tmp_path / "pose.npy", t)
    out = _plan(
        "--depth",
        tmp_path / "d.npy",
        "--intrinsics",
        fx,
        fy,
        cx,
        cy,
        "--camera-pose",
        tmp_path / "pose.npy",
        "-o",
        tmp_path / "g2.json",
    )
    assert out.returncode in (0, 3), out.stderr
    assert len(json.loads((tmp_path / "g2.json").read_text())["grasps"]) >= 1
    missing = _plan("--depth", tmp_path / "d.npy", "-o", tmp_path / "g3.json")
    assert missing.returncode == 1 and "--intrinsics" in missing.stderr
