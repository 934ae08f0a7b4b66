"""Gripper descriptions: the data file, the Rust model built from it, and a registry by name.

A gripper lives in ``assets/grippers/<name>/gripper.json`` (format ``steingrasp.gripper/1``,
written by ``scripts/build_gripper_assets.py``). Its signed-distance grids ship beside it as
``sdf-<hash>.bin`` (:func:`ship_sdf_grids`; the bundled grippers have them); a gripper without
them gets its grids built by the Rust core on first use and cached under
:func:`steingrasp.assets.cache_dir`. Shipped grids are only ever read: a shipped file that cannot
be read (truncated, corrupt, from a core with another grid layout) is a ``ValueError``, never
rebuilt over, because in an installed package it is part of the install (the fix is to reinstall,
or :func:`ship_sdf_grids` in a checkout) and silently rewriting it would hide the damage.
"""

from __future__ import annotations

import functools
import hashlib
import json
import shutil
import tempfile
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
    # Grids shipped beside the description (keyed by its hash, so a changed description never
    # reads stale ones) spare the first plan their ~1.5 s build; else the user's cache.
    shipped = _shipped_path(Path(path), data)
    if shipped.is_file():
        gripper = _read_shipped(path, shipped)
        if gripper is None:
            raise ValueError(
                f"{shipped}: the shipped SDF grids of {path} cannot be read (truncated, corrupt or "
                "written by another version of the core); reinstall steingrasp, or in a checkout "
                "rebuild them with steingrasp.grippers.ship_sdf_grids()"
            )
        return gripper, description
    cache = cache_dir() / f"sdf-{description.get('name', 'gripper')}-{_digest(data)}.bin"
    return _core.Gripper(path, str(cache)), description


def _digest(data: bytes) -> str:
    """The key of a description's grids in their file names: its bytes' hash."""
    return hashlib.sha256(data).hexdigest()[:16]


def _shipped_path(path: Path, data: bytes) -> Path:
    """Where the grids of the description ``path`` (its bytes ``data``) ship: beside it."""
    return path.parent / f"sdf-{_digest(data)}.bin"


def _read_shipped(path: str, shipped: Path) -> _core.Gripper | None:
    """The gripper with its grids read from ``shipped``, or None if they cannot be read.

    The core rebuilds a cache it cannot read and writes the new grids back (a temporary file
    renamed over the cache path). Handing it a link to ``shipped`` in a private folder lets it
    read the shipped file while any rewrite lands in that folder, so the shipped file is never
    changed (a copy where links are not allowed). An unreadable file thus costs one discarded
    build before the error; a readable one, nothing.
    """
    with tempfile.TemporaryDirectory(prefix="steingrasp-sdf-") as tmp:
        view = Path(tmp) / shipped.name
        try:
            view.symlink_to(shipped.resolve())
        except OSError:
            shutil.copyfile(shipped, view)
        gripper = _core.Gripper(path, str(view))
    return gripper if gripper.sdf_from_cache else None


def ship_sdf_grids(gripper: str | Path = DEFAULT_GRIPPER) -> Path:
    """Builds the gripper's SDF grids into ``sdf-<hash>.bin`` beside its description (what the
    package ships for the bundled grippers); returns the file. The one writer of shipped grids:
    it replaces a file that cannot be read and keeps one that can."""
    path = description_path(gripper).resolve()
    shipped = _shipped_path(path, path.read_bytes())
    if not shipped.is_file() or _read_shipped(str(path), shipped) is None:
        shipped.unlink(missing_ok=True)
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


def _description_value(gripper, key: str, valid, what: str):
    """``gripper.json``'s ``key``, read from the description alone; ValueError naming the file
    unless ``valid(value)``."""
    path = description_path(gripper)
    value = json.loads(path.read_text()).get(key)
    if not valid(value):
        raise ValueError(f"{path}: {key!r} must be {what}, got {value!r}")
    return value


def description_name(gripper: str | Path = DEFAULT_GRIPPER) -> str:
    """The gripper's name (``gripper.json`` "name"): what a grasp file records as the gripper
    its grasps were planned for."""
    return _description_value(
        gripper, "name", lambda v: isinstance(v, str) and bool(v), "a non-empty string"
    )


def description_max_width(gripper: str | Path = DEFAULT_GRIPPER) -> float:
    """The widest opening, metres (``gripper.json`` "max_width")."""

    def positive(v) -> bool:
        return isinstance(v, (int, float)) and bool(np.isfinite(v)) and v > 0

    return float(_description_value(gripper, "max_width", positive, "a positive number of metres"))


def load_gripper(gripper: str | Path = DEFAULT_GRIPPER) -> _core.Gripper:
    """The Rust gripper model (preshapes, inner surface, SDF grids); loaded once per process."""
    return _load(str(description_path(gripper).resolve()))[0]


def load_description(gripper: str | Path = DEFAULT_GRIPPER) -> dict:
    """The parsed ``gripper.json`` (parts, visual meshes, TCP, preshapes)."""
    return _load(str(description_path(gripper).resolve()))[1]
