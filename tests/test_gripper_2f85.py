"""The Robotiq 2F-85, a second gripper end to end: its description, shipped grids, simulated
hand and the commands; and no Franka constant left in ``steingrasp.sim``."""

from __future__ import annotations

import ast
import json
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh
from steingrasp import sim
from steingrasp.grasps import GraspSet
from steingrasp.grippers import available_grippers, load_description, load_gripper

ROOT = Path(__file__).resolve().parents[1]
RQ = "robotiq_2f85"
#: Hand +z down, fingers (hand y) along world x: as tests/test_sim.py's top-down grasps.
DOWN_X = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def top_down(tcp_world, gripper: str = RQ) -> np.ndarray:
    """(4, 4) hand pose, +z down, with ``gripper``'s tool-centre point at ``tcp_world``."""
    pose = np.eye(4)
    pose[:3, :3] = DOWN_X
    pose[:3, 3] = np.asarray(tcp_world, float) - DOWN_X @ np.asarray(load_gripper(gripper).tcp)
    return pose


#: CoACD results of the test meshes go to a temporary cache (tests/conftest.py).
pytestmark = pytest.mark.usefixtures("private_coacd_cache")


@pytest.fixture(scope="module")
def narrow_box(tmp_path_factory) -> str:
    """A 5 × 12 × 6 cm box resting on z = 0, its 5 cm side along world x."""
    box = trimesh.creation.box([0.05, 0.12, 0.06])
    box.apply_translation([0.0, 0.0, 0.03])
    path = tmp_path_factory.mktemp("meshes") / "narrow.stl"
    box.export(path)
    return str(path)


def test_the_description_loads_with_its_shipped_grids():
    assert RQ in available_grippers()
    g = load_gripper(RQ)
    assert g.name == RQ and g.max_width == pytest.approx(0.085)
    assert g.sdf_from_cache  # the shipped sdf-<hash>.bin, not a fresh build
    assert g.widths[-1] == pytest.approx(0.085) and g.widths[0] == pytest.approx(0.01)
    d = load_description(RQ)
    assert d["closed_gap"] == 0.0 and d["closing_axis"] == [0.0, 1.0, 0.0]
    names = {p["name"] for p in d["parts"]}
    assert {"palm", "left_finger", "right_finger"} <= names
    # The TCP sits between the pads, on the pads' centre line.
    pads = g.inner_surface(len(g.widths) - 1)
    assert abs(g.tcp[1]) < 1e-9 and pads[:, 2].min() < g.tcp[2] < pads[:, 2].max()


def test_the_sdf_is_negative_inside_a_pad_and_positive_away():
    g = load_gripper(RQ)
    k = 3  # a middle preshape
    w, tcp = g.widths[k], np.asarray(g.tcp)
    inside = np.array([[0.0, s * (w / 2 + 0.002), tcp[2]] for s in (1.0, -1.0)])  # pad centres
    between = tcp[None]  # between the pads
    far = np.array([[0.0, 0.0, 1.0], [0.5, 0.5, 0.1]])
    d, _ = g.signed_distance(np.vstack([inside, between, far]), k)
    assert np.all(d[:2] < 0), d
    assert np.all(d[2:] > 0.005), d
    exact = g.exact_signed_distance(inside, k)
    assert np.all(exact < 0)


def test_a_scene_builds_for_it_and_a_trial_ends_with_a_reason(narrow_box):
    import mujoco
    from steingrasp.sim.scene import build_scene

    model, h = build_scene(narrow_box, np.eye(4), gripper=RQ)
    assert h.hand.name == RQ and model.body(h.hand_body).name == h.hand.root
    assert len(h.hand_bodies) == 12 and all(len(side) == 2 for side in h.fingers)
    data = mujoco.MjData(model)
    out = sim.run_trial(model, data, h, top_down([0.0, 0.0, 0.04]), 0.06)
    assert out.reason in sim.REASONS


def test_the_opening_of_the_linkage_is_its_table(narrow_box):
    """Placed open to w, the pads' inner faces are w apart, and the trial reads w back."""
    import mujoco
    from steingrasp.sim.scene import build_scene
    from steingrasp.sim.state import TrialState

    model, h = build_scene(narrow_box, np.eye(4), gripper=RQ)
    tr = TrialState(model, mujoco.MjData(model), h)
    pose = top_down([0.3, 0.0, 0.2])
    for w in (0.01, 0.05, 0.085):
        tr.place_hand(pose, w / 2)
        faces = []
        for side in h.fingers:
            pad = side[-1]  # the pad body
            geoms = np.flatnonzero(model.geom_bodyid == pad)
            ys = []
            for g in geoms:
                centre = tr.d.geom_xpos[g] - pose[:3, 3]
                axis = tr.d.geom_xmat[g].reshape(3, 3)
                local = pose[:3, :3].T @ centre  # hand frame
                half = np.abs(pose[:3, :3].T @ axis) @ model.geom_size[g]
                ys.append((local[1], half[1]))
            faces.append(ys)
        left = min(y - s for y, s in faces[0])
        right = max(y + s for y, s in faces[1])
        assert left - right == pytest.approx(w, abs=2e-4)
        assert tr.gap() == pytest.approx(w, abs=1e-6)


def test_a_top_down_grasp_of_a_box_holds(narrow_box):
    grasp = ([top_down([0.0, 0.0, 0.04])], [0.06])
    (o,) = sim.evaluate(narrow_box, grasp, gripper=RQ)
    assert o.reason == "success", o
    assert 0.04 < o.finger_gap < 0.05  # the 5 cm box, less the contacts' softness
    assert o.lift_height > 0.18 and o.drift < 0.02
    # A GraspSet planned for the 2F-85 is evaluated with its hand without saying so.
    n = np.ones(1)
    gs = GraspSet(np.array(grasp[0]), np.array(grasp[1]), n, n, n > 0, gripper=RQ)
    (same,) = sim.evaluate(narrow_box, gs)
    strip = lambda o: {k: v for k, v in o.to_dict().items() if k != "wall_time"}  # noqa: E731
    assert strip(same) == strip(o)
    with pytest.raises(ValueError, match="planned for the gripper"):
        sim.evaluate(narrow_box, gs, gripper="franka_panda")


def test_widths_beyond_a_hands_opening_are_refused(narrow_box):
    from steingrasp.sim.inputs import check_grasps

    pose = [top_down([0.0, 0.0, 0.04])]
    check_grasps((pose, [0.085]), RQ)  # the 2F-85 opens to 85 mm
    with pytest.raises(ValueError, match=r"width 0.09 m outside \[0, 0.085\].*robotiq_2f85"):
        sim.evaluate(narrow_box, (pose, [0.09]), gripper=RQ)
    # The Franka's 8 cm limit is unchanged: 84 mm is too wide for it.
    with pytest.raises(ValueError, match=r"width 0.084 m outside \[0, 0.08\].*franka_panda"):
        sim.evaluate(narrow_box, (pose, [0.084]))
    check_grasps((pose, [0.08]))


def test_plan_and_evaluate_commands_take_the_gripper(tmp_path):
    from steingrasp.cli import main

    view = ROOT / "assets" / "objects" / "005_tomato_soup_can" / "views" / "yaw000_h0.70"
    out = tmp_path / "grasps.json"
    args = ["plan", str(view / "cloud.ply"), "--gripper", RQ, "--method", "as-icp", "-o", str(out)]
    assert main([*args, "--particles", "16", "--iterations", "20"]) == 0
    grasps = GraspSet.load(out)
    assert grasps.gripper == RQ and len(grasps) > 0
    assert np.all(grasps.widths <= 0.085 + 1e-9) and grasps.widths.max() > 0.08
    result = tmp_path / "outcomes.json"
    assert main(["evaluate", "--grasps", str(out), "--scene", str(view), "--top", "1", "-q",
                 "-o", str(result), "--gripper", RQ]) == 0  # fmt: skip
    (o,) = json.loads(result.read_text())["outcomes"]
    assert o["reason"] in sim.REASONS


#: Literals that named the Franka in ``steingrasp.sim``: its opening and finger travel, body,
#: joint and actuator names, MJCF path and servo values (now in its gripper.json / sim.json).
FRANKA_STRINGS = {"hand", "left_finger", "right_finger", "finger_joint1", "finger_joint2"}
FRANKA_STRINGS |= {"actuator8", "franka_panda", "split"}
FRANKA_NUMBERS = {0.08, 0.04, 40000.0, 70.0, 100.0, 0.1029}
#: Literals of those values that are not the Franka's, by file: ``collision.py``'s CoACD
#: concavity threshold is 0.08.
ALLOWED = {("collision.py", 0.08)}


def _literals(path: Path):
    """Every constant in a module's code, docstrings left out."""
    tree = ast.parse(path.read_text())
    docs = set()
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr):
            if isinstance(body[0].value, ast.Constant) and isinstance(body[0].value.value, str):
                docs.add(id(body[0].value))
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and id(node) not in docs:
            yield node.value, node.lineno


def test_no_franka_constant_is_left_in_the_evaluator():
    found = []
    for path in sorted((ROOT / "python" / "steingrasp" / "sim").glob("*.py")):
        for value, line in _literals(path):
            if isinstance(value, str):
                bad = value in FRANKA_STRINGS or "hand.xml" in value or "franka" in value.lower()
            elif isinstance(value, (int, float)) and not isinstance(value, bool):
                bad = float(value) in FRANKA_NUMBERS and (path.name, value) not in ALLOWED
            else:
                bad = False
            if bad:
                found.append(f"{path.name}:{line}: {value!r}")
    assert not found, "Franka constants in steingrasp/sim: " + ", ".join(found)


def test_the_franka_sim_file_is_the_build_scripts():
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        from gripper_assets.simfile import FRANKA_SIM
    finally:
        sys.path.remove(str(ROOT / "scripts"))
    for name in ("franka_panda", "franka_panda_geoms"):
        path = ROOT / "assets" / "grippers" / name / "sim.json"
        assert json.loads(path.read_text()) == FRANKA_SIM


def test_only_an_unmeasured_learned_order_for_another_hand_warns():
    import warnings

    import steingrasp

    cloud = np.random.default_rng(0).uniform([-0.02, -0.03, 0], [0.02, 0.03, 0.08], (400, 3))
    with pytest.warns(UserWarning, match="trained on the franka_panda.*own point sets"):
        steingrasp.plan(
            cloud, gripper="robotiq_2f85", method="as-icp+ebm", particles=2, iterations=2
        )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        steingrasp.plan(cloud, gripper="robotiq_2f85", particles=2, iterations=2)  # the default
        steingrasp.plan(cloud, gripper="robotiq_2f85", method="as-icp", particles=2, iterations=2)


def test_a_linkage_table_short_of_the_opening_is_refused(tmp_path):
    """The table must span openings 0 to max_width: np.interp would clamp the rest silently."""
    import shutil

    from steingrasp.sim.hand import load_hand

    folder = tmp_path / "short_2f85"
    shutil.copytree(ROOT / "assets" / "grippers" / RQ, folder)
    sim_file = folder / "sim.json"
    desc = json.loads(sim_file.read_text())
    k = desc["kinematics"]
    keep = [i for i, w in enumerate(k["width"]) if w > 0.02]  # closes only to 2 cm
    for column in ("angle", "width", "ctrl"):
        k[column] = [k[column][i] for i in keep]
    sim_file.write_text(json.dumps(desc))
    short = r"covers openings 0.02\d+ to 0.0869 m, not 0 to max_width 0.0850"
    with pytest.raises(ValueError, match=short):
        load_hand(folder)
    assert load_hand(RQ).kinematics.width.min() < 0.0  # the shipped table closes past 0


def test_the_naive_grasp_is_built_for_the_runs_hand():
    from steingrasp.baselines import top_down as naive
    from steingrasp.experiment.run import hand_of

    cloud = np.random.default_rng(1).uniform([-0.02, -0.04, 0.0], [0.02, 0.04, 0.1], (500, 3))
    franka, robotiq = naive(cloud, 0.0), naive(cloud, 0.0, gripper=RQ)
    assert franka.widths[0] == pytest.approx(0.08) and robotiq.widths[0] == pytest.approx(0.085)
    assert franka.gripper == "franka_panda" and robotiq.gripper == RQ  # evaluate checks it
    # The same tool-centre point in the world, each hand's own offset from its flange.
    assert np.allclose(franka.tcp, robotiq.tcp)
    assert not np.allclose(franka.poses[0, :3, 3], robotiq.poses[0, :3, 3])
    assert hand_of("naive", {"gripper": RQ}) == RQ and hand_of("naive", {}) is None
    assert hand_of("as-icp", {"gripper": RQ}) == RQ


def test_an_experiment_run_refuses_an_unknown_gripper_before_any_task(tmp_path, capsys):
    from steingrasp.cli import main

    out = tmp_path / "run"
    code = main(["experiment", "run", "--objects", "bundled", "--methods", "naive",
                 "--gripper", "no_such_hand", "-o", str(out), "-q"])  # fmt: skip
    assert code != 0 and "unknown gripper 'no_such_hand'" in capsys.readouterr().err
    assert not (out / "shards").exists()
