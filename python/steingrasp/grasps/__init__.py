"""Grasp sets and the ``steingrasp.grasps/1`` JSON grasp file.

A grasp pose is the pose of the gripper's hand body frame in the cloud's frame ("world", +z up,
metres): the hand's +z axis is the approach direction (palm towards fingertips), the fingers
close along its ±y axis and its origin is at the flange. The tool-centre point (TCP) is a fixed
point of the hand frame, read from the gripper's description (``gripper.json`` "tcp";
``(0, 0, 0.1029)`` m for the Franka hand).

File layout (grasps best first)::

    {"format": "steingrasp.grasps/1", "frame": str, "gripper": str, "method": str,
     "seed": int | null,
     "grasps": [{"pose": 4x4 row-major nested list, "tcp": [x, y, z], "width": float,
                 "score": float, "matching_error": float | null, "energy": float | null,
                 "collision_free": bool}, ...],
     "timing_s": {str: float},
     "meta": {...}}            # optional, free-form JSON object

Modules: :mod:`.grasp_set` (the :class:`GraspSet` type), :mod:`.grasp_file` (the file format:
writing and strictly parsing its JSON object), :mod:`.frames` (pose / quaternion conversion and
the gripper's TCP) and :mod:`.checks` (array checks shared by the type and the file).
"""

from __future__ import annotations

from .frames import default_tcp, pose_from_tq, tq_from_pose
from .grasp_file import GRASP_FORMAT
from .grasp_set import GraspSet

__all__ = ["GRASP_FORMAT", "GraspSet", "default_tcp", "pose_from_tq", "tq_from_pose"]
