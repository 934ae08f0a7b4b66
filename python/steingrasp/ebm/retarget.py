"""A model's weights with another gripper's point sets: the gripper given as data.

The energy model sees the hand only through points in the hand frame, one set per preshape
(``gripper_points``), and picks a grasp's set by its opening (``widths``). A model trained on
one hand's grasps and used to order another's would otherwise score every grasp as if the first
hand's fingers were where the second's are. :func:`retarget_model` writes a copy whose point
sets and openings are another gripper's; the weights are untouched. Whether that orders the new
hand's grasps well is measured, not assumed (``reports/gripper_choice``). numpy only, no torch.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .files import check_weights_path, gripper_local_points, read_config


def retarget_model(model, gripper, out) -> Path:
    """Writes ``out`` (``.safetensors``, with its ``.json``): ``model``'s weights with the point
    sets and preshape openings of ``gripper``.

    Parameters
    ----------
    model : str or path
        A bundled model name or a ``.safetensors`` path.
    gripper : steingrasp._core.Gripper
        The hand the copy scores (:func:`steingrasp.grippers.load_gripper`).
    out : path
        Where to write the copy; must end in ``.safetensors`` and differ from the model.

    Returns
    -------
    Path
        The weights written.

    Raises
    ------
    ValueError
        ``out`` is the model itself or not ``.safetensors``; the model file is unreadable.
    FileNotFoundError
        The model is missing.
    """
    from safetensors import SafetensorError
    from safetensors.numpy import load_file, save_file

    weights, config = read_config(model)
    target = check_weights_path(out)
    if target.resolve() == weights.resolve():
        raise ValueError(f"{target}: the retargeted copy would overwrite its source")
    try:
        tensors = load_file(str(weights))
    except (SafetensorError, OSError, ValueError) as e:
        raise ValueError(f"{weights}: not a readable safetensors file ({e})") from e
    tensors["gripper_points"] = gripper_local_points(gripper).astype(np.float32)
    tensors["widths"] = np.asarray(gripper.widths, dtype=np.float32)
    target.parent.mkdir(parents=True, exist_ok=True)
    save_file(tensors, str(target))
    source = {"model": weights.stem, "gripper": config.get("gripper")}
    cfg = {**config, "gripper": gripper.name, "retargeted_from": source}
    target.with_suffix(".json").write_text(json.dumps(cfg, indent=1) + "\n")
    return target


__all__ = ["retarget_model"]
