"""Hand frames: homogeneous poses <-> translations and quaternions, and the gripper's TCP.

A pose is a ``(4, 4)`` homogeneous transform ``[[R, t], [0, 0, 0, 1]]`` of the gripper's hand
frame into the cloud's frame ("world", +z up, metres); quaternions are ``(w, x, y, z)``. The
tool-centre point (TCP) is a fixed ``(3,)`` point of the hand frame, from the gripper's
description (``gripper.json`` "tcp").
"""

from __future__ import annotations

import numpy as np


def default_tcp(gripper: str | None = None) -> np.ndarray:
    """The TCP ``(3,)`` in the hand frame of ``gripper`` (default: the bundled default hand),
    from its description."""
    from ..grippers import DEFAULT_GRIPPER, description_tcp

    return description_tcp(gripper or DEFAULT_GRIPPER)


def _known_tcp(gripper: str | None) -> np.ndarray | None:
    """The TCP of a gripper this installation has a description of, else None (a grasp file
    may name a gripper that is not installed here)."""
    try:
        return default_tcp(gripper)
    except (ValueError, OSError):
        return None


def pose_from_tq(t, q) -> np.ndarray:
    """Build homogeneous poses from translations and quaternions.

    Parameters
    ----------
    t : (n, 3) or (3,) array_like of float
        Translations, metres.
    q : (n, 4) or (4,) array_like of float
        Quaternions ``(w, x, y, z)``; normalised here, must be non-zero.

    Returns
    -------
    (n, 4, 4) float64 ndarray, or (4, 4) for unbatched input
        Poses ``[[R, t], [0, 0, 0, 1]]`` mapping the local frame into the parent frame.
    """
    t = np.asanyarray(t, dtype=np.float64)
    q = np.asanyarray(q, dtype=np.float64)
    single = t.ndim == 1 and q.ndim == 1
    t, q = np.atleast_2d(t), np.atleast_2d(q)
    if t.ndim != 2 or t.shape[1] != 3:
        raise ValueError(f"t must have shape (n, 3), got {t.shape}")
    if q.ndim != 2 or q.shape[1] != 4 or len(q) != len(t):
        raise ValueError(f"q must have shape ({len(t)}, 4), got {q.shape}")
    norm = np.linalg.norm(q, axis=1)
    if not np.all(np.isfinite(norm) & (norm > 1e-12)):
        raise ValueError("q must contain finite, non-zero quaternions")
    w, x, y, z = (q / norm[:, None]).T
    poses = np.zeros((len(t), 4, 4))
    poses[:, 0, 0] = 1 - 2 * (y * y + z * z)
    poses[:, 0, 1] = 2 * (x * y - w * z)
    poses[:, 0, 2] = 2 * (x * z + w * y)
    poses[:, 1, 0] = 2 * (x * y + w * z)
    poses[:, 1, 1] = 1 - 2 * (x * x + z * z)
    poses[:, 1, 2] = 2 * (y * z - w * x)
    poses[:, 2, 0] = 2 * (x * z - w * y)
    poses[:, 2, 1] = 2 * (y * z + w * x)
    poses[:, 2, 2] = 1 - 2 * (x * x + y * y)
    poses[:, :3, 3] = t
    poses[:, 3, 3] = 1.0
    return poses[0] if single else poses


def tq_from_pose(poses) -> tuple[np.ndarray, np.ndarray]:
    """Split homogeneous poses into translations and unit quaternions.

    Parameters
    ----------
    poses : (n, 4, 4) or (4, 4) array_like of float
        Poses with rotation blocks that are (close to) proper rotations.

    Returns
    -------
    t : (n, 3) float64 ndarray, or (3,) for unbatched input
        Translations.
    q : (n, 4) float64 ndarray, or (4,) for unbatched input
        Unit quaternions ``(w, x, y, z)`` with ``w >= 0``.
    """
    poses = np.asanyarray(poses, dtype=np.float64)
    single = poses.ndim == 2
    if single:
        poses = poses[None]
    if poses.ndim != 3 or poses.shape[1:] != (4, 4):
        raise ValueError(f"poses must have shape (n, 4, 4), got {poses.shape}")
    q = _quat_from_rotmat(poses[:, :3, :3])
    t = poses[:, :3, 3].copy()
    return (t[0], q[0]) if single else (t, q)


def _quat_from_rotmat(r: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotations -> (n, 4) unit quaternions (w, x, y, z), w >= 0 (Shepperd)."""
    trace = np.trace(r, axis1=1, axis2=2)
    diag = np.stack([trace, r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]], axis=1)
    # Divide by the largest of |w|, |x|, |y|, |z| to stay accurate near 180 degrees.
    case = np.argmax(diag, axis=1)
    largest = np.take_along_axis(diag, case[:, None], axis=1)[:, 0]
    s = 2.0 * np.sqrt(np.maximum(1.0 + 2.0 * largest - trace, 1e-300))  # s = 4 * largest
    q = np.empty((len(r), 4))
    for k in range(4):
        m = case == k
        if m.any():
            q[m] = _shepperd_case(k, r[m], s[m])
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 0] < 0] *= -1.0
    return q


def _shepperd_case(k: int, r: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Quaternion components for Shepperd case k, with s = 4 * (the largest component)."""
    a = (r[:, 2, 1] - r[:, 1, 2]) / s
    b = (r[:, 0, 2] - r[:, 2, 0]) / s
    c = (r[:, 1, 0] - r[:, 0, 1]) / s
    xy = (r[:, 0, 1] + r[:, 1, 0]) / s
    xz = (r[:, 0, 2] + r[:, 2, 0]) / s
    yz = (r[:, 1, 2] + r[:, 2, 1]) / s
    quarter = s / 4.0
    if k == 0:
        return np.stack([quarter, a, b, c], axis=1)
    if k == 1:
        return np.stack([a, quarter, xy, xz], axis=1)
    if k == 2:
        return np.stack([b, xy, quarter, yz], axis=1)
    return np.stack([c, xz, yz, quarter], axis=1)
