"""Grasps in the ecosystem's formats: graspnetAPI's ``GraspGroup`` array, a ROS
``geometry_msgs/PoseArray``-style JSON, and a plain array of 4×4 poses.

Frames. A steingrasp grasp is the pose of the **hand frame** (+z approach, fingers closing along
±y, origin at the flange) and its **TCP** (the point between the pads, ``tcp_local`` in the hand
frame). ``frame="tcp"`` gives the TCP frame instead: the same axes, the origin at the TCP.

graspnetAPI (``graspnetAPI.grasp.Grasp``) describes a grasp by a rotation whose **x axis is the
approach** and y axis the closing direction (z completes the frame), a translation at the grasp
centre, and ``depth``, the distance from that centre to the fingertips along the approach. Here
the centre is the TCP, so ``R_graspnet = R_hand · M`` with ``M = [e_z | e_y | −e_x]`` and
``depth`` is the fingertips' distance beyond the TCP, read from the gripper's hull. A row is
``[score, width, height, depth, R (9, row-major), translation (3), object_id]``, float32.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .grasps import GraspSet, pose_from_tq, tq_from_pose
from .io import atomic_write

#: Length of a graspnetAPI grasp row.
GRASPNET_ROW = 17
#: Columns of the hand frame in graspnetAPI's gripper frame: x = approach (hand +z), y = closing
#: (hand +y), z = x × y (hand −x).
HAND_TO_GRASPNET = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
#: graspnetAPI's finger height (its ``RectGrasp.to_grasp`` default), metres: the hand's pads are
#: about as tall.
GRASPNET_HEIGHT = 0.02
#: Names of the export formats (``steingrasp plan --format``).
FORMATS = ("json", "graspnet", "posearray", "poses")
FRAMES = ("hand", "tcp")


def fingertip_depth(gripper=None) -> float:
    """How far the fingertips reach beyond the TCP along the approach, metres (from the hull of
    the widest preshape)."""
    from .grippers import DEFAULT_GRIPPER, load_gripper

    g = load_gripper(gripper or DEFAULT_GRIPPER)
    top = float(np.asarray(g.hull_vertices(len(g.widths) - 1))[:, 2].max())
    return top - float(np.asarray(g.tcp)[2])


def frame_poses(grasps: GraspSet, frame: str = "hand") -> np.ndarray:
    """``(n, 4, 4)`` world poses of the hand frame (``"hand"``) or of the TCP frame (``"tcp"``:
    same axes, origin at the TCP)."""
    if frame not in FRAMES:
        raise ValueError(f"frame must be one of {FRAMES}, got {frame!r}")
    poses = np.array(grasps.poses, dtype=float)
    if frame == "tcp":
        poses[:, :3, 3] = grasps.tcp
    return poses


def to_graspnet(grasps: GraspSet, object_id: int = -1, depth: float | None = None) -> np.ndarray:
    """graspnetAPI's ``GraspGroup`` array ``(n, 17)`` float32 of ``grasps`` (best first), with the
    TCP as the grasp centre (module docstring). ``depth`` defaults to the fingertips' reach beyond
    the TCP of the grasps' gripper."""
    n = len(grasps)
    depth = fingertip_depth(grasps.gripper) if depth is None else float(depth)
    rot = np.asarray(grasps.poses)[:, :3, :3] @ HAND_TO_GRASPNET
    out = np.zeros((n, GRASPNET_ROW), dtype=np.float32)
    out[:, 0] = grasps.scores
    out[:, 1] = grasps.widths
    out[:, 2] = GRASPNET_HEIGHT
    out[:, 3] = depth
    out[:, 4:13] = rot.reshape(n, 9)
    out[:, 13:16] = grasps.tcp
    out[:, 16] = object_id
    return out


def from_graspnet(array, gripper: str | None = None, method: str = "graspnet") -> GraspSet:
    """A :class:`GraspSet` of a graspnetAPI array ``(n, 17)`` (rows as :func:`to_graspnet`
    writes them; the translation taken as the TCP of ``gripper``). Its collision flags are
    unknown and set False. ValueError on a malformed array."""
    from .grasps import default_tcp

    a = np.asarray(array, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != GRASPNET_ROW:
        raise ValueError(f"a graspnet array must have shape (n, {GRASPNET_ROW}), got {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError("a graspnet array must be finite")
    n = len(a)
    rot_g = a[:, 4:13].reshape(n, 3, 3)
    rot = rot_g @ HAND_TO_GRASPNET.T
    err = np.abs(rot @ np.swapaxes(rot, 1, 2) - np.eye(3)).max() if n else 0.0
    if err > 1e-4:
        raise ValueError(f"graspnet rotations must be orthonormal (error {err:.2g})")
    rot = _nearest_rotations(rot)  # float32 rows: snap back onto SO(3)
    tcp_local = default_tcp(gripper)
    poses = np.tile(np.eye(4), (n, 1, 1))
    poses[:, :3, :3] = rot
    poses[:, :3, 3] = a[:, 13:16] - np.einsum("nij,j->ni", rot, tcp_local)
    from .grippers import DEFAULT_GRIPPER

    return GraspSet(
        poses=poses,
        widths=a[:, 1].copy(),
        scores=a[:, 0].copy(),
        matching_errors=np.full(n, np.nan),
        collision_free=np.zeros(n, dtype=bool),
        energies=None,
        gripper=gripper or DEFAULT_GRIPPER,
        method=method,
        tcp_local=tcp_local,
    )


def _nearest_rotations(rot: np.ndarray) -> np.ndarray:
    """The nearest proper rotation to each matrix ``(n, 3, 3)`` (SVD, determinant +1)."""
    u, _, vt = np.linalg.svd(rot)
    u[:, :, -1] *= np.sign(np.linalg.det(u @ vt))[:, None]
    return u @ vt


def to_posearray(grasps: GraspSet, frame: str = "hand", frame_id: str = "world") -> dict:
    """A ``geometry_msgs/PoseArray``-style dict: ``header.frame_id`` and ``poses`` with
    ``position`` (x, y, z) and ``orientation`` (x, y, z, w, as ROS orders them), plus the widths
    and scores beside (best first)."""
    poses = frame_poses(grasps, frame)
    t, q = tq_from_pose(poses)
    return {
        "header": {"frame_id": frame_id},
        "frame": frame,
        "poses": [
            {
                "position": dict(zip("xyz", map(float, p), strict=True)),
                "orientation": {
                    "x": float(r[1]),
                    "y": float(r[2]),
                    "z": float(r[3]),
                    "w": float(r[0]),
                },
            }
            for p, r in zip(t, q, strict=True)
        ],
        "widths": [float(w) for w in grasps.widths],
        "scores": [float(s) for s in grasps.scores],
    }


def from_posearray(d: dict, gripper: str | None = None) -> GraspSet:
    """The inverse of :func:`to_posearray` (its ``frame`` says whether the poses are hand or TCP
    frames; widths and scores if present, else the widest opening and 0)."""
    from .grasps import default_tcp
    from .grippers import DEFAULT_GRIPPER

    try:
        frame = d.get("frame", "hand")
        rows = d["poses"]
        t = np.array([[p["position"][k] for k in "xyz"] for p in rows], dtype=float).reshape(-1, 3)
        q = np.array([[p["orientation"][k] for k in "wxyz"] for p in rows], dtype=float)
    except (KeyError, TypeError, AttributeError) as e:
        raise ValueError(f"not a PoseArray-style object: {e!r}") from e
    n = len(t)
    q = q.reshape(n, 4)
    if frame not in FRAMES:
        raise ValueError(f"frame must be one of {FRAMES}, got {frame!r}")
    poses = pose_from_tq(t, q) if n else np.zeros((0, 4, 4))
    tcp_local = default_tcp(gripper)
    if frame == "tcp" and n:
        poses[:, :3, 3] -= np.einsum("nij,j->ni", poses[:, :3, :3], tcp_local)
    widths = np.asarray(d.get("widths", np.full(n, 0.08)), dtype=float)
    return GraspSet(
        poses=poses,
        widths=widths,
        scores=np.asarray(d.get("scores", np.zeros(n)), dtype=float),
        matching_errors=np.full(n, np.nan),
        collision_free=np.zeros(n, dtype=bool),
        energies=None,
        gripper=gripper or DEFAULT_GRIPPER,
        method="posearray",
        tcp_local=tcp_local,
    )


def save_grasps(grasps: GraspSet, path, fmt: str = "json", frame: str = "hand") -> Path:
    """Writes ``grasps`` to ``path`` in ``fmt`` (:data:`FORMATS`): ``json`` the steingrasp grasp
    file, ``graspnet`` a ``.npy`` GraspGroup array, ``posearray`` a PoseArray-style JSON,
    ``poses`` a ``.npy`` of ``(n, 4, 4)`` poses in ``frame``; written with
    :func:`steingrasp.io.atomic_write` (a regular file atomically, a device or a pipe directly)."""
    import io

    path = Path(path)
    if fmt not in FORMATS:
        raise ValueError(f"format must be one of {FORMATS}, got {fmt!r}")
    if fmt == "json":
        grasps.save(path)
        return path
    if fmt == "posearray":
        return atomic_write(path, json.dumps(to_posearray(grasps, frame), indent=1) + "\n")
    array = to_graspnet(grasps) if fmt == "graspnet" else frame_poses(grasps, frame)
    buf = io.BytesIO()
    np.save(buf, array, allow_pickle=False)
    return atomic_write(path, buf.getvalue())


__all__ = [
    "FORMATS",
    "FRAMES",
    "fingertip_depth",
    "frame_poses",
    "from_graspnet",
    "from_posearray",
    "save_grasps",
    "to_graspnet",
    "to_posearray",
]
