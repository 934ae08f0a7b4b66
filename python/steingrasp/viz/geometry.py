"""Scene geometry of the pictures, all in the world frame (metres, +z up): point subsets, the
table rectangle, axes bounds, camera and light directions, draw order and face shading.
"""

from __future__ import annotations

import math

import numpy as np


def _subsample(pts: np.ndarray, limit: int) -> np.ndarray:
    """Return at most ``limit`` rows of (n, 3) ``pts``: a fixed-seed subset, order kept."""
    if len(pts) <= limit:
        return pts
    keep = np.random.default_rng(0).choice(len(pts), size=limit, replace=False)
    return pts[np.sort(keep)]


def _table_corners(pts: np.ndarray, table_z: float | None) -> np.ndarray:
    """(4, 3) corners of a table rectangle under the (n, 3) cloud at z = table_z, or (0, 3)."""
    if table_z is None:
        return np.zeros((0, 3))
    lo, hi = pts[:, :2].min(axis=0), pts[:, :2].max(axis=0)
    margin = max(0.25 * float((hi - lo).max()), 0.02)
    (x0, y0), (x1, y1) = lo - margin, hi + margin
    return np.array([[x0, y0, table_z], [x1, y0, table_z], [x1, y1, table_z], [x0, y1, table_z]])


def _bounds(arrays) -> tuple[np.ndarray, np.ndarray]:
    """Padded (3,) lower and upper corners of all (k, 3) arrays; no axis thinner than 1 cm."""
    stacked = np.concatenate([a for a in arrays if len(a)])
    lo, hi = stacked.min(axis=0), stacked.max(axis=0)
    pad = 0.03 * float((hi - lo).max())
    centre = (lo + hi) / 2.0
    half = np.maximum((hi - lo) / 2.0 + pad, 0.005)
    return centre - half, centre + half


def _eye_direction(elev: float, azim: float) -> np.ndarray:
    """(3,) unit vector from the scene towards matplotlib's camera for (elev, azim) degrees."""
    e, a = math.radians(elev), math.radians(azim)
    return np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])


def _depth_zorder(points: np.ndarray, eye: np.ndarray, lo, hi) -> float:
    """Draw order of an artist at the centroid of (k, 3) ``points``: nearer is larger.

    ``computed_zorder`` is off, so the painter's order between collections is ours: a depth
    along the camera direction, normalised to about [-1, 1] and offset to stay above the table.
    """
    scale = float(np.linalg.norm(np.asarray(hi) - lo)) / 2.0
    centre = (np.asarray(lo) + hi) / 2.0
    return 10.0 + float((points.mean(axis=0) - centre) @ eye) / scale


def _face_shading(verts: np.ndarray, faces: np.ndarray, light: np.ndarray) -> np.ndarray:
    """(f,) brightness in [0.5, 1] of each face of a mesh lit from unit (3,) ``light``."""
    tri = verts[faces]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(normal, axis=1)
    cos = np.abs(normal @ light) / np.where(length > 0, length, 1.0)
    return 0.5 + 0.5 * np.where(length > 0, cos, 1.0)


def _facing(verts: np.ndarray, faces: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """(f,) bool: faces whose outward normal (counter-clockwise winding) faces the camera."""
    tri = verts[faces]
    return np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]) @ eye > 0


def _light_direction(eye: np.ndarray) -> np.ndarray:
    """(3,) unit light direction: from the camera, raised towards +z (world frame)."""
    light = eye + np.array([0.0, 0.0, 0.8])
    return light / np.linalg.norm(light)
