"""Gripper meshes placed for a grasp: the parts of a ``steingrasp.gripper/1`` description
(vertices in the hand frame, fingers closed), opened to a width and moved into the world frame
by a ``(4, 4)`` hand pose.
"""

from __future__ import annotations

import math

import numpy as np

_DEFAULT_PART_RGBA = (0.75, 0.75, 0.78, 1.0)  # collision parts carry no colour


def gripper_meshes(description: dict, pose, width: float, visual: bool = True) -> list[tuple]:
    """Place the gripper's part meshes for one grasp in the world frame.

    Parameters
    ----------
    description : dict
        Parsed ``steingrasp.gripper/1`` description (``gripper.json``). Uses ``closing_axis``,
        ``closed_gap`` and ``visual_parts`` (``visual=True``) or ``parts`` (``visual=False``).
    pose : (4, 4) array_like of float
        Hand-frame pose in the world frame: ``world = R @ p_hand + t``.
    width : float
        Finger opening, metres, >= 0. A part with closing sign ``s`` is moved by
        ``s * (width - closed_gap) / 2 * closing_axis`` in the hand frame before ``pose``.
    visual : bool
        Use the detailed visual meshes (True) or the coarse collision meshes (False).

    Returns
    -------
    list of (vertices, faces, rgba)
        One entry per part, in the description's order: ``vertices`` (k, 3) float64 in the
        world frame, ``faces`` (f, 3) int64 vertex indices, ``rgba`` a 4-tuple of floats in
        [0, 1] (a neutral grey for collision parts, which carry no colour).

    Raises
    ------
    ValueError
        For a malformed description, pose or width.
    """
    key = "visual_parts" if visual else "parts"
    axis, closed_gap = _closing_axis_and_gap(description)
    parts = description.get(key)
    if not isinstance(parts, list) or not parts:
        raise ValueError(f"gripper description needs a non-empty list {key!r}")
    pose = _check_pose(pose)
    width = _check_width(width)
    shift = (width - closed_gap) / 2.0 * axis
    meshes = []
    for part in parts:
        local, faces, sign, rgba = _part_arrays(part)
        world = (local + sign * shift) @ pose[:3, :3].T + pose[:3, 3]
        meshes.append((world, faces, rgba))
    return meshes


def _closing_axis_and_gap(description) -> tuple[np.ndarray, float]:
    """Return the unit (3,) closing axis (hand frame) and the closed gap in metres."""
    if not isinstance(description, dict):
        raise ValueError(f"gripper description must be a dict, got {type(description).__name__}")
    missing = [k for k in ("closing_axis", "closed_gap") if k not in description]
    if missing:
        raise ValueError(f"gripper description is missing key(s) {missing}")
    axis = np.asarray(description["closing_axis"], dtype=np.float64)
    norm = float(np.linalg.norm(axis)) if axis.shape == (3,) else 0.0
    if not math.isfinite(norm) or norm < 1e-9:
        raise ValueError(f"closing_axis must be a non-zero 3-vector, got {axis.tolist()}")
    gap = float(description["closed_gap"])
    if not math.isfinite(gap):
        raise ValueError(f"closed_gap must be finite, got {gap}")
    return axis / norm, gap


def _part_arrays(part) -> tuple[np.ndarray, np.ndarray, float, tuple]:
    """Return (vertices (k, 3), faces (f, 3), closing sign, rgba) of one description part."""
    name = part.get("name", "?") if isinstance(part, dict) else "?"
    try:
        verts = np.asarray(part["vertices"], dtype=np.float64)
        faces = np.asarray(part["faces"], dtype=np.int64)
        sign = float(part.get("closing_sign", 0))
        rgba = tuple(float(c) for c in part.get("rgba", _DEFAULT_PART_RGBA))
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ValueError(f"gripper part {name!r} is malformed: {exc}") from None
    if verts.ndim != 2 or verts.shape[1] != 3 or not np.isfinite(verts).all():
        raise ValueError(f"gripper part {name!r}: vertices must be finite, shape (k, 3)")
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise ValueError(f"gripper part {name!r}: faces must have shape (f, 3)")
    if faces.size and (faces.min() < 0 or faces.max() >= len(verts)):
        raise ValueError(f"gripper part {name!r}: face index out of range")
    if len(rgba) != 4:
        raise ValueError(f"gripper part {name!r}: rgba must have 4 entries")
    return verts, faces, sign, rgba


def _check_pose(pose) -> np.ndarray:
    p = np.asarray(pose, dtype=np.float64)
    if p.shape != (4, 4) or not np.isfinite(p).all():
        raise ValueError(f"pose must be a finite (4, 4) array, got shape {p.shape}")
    return p


def _check_width(width) -> float:
    w = float(width)
    if not math.isfinite(w) or w < 0:
        raise ValueError(f"width must be a finite opening >= 0 (metres), got {width!r}")
    return w
