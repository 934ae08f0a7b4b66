"""The Rust core's EBM inference (``steingrasp.ebm.inference.CoreEBM``) against torch's."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from safetensors.torch import load_file, save_file  # noqa: E402
from steingrasp.ebm.checkpoint import load_model, model_paths, save_model  # noqa: E402
from steingrasp.ebm.inference import CoreEBM  # noqa: E402
from steingrasp.ebm.model import EnergyModel, GraspEBM  # noqa: E402

#: Relative tolerance of the core against torch in double precision (issue: 1e-5).
RTOL = 1e-5


def _cloud_and_poses(seed: int = 0, m: int = 16):
    rng = np.random.default_rng(seed)
    cloud = rng.normal(scale=0.03, size=(300, 3)) + [0.5, 0.1, 0.05]
    q = rng.normal(size=(m, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    t = cloud.mean(axis=0) + rng.normal(scale=0.05, size=(m, 3))
    return cloud, np.hstack([t, q])


def _torch_double(ebm: GraspEBM) -> GraspEBM:
    """The same model in float64, the reference for the core (which computes in f64)."""
    return GraspEBM(ebm.model.double(), ebm.gripper_points.double(), ebm.widths, ebm.config)


def _assert_close(core, ref, what):
    scale = max(float(np.abs(ref).max()), 1e-12)
    err = float(np.abs(np.asarray(core) - np.asarray(ref)).max())
    assert err <= RTOL * scale, f"{what}: max error {err:.3g} against scale {scale:.3g}"


def _random_model(tmp_path, seed: int = 1):
    """A randomly initialised model with random batch-norm statistics, saved and reloaded."""
    torch.manual_seed(seed)
    net = EnergyModel()
    with torch.no_grad():
        for m in net.modules():
            if isinstance(m, torch.nn.BatchNorm1d):
                m.running_mean.uniform_(-0.2, 0.2)
                m.running_var.uniform_(0.5, 2.0)
                m.weight.uniform_(0.5, 1.5)
                m.bias.uniform_(-0.1, 0.1)
    grip = np.random.default_rng(seed).normal(scale=0.04, size=(2, 32, 3))
    path = save_model(tmp_path / "random.safetensors", net, grip, [0.04, 0.08], {"variant": "x"})
    return path


@pytest.mark.parametrize("name", ["ycb_group", "ycb_round2"])
def test_core_matches_torch_on_bundled_models(name):
    if not model_paths(name)[0].is_file():
        pytest.skip("no bundled model")
    ref = _torch_double(load_model(name))
    core = CoreEBM(name)
    cloud, tq = _cloud_and_poses()
    widths = np.resize(core.widths, len(tq))
    e_ref, g_ref = ref.energy(cloud, tq, widths, grad=True)
    e, g = core.energy(cloud, tq, widths, grad=True)
    _assert_close(e, e_ref, "energy")
    _assert_close(g, g_ref, "gradient")
    # Against the float32 model that planning used so far: float rounding only.
    e32 = load_model(name).energy(cloud, tq, widths)
    np.testing.assert_allclose(e, e32, rtol=1e-3, atol=1e-3 * np.abs(e32).max())


def test_core_matches_torch_on_random_weights(tmp_path):
    path = _random_model(tmp_path)
    ref = _torch_double(load_model(path))
    core = CoreEBM(path)
    cloud, tq = _cloud_and_poses(seed=3)
    tq[:, 3:] *= 1.7  # unnormalised quaternions: both normalise inside
    widths = np.resize([0.04, 0.08], len(tq))
    feats = core.object_features(cloud)
    e_ref, g_ref = ref.energy(cloud, tq, widths, grad=True)
    e, g = core.energy(None, tq, widths, grad=True, features=feats)
    _assert_close(e, e_ref, "energy")
    _assert_close(g, g_ref, "gradient")
    assert np.array_equal(core.energy(cloud, tq, widths, threads=1), e)


def test_core_rejects_a_wrong_shape_naming_the_tensor(tmp_path):
    path = _random_model(tmp_path)
    tensors = load_file(str(path))
    key = "model.gripper_encoder.conv.3.weight"
    tensors[key] = tensors[key][:, :5].contiguous()
    save_file(tensors, str(path))
    with pytest.raises(ValueError, match=r"model\.gripper_encoder\.conv\.3\.weight"):
        CoreEBM(path)


def test_core_rejects_missing_and_non_finite_tensors(tmp_path):
    path = _random_model(tmp_path)
    tensors = load_file(str(path))
    del tensors["model.mlp.4.running_var"]
    save_file(tensors, str(path))
    with pytest.raises(ValueError, match=r"model\.mlp\.4\.running_var is missing"):
        CoreEBM(path)
    path = _random_model(tmp_path)
    tensors = load_file(str(path))
    tensors["model.object_encoder.head.0.bias"][0] = float("nan")
    save_file(tensors, str(path))
    with pytest.raises(ValueError, match="non-finite"):
        CoreEBM(path)


def test_core_rejects_bad_files_and_inputs(tmp_path):
    path = _random_model(tmp_path)
    bad = tmp_path / "garbage.safetensors"
    bad.write_bytes(b"\x00" * 64)
    bad.with_suffix(".json").write_text(path.with_suffix(".json").read_text())
    with pytest.raises(ValueError, match="safetensors"):
        CoreEBM(bad)
    with pytest.raises(FileNotFoundError):
        CoreEBM(tmp_path / "absent.safetensors")
    core = CoreEBM(path)
    cloud, tq = _cloud_and_poses()
    with pytest.raises(ValueError, match="poses"):
        core.energy(cloud, tq[:, :6])
    with pytest.raises(ValueError, match="cloud"):
        core.energy(np.full((5, 3), np.nan), tq)
