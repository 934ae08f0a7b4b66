"""A model's weights with another gripper's point sets: the gripper given as data.

The energy model sees the hand only through points in the hand frame, one set per preshape
(``gripper_points``), and picks a grasp's set by its opening (``widths``). A model trained on
one hand's grasps and used to order another's would otherwise score every grasp as if the first
hand's fingers were where the second's are. :func:`retarget_model` writes a copy whose point
sets and openings are another gripper's; the weights are untouched. Whether that orders the new
hand's grasps well is measured, not assumed (``reports/gripper_choice``). numpy only, no torch.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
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


def model_for_gripper(model, gripper) -> Path:
    """The weights that score ``gripper``'s grasps with ``model``: the model itself when its
    config names that hand, else a retargeted copy (:func:`retarget_model`), written once into
    the cache (``STEINGRASP_CACHE``) under a key of the model's and the description's bytes.

    Parameters
    ----------
    model : str or path
        A bundled model name or a ``.safetensors`` path.
    gripper : steingrasp._core.Gripper
        The hand planned for (its ``name`` and description ``path``).
    """
    from ..grippers import DEFAULT_GRIPPER  # what a config that names no hand was made for

    weights, config = read_config(model)
    if config.get("gripper", DEFAULT_GRIPPER) == gripper.name:
        return weights
    from ..assets import cache_dir

    key = hashlib.sha256(weights.read_bytes() + Path(gripper.path).read_bytes()).hexdigest()
    folder = cache_dir() / "models"
    target = folder / f"{weights.stem}--{gripper.name}-{key[:16]}.safetensors"
    if not (target.is_file() and target.with_suffix(".json").is_file()):
        folder.mkdir(parents=True, exist_ok=True)
        # Written in a private folder and renamed into place: racing workers each write whole
        # files, and the config lands last, so a weights file without one is never read.
        with tempfile.TemporaryDirectory(dir=folder) as tmp:
            made = retarget_model(weights, gripper, Path(tmp) / target.name)
            os.replace(made, target)
            os.replace(made.with_suffix(".json"), target.with_suffix(".json"))
    return target


__all__ = ["model_for_gripper", "retarget_model"]
