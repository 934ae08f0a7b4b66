"""Tests of the energy-based model: gradients, training, checkpoints."""

from __future__ import annotations

import json

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("safetensors")

from steingrasp.ebm import load_model, save_model  # noqa: E402
from steingrasp.ebm.files import gripper_local_points  # noqa: E402
from steingrasp.ebm.model import EnergyModel, GraspEBM  # noqa: E402
from steingrasp.ebm.train import TrainConfig, auroc, evaluate_groups, train  # noqa: E402
from steingrasp.grippers import load_gripper  # noqa: E402
from test_data import synthetic_shard  # noqa: E402


@pytest.fixture(scope="module")
def gripper():
    return load_gripper("franka_panda")


@pytest.fixture(scope="module")
def untrained(gripper):
    torch.manual_seed(0)
    net = EnergyModel()
    # Non-trivial batch-norm statistics, as after training.
    net.train()
    with torch.no_grad():
        for _ in range(3):
            net.object_encoder(torch.randn(8, 64, 3) * 0.05)
            net.energy_from_features(torch.randn(8, 64), torch.randn(8, 64, 3) * 0.1)
    return GraspEBM(net, gripper_local_points(gripper), gripper.widths, {"variant": "test"})


def random_tq(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return np.concatenate([rng.uniform(-0.1, 0.1, (n, 3)), q], axis=1)


def test_energy_gradient_matches_finite_differences(untrained):
    import copy

    # In double precision, so that central differences are accurate.
    ebm = GraspEBM(
        copy.deepcopy(untrained.model).double(),
        untrained.gripper_points.numpy(),
        untrained.widths,
        untrained.config,
    )
    cloud = np.random.default_rng(1).uniform(-0.03, 0.03, (200, 3))
    tq = random_tq(4)
    feats = ebm.object_features(cloud)
    e, g = ebm.energy(cloud, tq, grad=True, features=feats)
    assert e.shape == (4,) and g.shape == (4, 7) and np.isfinite(g).all()
    h = 1e-6
    for k in range(7):
        d = np.zeros(7)
        d[k] = h
        fd = (
            ebm.energy(cloud, tq + d, features=feats) - ebm.energy(cloud, tq - d, features=feats)
        ) / (2 * h)
        assert np.allclose(fd, g[:, k], rtol=1e-4, atol=1e-7), (k, fd, g[:, k])


def test_energy_is_batched_and_checks_its_input(untrained):
    cloud = np.random.default_rng(1).uniform(-0.03, 0.03, (200, 3))
    tq = random_tq(6)
    all_at_once = untrained.energy(cloud, tq)
    one_by_one = np.array([untrained.energy(cloud, tq[i : i + 1])[0] for i in range(6)])
    assert np.allclose(all_at_once, one_by_one, atol=1e-5)
    with pytest.raises(ValueError, match="poses"):
        untrained.energy(cloud, tq[:, :6])
    with pytest.raises(ValueError, match="poses"):
        untrained.energy(cloud, np.full((2, 7), np.nan))
    with pytest.raises(ValueError, match="cloud"):
        untrained.energy(np.zeros((0, 3)), tq)


def test_training_lowers_the_loss_and_ranks_positives_first(tmp_path, gripper):
    rng = np.random.default_rng(0)
    shards = [synthetic_shard(tmp_path, i, rng) for i in range(10)]
    result = train(shards, gripper, TrainConfig(epochs=4, seed=0), progress=False)
    losses = [h["loss"] for h in result.history]
    assert losses[-1] < 0.5 * losses[0], losses
    metrics = evaluate_groups(result.ebm, shards)
    assert metrics["auroc"] > 0.9 and metrics["ranking_accuracy"] > 0.9, metrics


def test_checkpoint_round_trip(tmp_path, untrained):
    path = save_model(
        tmp_path / "m.safetensors",
        untrained.model,
        untrained.gripper_points.numpy(),
        untrained.widths,
        {"gripper": "franka_panda"},
    )
    loaded = load_model(path)
    cloud = np.random.default_rng(2).uniform(-0.03, 0.03, (100, 3))
    tq = random_tq(5)
    assert np.allclose(loaded.energy(cloud, tq), untrained.energy(cloud, tq), atol=1e-6)
    assert loaded.config["gripper"] == "franka_panda"


def test_bad_checkpoints_give_clear_errors(tmp_path, untrained):
    path = save_model(
        tmp_path / "m.safetensors",
        untrained.model,
        untrained.gripper_points.numpy(),
        untrained.widths,
        {},
    )
    with pytest.raises(FileNotFoundError):
        load_model(tmp_path / "missing.safetensors")
    corrupt = tmp_path / "c.safetensors"
    corrupt.write_bytes(path.read_bytes()[:200])
    corrupt.with_suffix(".json").write_text(path.with_suffix(".json").read_text())
    with pytest.raises(ValueError, match="safetensors"):
        load_model(corrupt)
    # Weights of another architecture: drop one tensor.
    from safetensors.torch import load_file, save_file

    tensors = load_file(str(path))
    dropped = next(k for k in tensors if k.startswith("model.mlp") and k.endswith("weight"))
    tensors.pop(dropped)
    other = tmp_path / "o.safetensors"
    save_file(tensors, str(other))
    other.with_suffix(".json").write_text(path.with_suffix(".json").read_text())
    with pytest.raises(
        ValueError, match="do not fit.*" + dropped[len("model.") :].replace(".", r"\.")
    ):
        load_model(other)
    # A wrong shape names the tensor too (it used to surface as an IndexError).
    tensors = load_file(str(path))
    tensors["model.mlp.3.weight"] = tensors["model.mlp.3.weight"][:, :7].contiguous()
    save_file(tensors, str(other))
    with pytest.raises(ValueError, match=r"mlp\.3\.weight"):
        load_model(other)
    cfg = json.loads(path.with_suffix(".json").read_text())
    cfg["format"] = "something/9"
    path.with_suffix(".json").write_text(json.dumps(cfg))
    with pytest.raises(ValueError, match="config"):
        load_model(path)


def test_auroc_of_known_orderings():
    y = np.array([True, True, False, False])
    assert auroc(np.array([4.0, 3.0, 2.0, 1.0]), y) == 1.0
    assert auroc(np.array([1.0, 2.0, 3.0, 4.0]), y) == 0.0
    assert auroc(np.array([1.0, 1.0, 1.0, 1.0]), y) == 0.5
    assert np.isnan(auroc(np.array([1.0, 2.0]), np.array([True, True])))
