"""The energy models the learned methods load, cached per process."""

from __future__ import annotations

import functools
import time

import numpy as np


@functools.lru_cache(maxsize=4)
def _cached_model(path: str):
    from ..ebm import load_model

    return load_model(path)


def get_model(model=None) -> tuple[object, float]:
    """The torch EBM ``model`` (a bundled name or a ``.safetensors`` path; None: the default
    model), cached per process, and the seconds this call spent loading it, including the first
    import of torch."""
    t0 = time.perf_counter()
    from ..ebm.checkpoint import DEFAULT_MODEL, model_paths

    ebm = _cached_model(str(model_paths(model or DEFAULT_MODEL)[0].resolve()))
    return ebm, time.perf_counter() - t0


@functools.lru_cache(maxsize=8)
def _cached_core_model(path: str):
    from ..ebm.inference import CoreEBM

    return CoreEBM(path)


#: ``(weights, gripper name, description, their mtimes) -> the weights that score that hand``.
_FOR_GRIPPER: dict[tuple, str] = {}


def _weights_for(path, gripper) -> str:
    """:func:`~steingrasp.ebm.retarget.model_for_gripper`, once per model, hand and version of
    both files in a process (it reads and hashes both)."""
    from pathlib import Path

    files = (Path(path), Path(gripper.path))
    key = (*map(str, files), gripper.name, *(p.stat().st_mtime_ns for p in files if p.is_file()))
    if key not in _FOR_GRIPPER or not Path(_FOR_GRIPPER[key]).is_file():
        from ..ebm.retarget import model_for_gripper

        _FOR_GRIPPER[key] = str(model_for_gripper(path, gripper).resolve())
    return _FOR_GRIPPER[key]


def get_core_model(model=None, gripper=None) -> tuple[object, float]:
    """As :func:`get_model`, the energy computed in the Rust core (no torch): what the learned
    methods use. Same energies as torch's up to float rounding (``tests/test_ebm_core.py``).

    ``gripper`` (a loaded ``steingrasp._core.Gripper``): the hand whose grasps are scored. A
    model made for another hand scores them with this hand's point sets and openings
    (:func:`~steingrasp.ebm.retarget.model_for_gripper`): the Franka's models ordered the
    2F-85's validation grasps far better so (``reports/gripper_choice``)."""
    t0 = time.perf_counter()
    from ..ebm.files import DEFAULT_MODEL, model_paths

    path = model_paths(model or DEFAULT_MODEL)[0].resolve()
    if gripper is not None:
        path = _weights_for(path, gripper)
    ebm = _cached_core_model(str(path))
    return ebm, time.perf_counter() - t0


def model_pairs(pairs) -> tuple:
    """``pairs`` of (model, weight) as a tuple; ValueError on an empty list, a malformed pair
    or a weight that is not finite and >= 0."""
    try:
        out = tuple((str(m), float(w)) for m, w in pairs)
    except (TypeError, ValueError) as e:
        raise ValueError(f"rerank_models must be (model, weight) pairs, got {pairs!r}") from e
    if not out:
        raise ValueError("rerank_models must name at least one model")
    for name, w in out:
        if not (np.isfinite(w) and w >= 0):
            raise ValueError(f"rerank_models weight of {name} must be finite and >= 0, got {w}")
    if sum(w for _, w in out) <= 0:
        raise ValueError("rerank_models weights must not all be 0")
    return out


__all__ = ["get_core_model", "get_model", "model_pairs"]
