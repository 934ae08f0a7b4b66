"""Naive grasp baselines to sanity-check the evaluator and the planners against.

``top_down(cloud)``: the hand points straight down over the cloud's centroid, its fingers closing
along the cloud's narrower horizontal principal axis, fully open, the tool-centre point 3 cm
below the cloud's top (but at least 2 cm above the table). Any gripper: its own tool-centre
point and maximum opening (``gripper=``).
"""

from __future__ import annotations

import numpy as np

from .grasps import GraspSet, default_tcp
from .grippers import DEFAULT_GRIPPER, description_max_width, description_name
from .io import as_cloud


def top_down_pose(points: np.ndarray, table_z: float | None, tcp_local) -> np.ndarray:
    """The hand pose ``(4, 4)`` (world frame) of the naive top-down grasp of ``points``
    ``(n, 3)`` (see the module docstring) for a hand whose tool-centre point is ``tcp_local``
    ``(3,)`` in its own frame; ``table_z`` None: the cloud's lowest point."""
    pts = np.asarray(points, dtype=float)
    table = float(pts[:, 2].min()) if table_z is None else float(table_z)
    centroid = pts.mean(axis=0)
    xy = pts[:, :2] - centroid[:2]
    # The eigenvector of the smaller variance is the narrow side: close the fingers along it.
    _, vecs = np.linalg.eigh(xy.T @ xy / max(len(pts), 1))
    closing = np.array([vecs[0, 0], vecs[1, 0], 0.0])
    approach = np.array([0.0, 0.0, -1.0])
    rot = np.column_stack([np.cross(closing, approach), closing, approach])
    tcp = np.array([centroid[0], centroid[1], max(pts[:, 2].max() - 0.03, table + 0.02)])
    pose = np.eye(4)
    pose[:3, :3] = rot
    pose[:3, 3] = tcp - rot @ np.asarray(tcp_local, dtype=float)
    return pose


def top_down(
    cloud, table_z: float | None = None, width: float | None = None, gripper=None
) -> GraspSet:
    """The naive top-down grasp of a cloud.

    Parameters
    ----------
    cloud : (n, 3) float
        Object points, world frame (+z up), metres.
    table_z : float, optional
        Table height; the cloud's lowest point by default.
    width : float, optional
        Opening, metres; the gripper's maximum opening by default (the Franka hand's 0.08).
    gripper : str or path, optional
        Gripper name or ``gripper.json`` (default: the Franka hand): its tool-centre point.

    Returns
    -------
    GraspSet
        One grasp.
    """
    pts = as_cloud(cloud)
    hand = DEFAULT_GRIPPER if gripper is None else gripper
    tcp_local = default_tcp(hand)
    if width is None:
        width = description_max_width(hand)
    pose = top_down_pose(pts, table_z, tcp_local)
    return GraspSet(
        poses=pose[None],
        widths=np.array([width]),
        scores=np.array([1.0]),
        matching_errors=np.array([np.nan]),
        collision_free=np.array([True]),
        energies=None,
        method="top-down",
        tcp_local=tcp_local,
        gripper=description_name(hand),
    )
