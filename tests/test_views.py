"""Tests for ``steingrasp.views``: partial views of a mesh resting on a table."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from steingrasp.assets import asset_dir, example_mesh
from steingrasp.views import Camera, View, render_views

MESH = example_mesh("025_mug")
SMALL = Camera(width=120, height=90)


@pytest.fixture(scope="module")
def mesh() -> trimesh.Trimesh:
    return trimesh.load(MESH, force="mesh")


@pytest.fixture(scope="module")
def views() -> list[View]:
    return render_views(MESH)


def test_eight_views(views):
    assert len(views) == 8
    assert {(v.yaw_deg, v.camera_height) for v in views} == {
        (y, h) for y in (0.0, 90.0, 180.0, 270.0) for h in (0.1, 0.7)
    }
    assert len({v.name for v in views}) == 8
    assert [v.seed for v in views] == list(range(8))
    for v in views:
        assert v.points.ndim == 2 and v.points.shape[1] == 3 and len(v.points) > 100
        assert v.table_z == 0.0
    # every view sees something different
    assert not all(np.array_equal(views[0].points, v.points) for v in views[1:])


def test_points_lie_on_the_posed_mesh(views, mesh):
    for v in views:
        posed = mesh.copy()
        posed.apply_transform(v.object_pose)
        _, dist, _ = trimesh.proximity.closest_point(posed, v.points)
        assert dist.max() < 1e-6, v.name


def test_object_rests_on_the_table(views, mesh):
    for v in views:
        world = mesh.vertices @ v.object_pose[:3, :3].T + v.object_pose[:3, 3]
        assert world[:, 2].min() == pytest.approx(v.table_z, abs=1e-12)
        centre = (world.min(axis=0) + world.max(axis=0)) / 2
        np.testing.assert_allclose(centre[:2], 0.0, atol=1e-12)
        assert np.all(v.points[:, 2] >= v.table_z - 1e-9)
        # the rotation is a pure yaw
        r = v.object_pose[:3, :3]
        np.testing.assert_allclose(r[2], [0, 0, 1], atol=1e-12)
        assert np.degrees(np.arctan2(r[1, 0], r[0, 0])) % 360 == pytest.approx(v.yaw_deg)


def test_camera_placement_and_visibility(views):
    for v in views:
        eye = v.camera_pose[:3, 3]
        assert eye[2] == pytest.approx(v.table_z + v.camera_height)
        assert eye[0] < 0
        depth = (v.points - eye) @ v.camera_pose[:3, 2]
        assert np.all(depth > 0)
        # every point lies inside the camera's field of view
        cam = (v.points - eye) @ v.camera_pose[:3, :3]
        half = np.tan(np.radians(v.camera.fov_y_deg) / 2)
        assert np.all(np.abs(cam[:, 1] / cam[:, 2]) <= half + 1e-9)


def test_save_load_round_trip(views, tmp_path):
    v = views[3]
    folder = v.save(tmp_path / v.name)
    assert (folder / "cloud.ply").is_file() and (folder / "view.json").is_file()
    back = View.load(folder)
    assert back.points.shape == v.points.shape
    np.testing.assert_allclose(back.points, v.points, atol=1e-7)  # float32 on disk
    np.testing.assert_array_equal(back.object_pose, v.object_pose)
    np.testing.assert_array_equal(back.camera_pose, v.camera_pose)
    assert back.camera == v.camera
    assert (back.table_z, back.yaw_deg, back.camera_height, back.seed) == (
        v.table_z,
        v.yaw_deg,
        v.camera_height,
        v.seed,
    )
    assert (back.mesh, back.mesh_sha256, back.name) == (v.mesh, v.mesh_sha256, v.name)
    assert back.scene() == v.scene()


def test_bundled_views_are_reproducible(views):
    for v in views:
        bundled = View.load(asset_dir() / "objects" / "025_mug" / "views" / v.name)
        assert bundled.mesh_sha256 == v.mesh_sha256
        np.testing.assert_allclose(bundled.points, v.points, atol=1e-7)


def test_same_seed_same_points():
    cam = Camera(width=120, height=90, noise_std=0.002)
    a = render_views(MESH, camera=cam, seed=5)
    b = render_views(MESH, camera=cam, seed=5)
    c = render_views(MESH, camera=cam, seed=6)
    for va, vb in zip(a, b, strict=True):
        np.testing.assert_array_equal(va.points, vb.points)
    assert not np.array_equal(a[0].points, c[0].points)
    # noise-free rendering does not depend on the seed
    p = render_views(MESH, camera=SMALL, seed=1, yaws_deg=[0.0], camera_heights=[0.1])
    q = render_views(MESH, camera=SMALL, seed=9, yaws_deg=[0.0], camera_heights=[0.1])
    np.testing.assert_array_equal(p[0].points, q[0].points)


def test_table_height_and_subsets(mesh):
    vs = render_views(MESH, yaws_deg=[45.0], camera_heights=[0.3], table_z=0.25, camera=SMALL)
    assert len(vs) == 1 and vs[0].name == "yaw045_h0.30"
    assert vs[0].points[:, 2].min() >= 0.25 - 1e-9
    world = mesh.vertices @ vs[0].object_pose[:3, :3].T + vs[0].object_pose[:3, 3]
    assert world[:, 2].min() == pytest.approx(0.25)


def test_trimesh_input(mesh):
    vs = render_views(mesh, yaws_deg=[0.0], camera_heights=[0.7], camera=SMALL)
    ref = render_views(MESH, yaws_deg=[0.0], camera_heights=[0.7], camera=SMALL)
    np.testing.assert_array_equal(vs[0].points, ref[0].points)
    assert vs[0].mesh == "<trimesh>"


@pytest.mark.parametrize("kind", ["missing", "garbage", "not-a-mesh"])
def test_bad_mesh(tmp_path, kind):
    if kind == "missing":
        mesh = tmp_path / "none.stl"
    elif kind == "garbage":
        mesh = tmp_path / "bad.stl"
        mesh.write_bytes(b"solid x\nfacet nonsense\n")
    else:
        mesh = 42
    with pytest.raises(ValueError):
        render_views(mesh, camera=SMALL)


def test_load_bad_view(tmp_path):
    with pytest.raises(ValueError, match="view"):
        View.load(tmp_path)
    v = render_views(MESH, yaws_deg=[0.0], camera_heights=[0.1], camera=SMALL)[0]
    folder = v.save(tmp_path / "v")
    (folder / "view.json").write_text('{"format": "steingrasp.view/1"}')
    with pytest.raises(ValueError, match="view"):
        View.load(folder)
