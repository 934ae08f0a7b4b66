"""Model files: weights as safetensors (never pickles) and a JSON config beside them.

``<name>.safetensors`` holds the :class:`~steingrasp.ebm.model.EnergyModel` state dict and the
gripper point sets (``gripper_points``, ``widths``); ``<name>.json`` holds the config
(format, architecture sizes, gripper, training summary).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch

from ..assets import asset_dir
from .model import FEATURE, GRIPPER_POINTS, OBJECT_POINTS, EnergyModel, GraspEBM

#: Format tag of a model's JSON config.
MODEL_FORMAT = "steingrasp.ebm/1"
#: The default of the models shipped in ``assets/models/``: ``ycb_round2``, trained on both rounds
#: of the data loop (``ycb_group``: the first round, AS-ICP's grasps only).
DEFAULT_MODEL = "ycb_round2"


def model_paths(model: str | Path) -> tuple[Path, Path]:
    """``(weights, config)`` paths of a bundled model name or a ``.safetensors`` path."""
    p = Path(model)
    if p.suffix != ".safetensors":
        p = asset_dir() / "models" / f"{model}.safetensors"
    return p, p.with_suffix(".json")


def check_weights_path(path) -> Path:
    """``path`` as a Path; ValueError unless it ends in ``.safetensors``."""
    weights = Path(path)
    if weights.suffix != ".safetensors":
        raise ValueError(f"model path must end in .safetensors, got {weights}")
    return weights


def save_model(path, model: EnergyModel, gripper_points, widths, config: dict) -> Path:
    """Writes ``path`` (.safetensors) and its ``.json`` config; returns the weights path."""
    from safetensors.torch import save_file

    weights = check_weights_path(path)
    weights.parent.mkdir(parents=True, exist_ok=True)
    tensors = {f"model.{k}": v.detach().contiguous() for k, v in model.state_dict().items()}
    tensors["gripper_points"] = torch.as_tensor(np.asarray(gripper_points), dtype=torch.float32)
    tensors["widths"] = torch.as_tensor(np.asarray(widths), dtype=torch.float32)
    save_file(tensors, str(weights))
    cfg = {
        "format": MODEL_FORMAT,
        "feature": FEATURE,
        "object_points": OBJECT_POINTS,
        "gripper_points": GRIPPER_POINTS,
        **config,
    }
    weights.with_suffix(".json").write_text(json.dumps(cfg, indent=1) + "\n")
    return weights


def load_model(model: str | Path = DEFAULT_MODEL) -> GraspEBM:
    """Loads a model: a bundled name (``assets/models/<name>.safetensors``) or a path.

    Raises
    ------
    FileNotFoundError
        The weights or the config file is missing.
    ValueError
        A corrupted file, a config of another format, or weights that do not fit the model.
    """
    from safetensors import SafetensorError
    from safetensors.torch import load_file

    weights, config_path = model_paths(model)
    for p in (weights, config_path):
        if not p.is_file():
            raise FileNotFoundError(f"model file not found: {p}")
    try:
        config = json.loads(config_path.read_text())
    except ValueError as e:
        raise ValueError(f"{config_path}: not valid JSON ({e})") from e
    if not isinstance(config, dict) or config.get("format") != MODEL_FORMAT:
        raise ValueError(f"{config_path}: not a {MODEL_FORMAT} config")
    if config.get("feature") != FEATURE or config.get("gripper_points") != GRIPPER_POINTS:
        raise ValueError(f"{config_path}: made for another architecture ({config})")
    try:
        tensors = load_file(str(weights))
    except (SafetensorError, OSError, ValueError) as e:
        raise ValueError(f"{weights}: not a readable safetensors file ({e})") from e
    net = EnergyModel()
    state = {k[len("model.") :]: v for k, v in tensors.items() if k.startswith("model.")}
    try:
        net.load_state_dict(state, strict=True)
    except RuntimeError as e:
        first = str(e).strip().splitlines()[0]
        raise ValueError(f"{weights}: weights do not fit the model ({first})") from e
    if "gripper_points" not in tensors or "widths" not in tensors:
        raise ValueError(f"{weights}: missing the gripper point sets")
    return GraspEBM(net, tensors["gripper_points"].numpy(), tensors["widths"].numpy(), config)
