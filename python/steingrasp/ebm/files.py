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


def checked_cloud(cloud):
    """An object cloud as float32 ``(n, 3)``; ValueError unless finite and non-empty (both
    inference paths take the same input)."""
    import numpy as np

    pts = np.asarray(cloud, dtype=np.float32)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) == 0 or not np.isfinite(pts).all():
        raise ValueError(f"cloud must be a finite non-empty (n, 3) array, got {pts.shape}")
    return pts


def checked_poses(poses, widths, model_widths):
    """``(tq (m, 7) float64, preshape index (m,))`` of poses ``(t, q)`` and their openings
    (default: the widest preshape), the index being the nearest of ``model_widths``;
    ValueError on a malformed array."""
    import numpy as np

    tq = np.asarray(poses, dtype=np.float64)
    if tq.ndim != 2 or tq.shape[1] != 7 or not np.isfinite(tq).all():
        raise ValueError(f"poses must be a finite (m, 7) array of (t, q), got {tq.shape}")
    w = np.full(len(tq), np.max(model_widths)) if widths is None else widths
    return tq, nearest_preshape(w, model_widths)


def nearest_preshape(widths, model_widths):
    """Index ``(m,)`` of the preshape of ``model_widths`` nearest to each opening."""
    import numpy as np

    w = np.asarray(widths, dtype=float).reshape(-1, 1)
    return np.abs(w - np.asarray(model_widths, dtype=float)[None, :]).argmin(axis=1)


def object_subset(cloud, count: int = OBJECT_POINTS, seed: int = 0):
    """A seeded subset of ``count`` points of a cloud ``(n, 3)`` (with repeats if n < count),
    float32."""
    import numpy as np

    rng = np.random.default_rng(seed)
    idx = rng.choice(len(cloud), count, replace=len(cloud) < count)
    return np.asarray(cloud, dtype=np.float32)[idx]


def gripper_local_points(gripper, count: int = GRIPPER_POINTS, seed: int = 0):
    """``(P, count, 3)`` hand-frame points per preshape: half from the pads' inner surface, half
    from the hull, a fixed seeded subset (the same for every call)."""
    import numpy as np

    rng = np.random.default_rng(seed)
    out = []
    for k in range(len(gripper.widths)):
        inner = np.asarray(gripper.inner_surface(k))
        hull = np.asarray(gripper.hull_vertices(k))
        a = inner[rng.choice(len(inner), count // 2, replace=len(inner) < count // 2)]
        b = hull[rng.choice(len(hull), count - count // 2, replace=len(hull) < count - count // 2)]
        out.append(np.concatenate([a, b]))
    return np.stack(out)


__all__ = [
    "DEFAULT_MODEL",
    "FEATURE",
    "GRIPPER_POINTS",
    "MODEL_FORMAT",
    "OBJECT_POINTS",
    "check_weights_path",
    "checked_cloud",
    "checked_poses",
    "gripper_local_points",
    "nearest_preshape",
    "model_paths",
    "object_subset",
    "read_config",
]
