"""An independent collision model of a gripper from its ``gripper.json`` (numpy + scipy only).

Each solid part is a convex hull, written as half-spaces ``A x <= b``; a point's depth in a part
is ``min_k (b_k - A_k x)`` (positive inside, the distance to the nearest face). This does not use
the Rust signed-distance grids, so tests can check them and the planner against it.
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull

GRIPPER_JSON = (
    Path(__file__).resolve().parents[1] / "assets" / "grippers" / "franka_panda" / "gripper.json"
)


@lru_cache(maxsize=4)
def load_description(path: str | Path = GRIPPER_JSON) -> dict:
    """The parsed gripper description."""
    return json.loads(Path(path).read_text())


def part_vertices(width: float, path: str | Path = GRIPPER_JSON) -> list[np.ndarray]:
    """Vertices of each solid part in the hand frame at finger opening ``width``."""
    d = load_description(path)
    axis = np.asarray(d["closing_axis"], dtype=float)
    gap = float(d["closed_gap"])
    out = []
    for part in d["parts"]:
        shift = part["closing_sign"] * (width - gap) / 2.0 * axis
        out.append(np.asarray(part["vertices"], dtype=float) + shift)
    return out


@lru_cache(maxsize=64)
def _local_planes(width: float, path: str) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    planes = []
    for v in part_vertices(width, path):
        eq = ConvexHull(v).equations  # n . x + c <= 0 inside, n unit outward
        planes.append((eq[:, :3].copy(), -eq[:, 3].copy()))
    return tuple(planes)


def world_planes(pose, width: float, path: str | Path = GRIPPER_JSON) -> list:
    """Half-spaces ``(A, b)`` with ``A x <= b`` inside, one pair per part, in the world frame."""
    pose = np.asarray(pose, dtype=float)
    rot, t = pose[:3, :3], pose[:3, 3]
    out = []
    for a, b in _local_planes(float(width), str(path)):
        # x_local = R^T (x - t):  A R^T x <= b + A R^T t
        aw = a @ rot.T
        out.append((aw, b + aw @ t))
    return out


def penetration(points, pose, width: float, path: str | Path = GRIPPER_JSON) -> np.ndarray:
    """(n,) depth of each point in the gripper: max over parts, positive inside, metres."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    depth = np.full(len(pts), -np.inf)
    for a, b in world_planes(pose, width, path):
        depth = np.maximum(depth, np.min(b[None, :] - pts @ a.T, axis=1))
    return depth


def lowest_z(pose, width: float, path: str | Path = GRIPPER_JSON) -> float:
    """The lowest world z of all parts' hull vertices at ``pose`` and ``width``."""
    pose = np.asarray(pose, dtype=float)
    v = np.concatenate(part_vertices(width, path))
    return float((v @ pose[:3, :3].T + pose[:3, 3])[:, 2].min())
