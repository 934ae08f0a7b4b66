"""Tests of the heuristic grasp proposals (steingrasp.proposals) and the methods using them."""

from __future__ import annotations

import numpy as np
import pytest
from steingrasp import plan
from steingrasp.proposals import antipodal, estimate_normals, proposals, side, top_down

TCP = np.array([0.0, 0.0, 0.1029])
REACH = 0.1123  # fingertips along hand +z, hand frame


def box_front(size=(0.05, 0.08, 0.06), yaw_deg=45.0, step=0.004) -> np.ndarray:
    """The faces of a box on the table z = 0 (turned by ``yaw_deg``) that a camera on the −x
    side, above it, sees: the −x face, the +y face (it faces −x once turned by 45°), the top."""
    a, b, h = size
    pts = []
    for z in np.arange(0.0, h + 1e-9, step):
        for y in np.arange(-b / 2, b / 2 + 1e-9, step):
            pts.append([-a / 2, y, z])
        for x in np.arange(-a / 2, a / 2 + 1e-9, step):
            pts.append([x, b / 2, z])
    for x in np.arange(-a / 2, a / 2 + 1e-9, step):  # the top face
        for y in np.arange(-b / 2, b / 2 + 1e-9, step):
            pts.append([x, y, h])
    c, s = np.cos(np.deg2rad(yaw_deg)), np.sin(np.deg2rad(yaw_deg))
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return np.unique(np.array(pts), axis=0) @ rot.T


VIEW = np.array([-0.5, 0.0, 0.4])


def test_top_down_proposals_come_from_above_and_stay_off_the_table():
    pts = box_front()
    poses = top_down(pts, 0.0, pts.mean(axis=0), TCP, REACH)
    assert len(poses) >= 24
    for p in poses:
        assert np.allclose(p[:3, 2], [0.0, 0.0, -1.0])  # approach straight down
        assert abs(p[2, 1]) < 1e-9  # fingers close horizontally
        tip = p[:3, 3] + p[:3, :3] @ [0.0, 0.0, REACH]
        assert tip[2] >= 0.006 - 1e-9
        assert tip[2] <= pts[:, 2].max() - 0.015 + 1e-9


def test_side_proposals_never_come_from_behind():
    pts = box_front()
    centre = pts.mean(axis=0) + [0.01, 0.0, 0.0]
    poses = side(pts, 0.0, centre, VIEW, TCP, half_pad=0.0085)
    view = centre - VIEW
    view[2] = 0.0
    view /= np.linalg.norm(view)
    for p in poses:
        a = p[:3, 2]
        assert abs(a[2]) < 1e-9 and a @ view >= -1e-9  # horizontal, from the camera's half
        assert p[:3, 3][2] + (p[:3, :3] @ TCP)[2] >= 0.0085


def cylinder_front(radius=0.03, height=0.08, step=0.004) -> np.ndarray:
    """The half of an upright cylinder on z = 0 that a camera on the −x side sees."""
    a = np.linspace(np.pi / 2, 3 * np.pi / 2, 40)  # the −x half, limb to limb
    z = np.arange(0.0, height + 1e-9, step)
    aa, zz = np.meshgrid(a, z)
    return np.column_stack([radius * np.cos(aa).ravel(), radius * np.sin(aa).ravel(), zz.ravel()])


def test_normals_face_the_camera_and_antipodal_pairs_close_across_the_limbs():
    box = box_front(yaw_deg=45.0)
    normals = estimate_normals(box, VIEW)
    assert np.all(np.einsum("ij,ij->i", normals, VIEW - box) > 0)
    assert antipodal(box, VIEW, TCP, max_width=0.08) == []  # two adjacent faces: no pair
    pts = cylinder_front()
    poses = antipodal(pts, VIEW, TCP, max_width=0.08)
    assert poses, "the limbs of a cylinder face away from each other"
    for p in poses:
        assert abs(p[:3, 1] @ [0.0, 1.0, 0.0]) > np.cos(np.deg2rad(35.0))  # across the limbs
        assert p[:3, 2][2] <= 0.2 + 1e-9  # never from below


def test_proposals_are_finite_rigid_poses():
    pts = box_front()
    poses = proposals(pts, 0.0, pts.mean(axis=0), VIEW, TCP, REACH, 0.08)
    rot = poses[:, :3, :3]
    assert np.all(np.isfinite(poses))
    assert np.allclose(rot.transpose(0, 2, 1) @ rot, np.eye(3), atol=1e-9)
    assert np.allclose(np.linalg.det(rot), 1.0)


@pytest.mark.parametrize("method", ["proposals", "as-icp+proposals"])
def test_methods_with_proposals_plan_reproducibly(method):
    pts = cylinder_front()
    kw = dict(method=method, viewpoint=VIEW, table_z=0.0, seed=3, iterations=10, particles=4)
    a, b = plan(pts, **kw), plan(pts, **kw)
    assert len(a) >= 54 and np.array_equal(a.poses, b.poses)
    assert a.collision_free.any()
    assert a.method == method
