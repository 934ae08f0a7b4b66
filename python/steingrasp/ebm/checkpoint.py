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

from .files import (
    DEFAULT_MODEL,
    FEATURE,
    GRIPPER_POINTS,
    MODEL_FORMAT,
    OBJECT_POINTS,
    check_weights_path,
    model_paths,
    read_config,
)
from .model import EnergyModel, GraspEBM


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

    weights, config = read_config(model)
    try:
        tensors = load_file(str(weights))
    except (SafetensorError, OSError, ValueError) as e:
        raise ValueError(f"{weights}: not a readable safetensors file ({e})") from e
    net = EnergyModel()
    state = {k[len("model.") :]: v for k, v in tensors.items() if k.startswith("model.")}
    try:
        net.load_state_dict(state, strict=True)
    except RuntimeError as e:
        # torch's first line is a header; the next ones name the tensors ("size mismatch for
        # mlp.3.weight: ...", "Missing key(s) in state_dict: ...").
        lines = [ln.strip() for ln in str(e).strip().splitlines() if ln.strip()]
        detail = lines[1] if len(lines) > 1 else (lines[0] if lines else "")
        raise ValueError(f"{weights}: weights do not fit the model ({detail})") from e
    if "gripper_points" not in tensors or "widths" not in tensors:
        raise ValueError(f"{weights}: missing the gripper point sets")
    return GraspEBM(net, tensors["gripper_points"].numpy(), tensors["widths"].numpy(), config)


__all__ = [
    "DEFAULT_MODEL",
    "MODEL_FORMAT",
    "check_weights_path",
    "load_model",
    "model_paths",
    "save_model",
]
