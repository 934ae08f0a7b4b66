"""The energy-based grasp model (docs/design.md, "EBM"): low energy = a grasp likely to hold.

:class:`~steingrasp.ebm.model.GraspEBM` scores hand poses on an object cloud (torch);
:class:`~steingrasp.ebm.inference.CoreEBM` computes the same energies in the Rust core, without
torch; :func:`~steingrasp.ebm.train.train` fits a model to simulated outcomes;
:func:`~steingrasp.ebm.checkpoint.load_model` reads weights (safetensors) and their JSON config;
:func:`~steingrasp.ebm.landscape.render_landscape` draws the energy over top-down grasps.

The torch parts load on first use, so ``steingrasp.ebm.files`` and ``steingrasp.ebm.inference``
import without torch.
"""

from __future__ import annotations

import importlib

from .files import DEFAULT_MODEL

_LAZY = {
    "load_model": "checkpoint",
    "save_model": "checkpoint",
    "EnergyModel": "model",
    "GraspEBM": "model",
    "CoreEBM": "inference",
}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["DEFAULT_MODEL", "CoreEBM", "EnergyModel", "GraspEBM", "load_model", "save_model"]
