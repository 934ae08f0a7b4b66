"""Gripper descriptions: the data file, the Rust model built from it, and a registry by name.

A gripper lives in ``assets/grippers/<name>/gripper.json`` (format ``steingrasp.gripper/1``,
written by ``scripts/build_gripper_assets.py``). Its signed-distance grids ship beside it as
``sdf-<hash>.bin`` (:func:`ship_sdf_grids`; the bundled grippers have them); a gripper without
them gets its grids built by the Rust core on first use and cached under
:func:`steingrasp.assets.cache_dir`.
"""

from __future__ import annotations

import functools
import hashlib
import json
from pathlib import Path

import numpy as np

from . import _core
from .assets import asset_dir, cache_dir

DEFAULT_GRIPPER = "franka_panda"


def available_grippers() -> list[str]:
    """Names of the grippers under ``assets/grippers``."""
    root = asset_dir() / "grippers"
    return sorted(p.name for p in root.iterdir() if (p / "gripper.json").is_file())


def description_path(gripper: str | Path) -> Path:
    """The ``gripper.json`` of a gripper given by name, folder or file."""
    p = Path(gripper)
    if p.suffix == ".json" and p.is_file():
        return p
    if p.is_dir() and (p / "gripper.json").is_file():
        return p / "gripper.json"
    candidate = asset_dir() / "grippers" / str(gripper) / "gripper.json"
    if candidate.is_file():
        return candidate
    raise ValueError(
        f"unknown gripper {str(gripper)!r}; available: {', '.join(available_grippers())} "
        "(or pass the path of a gripper.json)"
    )


@functools.lru_cache(maxsize=8)
def _load(path: str) -> tuple[_core.Gripper, dict]:
    data = Path(path).read_bytes()
    description = json.loads(data)
    digest = hashlib.sha256(data).hexdigest()[:16]
    # Grids shipped beside the description (keyed by its hash, so a changed description never
    # reads stale ones) spare the first plan their ~1.5 s build; else the user's cache.
    shipped = Path(path).parent / f"sdf-{digest}.bin"
    cache = (
        shipped
        if shipped.is_file()
        else (cache_dir() / f"sdf-{description.get('name', 'gripper')}-{digest}.bin")
    )
    return _core.Gripper(path, str(cache)), description


def ship_sdf_grids(gripper: str | Path = DEFAULT_GRIPPER) -> Path:
    """Builds the gripper's SDF grids into ``sdf-<hash>.bin`` beside its description (what the
    package ships for the bundled grippers); returns the file."""
    path = description_path(gripper).resolve()
    data = path.read_bytes()
    shipped = path.parent / f"sdf-{hashlib.sha256(data).hexdigest()[:16]}.bin"
    if not shipped.is_file():
        _core.Gripper(str(path), str(shipped))
    return shipped


@functools.lru_cache(maxsize=8)
def _tcp_of(path: str) -> tuple[float, float, float]:
    tcp = json.loads(Path(path).read_text()).get("tcp")
    try:
        x, y, z = (float(v) for v in tcp)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{path}: 'tcp' must be 3 numbers, got {tcp!r}") from e
    return x, y, z


def description_tcp(gripper: str | Path = DEFAULT_GRIPPER) -> np.ndarray:
    """The tool-centre point ``(3,)`` in the hand frame, metres (``gripper.json`` "tcp"), read
    from the description alone (no SDF grids are loaded)."""
    return np.array(_tcp_of(str(description_path(gripper).resolve())))


def load_gripper(gripper: str | Path = DEFAULT_GRIPPER) -> _core.Gripper:
    """The Rust gripper model (preshapes, inner surface, SDF grids); loaded once per process."""
    return _load(str(description_path(gripper).resolve()))[0]


def load_description(gripper: str | Path = DEFAULT_GRIPPER) -> dict:
    """The parsed ``gripper.json`` (parts, visual meshes, TCP, preshapes)."""
    return _load(str(description_path(gripper).resolve()))[1]
