"""A grasp-near-the-middle term for the default's order on long clouds.

A hand that closes far from the middle of a long object holds it against the object's own
weight as a lever arm: the lift and the shake turn it about the pads until it slips. Where the
observed cloud is long (its long horizontal side more than :data:`MIDDLE_ELONGATION` times its
short one), the term is the distance of the grasp's tool-centre point from the cloud's centroid
along the long side, as a fraction of the half length (clipped to 0-1); on other clouds it is 0.
The default's order may add it, weighted, to the models' normalised energy
(``steingrasp.methods.rerank.MIDDLE_WEIGHT``; off: tried on validation and not picked,
``reports/validation_extra2``; ``middle_weight=`` turns it on for a plan).

Frames: the cloud and the poses in the planning frame (z up, normal to the table), metres.
"""

from __future__ import annotations

import numpy as np

from ..grasps import pose_from_tq

#: Clouds whose long horizontal side (2nd to 98th percentile along the principal axis) exceeds
#: this multiple of the short side get the term.
MIDDLE_ELONGATION = 2.0
#: Half sides below this (metres) count as this, so that a degenerate cloud divides by no zero.
_MIN_HALF = 1e-3


def long_axis(cloud: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, float]:
    """``(centroid_xy (2,), axis (2,), half_length, half_width)`` of ``cloud`` ``(n, 3)``: the
    horizontal principal axis and the half extents (2nd-98th percentile) along and across it."""
    xy = np.asarray(cloud, float)[:, :2]
    centroid = xy.mean(axis=0)
    rel = xy - centroid
    _, vecs = np.linalg.eigh(rel.T @ rel / max(len(rel), 1))
    halves = []
    for axis in (vecs[:, 1], vecs[:, 0]):
        lo, hi = np.percentile(rel @ axis, [2, 98])
        halves.append(max(0.5 * float(hi - lo), _MIN_HALF))
    return centroid, vecs[:, 1], halves[0], halves[1]


def middle_offsets(
    cloud: np.ndarray, poses: np.ndarray, tcp, elongation: float = MIDDLE_ELONGATION
) -> np.ndarray:
    """The term ``(m,)`` in 0-1 of each hand pose (planning frame) for the hand whose
    tool-centre point is ``tcp`` ``(3,)`` in its own frame: the TCP's offset from the centroid
    along the long side over the half length where the cloud is long, else 0. ``poses``:
    ``(m, 4, 4)`` matrices or the core's ``(m, 7)`` states (translation, quaternion w-x-y-z)."""
    poses = np.asarray(poses, float)
    if poses.ndim == 2 and poses.shape[1] == 7:
        poses = pose_from_tq(poses[:, :3], poses[:, 3:]) if len(poses) else poses
    poses = poses.reshape(-1, 4, 4)
    if len(poses) == 0 or len(cloud) < 2:
        return np.zeros(len(poses))
    centroid, axis, half_length, half_width = long_axis(cloud)
    if half_length <= elongation * half_width:
        return np.zeros(len(poses))
    points = poses[:, :3, :3] @ np.asarray(tcp, float) + poses[:, :3, 3]
    return np.clip(np.abs((points[:, :2] - centroid) @ axis) / half_length, 0.0, 1.0)


__all__ = ["MIDDLE_ELONGATION", "long_axis", "middle_offsets"]
