"""The energy-based grasp model (DESIGN.md, "EBM"): low energy = a grasp likely to hold.

:class:`~steingrasp.ebm.model.GraspEBM` scores hand poses on an object cloud;
:func:`~steingrasp.ebm.train.train` fits it to simulated outcomes;
:func:`~steingrasp.ebm.checkpoint.load_model` reads weights (safetensors) and their JSON config;
:func:`~steingrasp.ebm.landscape.render_landscape` draws the energy over top-down grasps.
"""

from .checkpoint import DEFAULT_MODEL, load_model, save_model
from .model import EnergyModel, GraspEBM

__all__ = ["DEFAULT_MODEL", "EnergyModel", "GraspEBM", "load_model", "save_model"]
