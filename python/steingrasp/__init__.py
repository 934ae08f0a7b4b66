"""steingrasp: grasp synthesis from a single partial point cloud.

Annealed Stein ICP (AS-ICP) and, later, a hybrid Stein energy-based planner, with the numerics
in a Rust core (``steingrasp._core``).

>>> import steingrasp
>>> cloud = steingrasp.load_cloud("cloud.ply")          # (n, 3) world frame, metres, +z up
>>> grasps = steingrasp.plan(cloud, method="as-icp")    # GraspSet, best first
>>> grasps.save("grasps.json")
"""

from ._core import __version__
from .grasps import GraspSet
from .io import load_cloud, save_cloud
from .planning import METHODS, plan
from .views import View, render_views

__all__ = [
    "METHODS",
    "GraspSet",
    "View",
    "__version__",
    "load_cloud",
    "plan",
    "render_views",
    "save_cloud",
]
