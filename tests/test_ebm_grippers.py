"""The energy model and other grippers: a model retargeted to another hand's point sets, and one
model trained on the grasps of two hands, each seen with its own hand's points."""

from __future__ import annotations

import json

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("safetensors")

from steingrasp.data import merge_shards  # noqa: E402
from steingrasp.ebm import load_model, save_model  # noqa: E402
from steingrasp.ebm.files import gripper_local_points  # noqa: E402
from steingrasp.ebm.model import EnergyModel, GraspEBM  # noqa: E402
from steingrasp.ebm.retarget import retarget_model  # noqa: E402
from steingrasp.ebm.train import TrainConfig, _hand_pairs, evaluate_groups, train  # noqa: E402
from steingrasp.grippers import load_gripper  # noqa: E402
from test_data import synthetic_shard  # noqa: E402


@pytest.fixture(scope="module")
def hands():
    return load_gripper("franka_panda"), load_gripper("robotiq_2f85")


def _as_robotiq(shard: dict) -> dict:
    """The same group's grasps, recorded as planned for the 2F-85."""
    meta = {**shard["meta"], "plan_params": {"gripper": "robotiq_2f85"}}
    return {**shard, "meta": meta}


def test_a_retargeted_copy_scores_with_the_other_hands_points(tmp_path, hands):
    franka, robotiq = hands
    torch.manual_seed(0)
    net = EnergyModel().eval()
    source = save_model(
        tmp_path / "m.safetensors",
        net,
        gripper_local_points(franka),
        franka.widths,
        {"gripper": "franka_panda"},
    )
    copy = retarget_model(source, robotiq, tmp_path / "m_2f85.safetensors")
    loaded = load_model(copy)
    assert np.allclose(loaded.widths, robotiq.widths)
    assert np.allclose(loaded.gripper_points.numpy(), gripper_local_points(robotiq), atol=1e-6)
    config = json.loads(copy.with_suffix(".json").read_text())
    assert config["gripper"] == "robotiq_2f85"
    assert config["retargeted_from"] == {"model": "m", "gripper": "franka_panda"}
    # The same weights with the 2F-85's points: what the copy computes, and not the source's.
    cloud = np.random.default_rng(2).uniform(-0.03, 0.03, (100, 3))
    tq = np.tile([0.0, 0.0, 0.15, 0.0, 1.0, 0.0, 0.0], (3, 1))
    widths = np.array([0.02, 0.05, 0.085])
    expected = GraspEBM(net, gripper_local_points(robotiq), robotiq.widths, {})
    got = loaded.energy(cloud, tq, widths)
    assert np.allclose(got, expected.energy(cloud, tq, widths), atol=1e-5)
    assert not np.allclose(got, load_model(source).energy(cloud, tq, widths), atol=1e-5)


def test_retargeting_refuses_to_overwrite_its_source_or_read_a_missing_model(tmp_path, hands):
    franka, robotiq = hands
    source = save_model(
        tmp_path / "m.safetensors", EnergyModel(), gripper_local_points(franka), franka.widths, {}
    )
    with pytest.raises(ValueError, match="overwrite"):
        retarget_model(source, robotiq, source)
    with pytest.raises(ValueError, match="safetensors"):
        retarget_model(source, robotiq, tmp_path / "m.pt")
    with pytest.raises(FileNotFoundError):
        retarget_model(tmp_path / "missing.safetensors", robotiq, tmp_path / "x.safetensors")


def test_merging_keeps_the_grasps_of_two_hands_in_groups_of_their_own(tmp_path):
    shard = synthetic_shard(tmp_path, 0, np.random.default_rng(0))
    merged = merge_shards([shard, _as_robotiq(shard), shard])
    assert len(merged) == 2
    assert sorted(m["meta"]["merged"] for m in merged) == [1, 2]


def test_training_on_two_hands_points_each_grasp_at_its_own_hands_sets(tmp_path, hands):
    franka, robotiq = hands
    rng = np.random.default_rng(0)
    base = [synthetic_shard(tmp_path, i, rng) for i in range(8)]
    shards = base[:4] + [_as_robotiq(s) for s in base[4:]]
    named = {"franka_panda": franka, "robotiq_2f85": robotiq}
    pairs, grip = _hand_pairs(shards, named, TrainConfig(variant="hard"))
    p = len(franka.widths)
    assert grip.shape == (p + len(robotiq.widths), 32, 3)
    assert np.allclose(grip[p:], gripper_local_points(robotiq))
    from_robotiq = np.isin(pairs["group"], np.arange(4, 8))
    # Width 0.08: the Franka's widest preshape; the 2F-85's widest is its own set's last.
    assert set(pairs["pos_pre"][~from_robotiq]) == {p - 1}
    assert set(pairs["pos_pre"][from_robotiq]) == {p + len(robotiq.widths) - 1}
    result = train(shards, robotiq, TrainConfig(epochs=3, seed=0), progress=False)
    assert result.summary["train_grippers"] == ["franka_panda", "robotiq_2f85"]
    assert np.allclose(result.ebm.widths, robotiq.widths)
    models = {"franka_panda": GraspEBM(result.ebm.model, grip[:p], franka.widths, {})}
    models["robotiq_2f85"] = result.ebm
    assert evaluate_groups(models, shards)["auroc"] > 0.8


def test_the_retarget_command_writes_the_copy_and_refuses_an_unknown_gripper(tmp_path):
    from test_cli import assert_one_line_error, cli

    out = tmp_path / "copy.safetensors"
    done = cli("ebm", "retarget", "frozen_hard_v3", "--gripper", "robotiq_2f85", "-o", out)
    assert done.returncode == 0, done.stderr
    assert json.loads(out.with_suffix(".json").read_text())["gripper"] == "robotiq_2f85"
    bad = cli("ebm", "retarget", "frozen_hard_v3", "--gripper", "no_such_hand", "-o", out)
    assert "no_such_hand" in assert_one_line_error(bad)


def test_a_model_scores_another_hands_grasps_with_that_hands_points(tmp_path, hands, monkeypatch):
    from steingrasp.ebm.retarget import model_for_gripper
    from steingrasp.methods.models import get_core_model

    monkeypatch.setenv("STEINGRASP_CACHE", str(tmp_path / "cache"))
    franka, robotiq = hands
    own = model_for_gripper("frozen_hard_v3", franka)
    assert own.name == "frozen_hard_v3.safetensors"  # made for the Franka: itself
    copy = model_for_gripper("frozen_hard_v3", robotiq)
    assert copy.parent == tmp_path / "cache" / "models"
    stamp = copy.stat().st_mtime_ns
    assert model_for_gripper("frozen_hard_v3", robotiq) == copy  # cached, not rewritten
    assert copy.stat().st_mtime_ns == stamp
    ebm, _ = get_core_model("frozen_hard_v3", robotiq)
    assert np.allclose(ebm.widths, robotiq.widths)
    assert np.allclose(get_core_model("frozen_hard_v3", franka)[0].widths, franka.widths)


def test_the_default_orders_the_2f85s_pool_by_its_own_model(monkeypatch):
    import steingrasp
    from steingrasp.methods import rerank

    used = []
    real = rerank.get_core_model

    def spy(name, gripper=None):
        used.append((name, gripper.name))
        return real(name, gripper)

    monkeypatch.setattr(rerank, "get_core_model", spy)
    cloud = np.random.default_rng(0).uniform([-0.02, -0.03, 0], [0.02, 0.03, 0.08], (400, 3))
    steingrasp.plan(cloud, gripper="robotiq_2f85", particles=2, iterations=2)
    steingrasp.plan(cloud, particles=2, iterations=2)
    assert used == [
        ("joint_props_hard_v3_s1", "robotiq_2f85"),
        ("household_props_hard_v3_s1", "franka_panda"),
        ("joint_props_hard_v3_s1_franka", "franka_panda"),
        ("joint_view1_props_hard_v3_s1_franka", "franka_panda"),
    ]
