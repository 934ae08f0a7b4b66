"""Tests for steingrasp.viz: gripper meshes, grasp pictures and the partial-view sheet."""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from matplotlib.image import imread
from steingrasp.grasps import GraspSet
from steingrasp.viz import gripper_meshes, render_grasps, render_views_sheet

GRIPPER_JSON = (
    Path(__file__).resolve().parents[1] / "assets" / "grippers" / "franka_panda" / "gripper.json"
)
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
BOX_SIDE = 0.06  # metres
BOX_CENTRE = np.array([0.0, 0.0, BOX_SIDE / 2])  # box resting on the table z = 0
TOP_DOWN = np.diag([1.0, -1.0, -1.0])  # hand +z (approach) along world -z


@pytest.fixture(scope="module")
def description() -> dict:
    return json.loads(GRIPPER_JSON.read_text())


def box_cloud(n: int = 5000, seed: int = 0) -> np.ndarray:
    """(n, 3) points on the five visible faces of a 6 cm cube resting on z = 0 (world)."""
    rng = np.random.default_rng(seed)
    half = BOX_SIDE / 2
    pts = rng.uniform(-half, half, (n, 3))
    face = rng.integers(0, 5, n)  # -x, +x, -y, +y, +z (the bottom touches the table)
    axis = np.array([0, 0, 1, 1, 2])[face]
    sign = np.array([-1.0, 1.0, -1.0, 1.0, 1.0])[face]
    pts[np.arange(n), axis] = half * sign
    return pts + BOX_CENTRE


def rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def pose_with_tcp_at(rotation: np.ndarray, point: np.ndarray, tcp_local) -> np.ndarray:
    """(4, 4) hand pose whose TCP (hand frame ``tcp_local``) lands on world ``point``."""
    pose = np.eye(4)
    pose[:3, :3] = rotation
    pose[:3, 3] = point - rotation @ np.asarray(tcp_local)
    return pose


def top_down_grasps(description: dict) -> GraspSet:
    """Two top-down grasps with the TCP at the box centre, the second turned 90° about z."""
    tcp = np.array(description["tcp"])
    poses = np.stack(
        [
            pose_with_tcp_at(TOP_DOWN, BOX_CENTRE, tcp),
            pose_with_tcp_at(rot_z(math.pi / 2) @ TOP_DOWN, BOX_CENTRE, tcp),
        ]
    )
    return GraspSet(
        poses=poses,
        widths=np.array([0.07, 0.075]),
        scores=np.array([0.9, 0.4]),
        matching_errors=np.array([0.001, np.nan]),
        collision_free=np.array([True, False]),
        method="as-icp",
        tcp_local=tcp,
    )


def assert_nonblank_png(path: Path, min_width: int, min_height: int) -> np.ndarray:
    assert path.is_file()
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    img = imread(path)
    height, width = img.shape[:2]
    assert width >= min_width and height >= min_height, img.shape
    assert width <= 8000 and height <= 8000, img.shape
    rgb = img[..., :3]
    assert float(rgb.var()) > 1e-3  # not a flat image
    assert float((rgb.min(axis=2) < 0.9).mean()) > 0.05  # a fair share of non-white pixels
    return img


# --------------------------------------------------------------------------------------------
# gripper_meshes


@pytest.mark.parametrize("visual", [True, False])
def test_gripper_meshes_move_fingers_by_half_the_width(description, visual):
    key = "visual_parts" if visual else "parts"
    parts = description[key]
    closed = gripper_meshes(description, np.eye(4), description["closed_gap"], visual=visual)
    axis = np.array(description["closing_axis"], dtype=float)
    assert [len(v) for v, _, _ in closed] == [len(p["vertices"]) for p in parts]
    for width in (0.02, 0.08):
        opened = gripper_meshes(description, np.eye(4), width, visual=visual)
        for part, (v0, _, _), (v1, faces, rgba) in zip(parts, closed, opened, strict=True):
            expected = part["closing_sign"] * (width - description["closed_gap"]) / 2 * axis
            np.testing.assert_allclose(v1 - v0, np.broadcast_to(expected, v0.shape), atol=1e-12)
            np.testing.assert_array_equal(faces, part["faces"])
            assert len(rgba) == 4 and all(0.0 <= c <= 1.0 for c in rgba)


def test_gripper_meshes_finger_gap_in_world_frame(description):
    grasps = top_down_grasps(description)
    names = [p["name"] for p in description["visual_parts"]]
    left, right = names.index("left_finger"), names.index("right_finger")
    gaps = []
    for width in (0.03, 0.07):
        meshes = gripper_meshes(description, grasps.poses[0], width)
        # top-down pose: hand +y is world -y, so the left finger sits at negative world y
        gaps.append(meshes[right][0][:, 1].min() - meshes[left][0][:, 1].max())
        centre = (meshes[left][0].mean(axis=0) + meshes[right][0].mean(axis=0)) / 2
        np.testing.assert_allclose(centre[:2], BOX_CENTRE[:2], atol=1e-9)
    assert gaps[1] - gaps[0] == pytest.approx(0.04, abs=1e-9)


def test_gripper_meshes_apply_the_pose(description):
    pose = pose_with_tcp_at(rot_z(0.3) @ TOP_DOWN, np.array([0.4, -0.1, 0.8]), [0, 0, 0])
    local = gripper_meshes(description, np.eye(4), 0.05)
    world = gripper_meshes(description, pose, 0.05)
    for (v_local, _, _), (v_world, _, _) in zip(local, world, strict=True):
        np.testing.assert_allclose(v_world, v_local @ pose[:3, :3].T + pose[:3, 3], atol=1e-12)


def test_gripper_meshes_reject_bad_input(description):
    with pytest.raises(ValueError, match="pose"):
        gripper_meshes(description, np.eye(3), 0.05)
    with pytest.raises(ValueError, match="width"):
        gripper_meshes(description, np.eye(4), -0.01)
    with pytest.raises(ValueError, match="closing_axis"):
        gripper_meshes({"closed_gap": 0.0, "visual_parts": []}, np.eye(4), 0.05)


# --------------------------------------------------------------------------------------------
# render_grasps


def test_render_grasps_writes_a_nonblank_png(description, tmp_path):
    backend = matplotlib.get_backend()
    out = tmp_path / "new" / "dir" / "grasps.png"
    result = render_grasps(
        box_cloud(), top_down_grasps(description), description, out, table_z=0.0, title="box"
    )
    assert result == out
    assert isinstance(result, Path)
    img = assert_nonblank_png(out, min_width=900, min_height=400)
    assert img.shape[1] > img.shape[0]  # panels side by side
    assert matplotlib.get_backend() == backend
    assert not list(out.parent.glob(".*.tmp"))  # no temporary file left behind


def test_render_grasps_with_two_views_and_no_table(description, tmp_path):
    out = render_grasps(
        box_cloud(300),
        top_down_grasps(description),
        description,
        str(tmp_path / "two.png"),
        top=1,
        views=[(20, -40), (60, 120)],
        dpi=80,
    )
    assert_nonblank_png(out, min_width=500, min_height=300)


def test_render_grasps_subsamples_large_clouds(description, tmp_path):
    cloud = box_cloud(50_000, seed=3)
    out = render_grasps(cloud, top_down_grasps(description), description, tmp_path / "big.png")
    assert_nonblank_png(out, min_width=900, min_height=400)


def test_render_grasps_without_grasps_draws_the_cloud(description, tmp_path):
    empty = top_down_grasps(description)[:0]
    out = render_grasps(box_cloud(), empty, description, tmp_path / "empty.png", table_z=0.0)
    assert_nonblank_png(out, min_width=900, min_height=400)


@pytest.mark.parametrize(
    "cloud",
    [np.zeros((10, 2)), np.zeros(30), np.zeros((0, 3)), np.full((4, 3), np.nan)],
    ids=["n-by-2", "flat", "empty", "nan"],
)
def test_render_grasps_rejects_bad_clouds(description, tmp_path, cloud):
    out = tmp_path / "bad.png"
    with pytest.raises(ValueError, match="cloud"):
        render_grasps(cloud, top_down_grasps(description), description, out)
    assert not out.exists()


def test_render_grasps_rejects_bad_arguments(description, tmp_path):
    cloud, grasps = box_cloud(200), top_down_grasps(description)
    with pytest.raises(ValueError, match="top"):
        render_grasps(cloud, grasps, description, tmp_path / "a.png", top=-1)
    with pytest.raises(ValueError, match="views"):
        render_grasps(cloud, grasps, description, tmp_path / "b.png", views=[])
    with pytest.raises(ValueError, match="dpi"):
        render_grasps(cloud, grasps, description, tmp_path / "d.png", dpi=0)
    with pytest.raises(ValueError, match="GraspSet"):
        render_grasps(cloud, grasps.to_dict(), description, tmp_path / "c.png")


# --------------------------------------------------------------------------------------------
# render_views_sheet


def test_render_views_sheet(tmp_path):
    cloud = box_cloud(4000)
    views = [
        (cloud[cloud[:, 0] > 0], "camera 0"),
        (cloud[cloud[:, 1] > 0], "camera 1"),
        (cloud[cloud[:, 0] < 0], "camera 2"),
        (cloud[cloud[:, 1] < 0], "camera 3"),
        (np.zeros((0, 3)), "camera 4 (empty)"),
    ]
    out = render_views_sheet(views, tmp_path / "sheet" / "views.png", table_z=0.0)
    img = assert_nonblank_png(out, min_width=800, min_height=500)
    assert img.shape[0] > img.shape[1] / 2  # two rows of four columns


def test_render_views_sheet_rejects_bad_views(tmp_path):
    with pytest.raises(ValueError, match="non-empty"):
        render_views_sheet([], tmp_path / "a.png")
    with pytest.raises(ValueError, match="views\\[0\\]"):
        render_views_sheet([(np.zeros((5, 2)), "flat")], tmp_path / "b.png")


def test_a_view_from_above_has_no_z_ticks_to_pile_up():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from steingrasp.viz import _style_axes

    fig = plt.figure()
    steep = fig.add_subplot(121, projection="3d")
    side = fig.add_subplot(122, projection="3d")
    lo, hi = np.zeros(3), np.array([0.1, 0.1, 0.2])
    _style_axes(steep, lo, hi, 80.0, -90.0)
    _style_axes(side, lo, hi, 15.0, 30.0)
    assert len(steep.get_zticks()) == 0 and steep.get_zlabel() == ""
    assert len(side.get_zticks()) > 1 and side.get_zlabel() == "z [m]"
    plt.close(fig)
