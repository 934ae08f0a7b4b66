"""steingrasp: grasp synthesis from a single partial point cloud.

Annealed Stein ICP (AS-ICP), the paper's hybrid Stein energy-based planner and the default
(AS-ICP's grasps ordered by learned energies), with the numerics in a Rust core
(``steingrasp._core``).

>>> import steingrasp
>>> cloud = steingrasp.load_cloud("cloud.ply")          # (n, 3) world frame, metres, +z up
>>> grasps = steingrasp.plan(cloud, viewpoint=[0, -0.5, 0.4])   # GraspSet, best first
>>> grasps.save("grasps.json")
>>> many = steingrasp.plan_many(["a.ply", "b.ply"])     # one GraspSet per cloud
"""

from ._core import __version__
from .grasps import GraspSet
from .io import load_cloud, save_cloud
from .planning import METHODS, plan, plan_many
from .views import View, render_views

__all__ = [
    "METHODS",
    "GraspSet",
    "View",
    "__version__",
    "load_cloud",
    "plan",
    "plan_many",
    "render_views",
    "save_cloud",
]
