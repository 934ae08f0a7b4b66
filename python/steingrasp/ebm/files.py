"""Model files without torch: where a model's weights and config live, and the config's checks.

``<name>.safetensors`` holds the weights, ``<name>.json`` the config (format, architecture
sizes, gripper, training summary). A bundled name resolves to ``assets/models/<name>``.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..assets import asset_dir

#: Format tag of a model's JSON config.
MODEL_FORMAT = "steingrasp.ebm/1"
#: The default of the models shipped in ``assets/models/``: ``ycb_round2``, trained on both rounds
#: of the data loop (``ycb_group``: the first round, AS-ICP's grasps only).
DEFAULT_MODEL = "ycb_round2"
#: Points of the object cloud fed to the encoder (a seeded subset, with repeats if fewer).
OBJECT_POINTS = 256
#: Points of the gripper cloud per preshape (a fixed subset of inner-surface and hull points).
#: The gripper encoder runs every SVGD iteration on every particle, so it is kept small.
GRIPPER_POINTS = 32
#: Width of each encoder's output feature (docs/design.md: 64).
FEATURE = 64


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


def read_config(model: str | Path) -> tuple[Path, dict]:
    """``(weights path, config)`` of a model, both files checked to exist.

    Raises
    ------
    FileNotFoundError
        The weights or the config file is missing.
    ValueError
        The config is not JSON, of another format, or made for another architecture.
    """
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
    return weights, config


def object_subset(cloud, count: int = OBJECT_POINTS, seed: int = 0):
    """A seeded subset of ``count`` points of a cloud ``(n, 3)`` (with repeats if n < count),
    float32."""
    import numpy as np

    rng = np.random.default_rng(seed)
    idx = rng.choice(len(cloud), count, replace=len(cloud) < count)
    return np.asarray(cloud, dtype=np.float32)[idx]


__all__ = [
    "DEFAULT_MODEL",
    "FEATURE",
    "GRIPPER_POINTS",
    "MODEL_FORMAT",
    "OBJECT_POINTS",
    "check_weights_path",
    "model_paths",
    "object_subset",
    "read_config",
]
