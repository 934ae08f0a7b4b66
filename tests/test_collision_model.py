"""The planner's collision model of the hand against the evaluator's.

``franka_panda_geoms``'s solid parts are one convex part per MuJoCo collision geom of
``hand.xml`` (``scripts/build_gripper_assets.py --parts geom``), so on a box the planner's
signed distance (its exact distance to the parts, sampled at the box's surface points) and
MuJoCo's own distance between the hand's and the box's geoms agree near contact. The default
``franka_panda`` has one hull per body, which is fatter than MuJoCo's hand: the test shows by
how much.
"""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")
trimesh = pytest.importorskip("trimesh")
pytest.importorskip("coacd")

from steingrasp import _core  # noqa: E402
from steingrasp.assets import asset_dir  # noqa: E402
from steingrasp.sim.protocol import TCP  # noqa: E402
from steingrasp.sim.scene import build_scene  # noqa: E402
from steingrasp.sim.state import TrialState  # noqa: E402

BOX = (0.05, 0.12, 0.06)


@pytest.fixture(scope="module", params=["franka_panda_geoms", "franka_panda"])
def scene(request, tmp_path_factory):
    """A box on a far-away table, the hand in MuJoCo, and a planner's gripper."""
    folder = tmp_path_factory.mktemp("collision_model")
    box = trimesh.creation.box(BOX)
    box.apply_translation([0.0, 0.0, BOX[2] / 2])
    box.export(folder / "box.stl")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("STEINGRASP_CACHE", str(folder / "cache"))
        model, h = build_scene(folder / "box.stl", np.eye(4), table_z=-0.5)
    path = asset_dir() / "grippers" / request.param / "gripper.json"
    return model, h, _core.Gripper(path, folder / "sdf"), request.param


def box_surface(step: float = 0.001) -> np.ndarray:
    """Points on the box's six faces, ``step`` apart, world frame (the box rests on z = 0)."""
    lo, hi = np.array([-BOX[0] / 2, -BOX[1] / 2, 0.0]), np.array([BOX[0] / 2, BOX[1] / 2, BOX[2]])
    axes = [np.arange(a, b + 1e-9, step) for a, b in zip(lo, hi, strict=True)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    on_face = (np.isclose(grid, lo, atol=1e-9) | np.isclose(grid, hi, atol=1e-9)).any(axis=1)
    return grid[on_face]


def near_contact_samples(model, h, gripper, n: int, seed: int = 0):
    """``(mujoco distance, planner distance)`` in metres of random hand poses whose MuJoCo
    distance to the box lies within ±6 mm (negative: penetration depth)."""
    data = mujoco.MjData(model)
    trial = TrialState(model, data, h)
    solid = model.geom_contype.astype(bool) | model.geom_conaffinity.astype(bool)
    hand = [i for i in range(model.ngeom) if trial.hand_geom[i] and solid[i]]
    box = [i for i in range(model.ngeom) if model.geom_bodyid[i] == h.object_body]
    points = box_surface()
    rng = np.random.default_rng(seed)
    fromto = np.zeros(6)
    out = []
    while len(out) < n:
        q = rng.normal(size=4)
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, q / np.linalg.norm(q))
        rot = rot.reshape(3, 3)
        k = int(rng.integers(len(gripper.widths)))
        tcp = rng.uniform([-0.06, -0.09, -0.02], [0.06, 0.09, 0.09])
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = rot, tcp - rot @ TCP
        trial.place_hand(pose, gripper.widths[k] / 2)
        d_mj = min(
            mujoco.mj_geomDistance(model, data, a, b, 0.02, fromto) for a in hand for b in box
        )
        if not -0.006 < d_mj < 0.006:
            continue
        local = (points - pose[:3, 3]) @ rot
        local = local[np.linalg.norm(local, axis=1) < 0.2]
        out.append((d_mj, float(gripper.exact_signed_distance(local, k).min())))
    return np.array(out)


def test_planner_and_evaluator_see_the_same_hand(scene):
    model, h, gripper, name = scene
    d = near_contact_samples(model, h, gripper, n=50)
    mj, planner = d[:, 0], d[:, 1]
    # The planner samples the box's surface, so it can only see less overlap (or more clearance)
    # than the exact distance between the shapes; never more, as a fatter hand model would.
    if name == "franka_panda_geoms":
        assert (planner - mj).min() > -3e-4, np.sort(planner - mj)[:5]
    else:  # one hull per body: fatter than MuJoCo's hand near some contacts (here 0.9 mm)
        assert (planner - mj).min() < -5e-4
    # Where MuJoCo has the hand 2 mm inside the box, the planner sees it inside too.
    deep = mj < -0.002
    assert deep.sum() >= 10 and (planner[deep] < 0.0).all()
    # And a planner-side penetration is a MuJoCo-side one.
    assert (mj[planner < -0.001] < 0.0).all()


def test_solid_parts_are_the_collision_geoms(scene):
    model, h, gripper, name = scene
    import json

    if name != "franka_panda_geoms":
        pytest.skip("the default gripper has one hull per body")
    parts = json.loads((asset_dir() / "grippers" / name / "gripper.json").read_text())
    solid = model.geom_contype.astype(bool) | model.geom_conaffinity.astype(bool)
    trial = TrialState(model, mujoco.MjData(model), h)
    hand = [i for i in range(model.ngeom) if trial.hand_geom[i] and solid[i]]
    assert len(parts["parts"]) == len(hand)
