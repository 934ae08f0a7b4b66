"""Heuristic grasp proposals for one view of an object on a table.

Random initial orientations rarely produce the grasps that work on a table, so these families
are proposed directly, each a hand pose (4, 4) in the world frame (+z up; hand +z is the
approach, the fingers close along hand ±y):

- **top-down**: the approach straight down, the fingers closing across the object's narrow
  horizontal axis, its wide axis and the two diagonals; the TCP over the estimated centre, the
  visible points' centroid and, for elongated objects, a quarter of the length to each side;
  the fingertips 1.5, 2.5 and 3.5 cm below the observed top (never lower than
  :data:`TABLE_GAP` above the table);
- **side**: the approach horizontal, from the camera's side and turned by ±45° and ±90°
  (never from behind the unseen surface), the fingers closing horizontally, the TCP at the
  estimated centre at two heights and three depths;
- **antipodal**: pairs of observed points whose normals face away from each other along the
  line between them (two faces of a box seen at an angle), closed along that line, approached
  from above or from the camera's side.

Only numpy is used. The proposals are scored and ranked by the planner's own checks
(:meth:`steingrasp._core.SteinIcp.rank`: collision with the points, the table and the unseen
space; points between the pads; matching error), as AS-ICP's particles are.
"""

from __future__ import annotations

import numpy as np

#: Fingertip depths below the observed top of the object for top-down proposals, m.
TOP_DOWN_DEPTHS = (0.015, 0.025, 0.035)
#: The fingertips stay this far above the table, m (the planner's table clearance is 3 mm).
TABLE_GAP = 0.006
#: Side proposals: approach turns from the camera's direction, degrees.
SIDE_TURNS_DEG = (0.0, 45.0, -45.0, 90.0, -90.0)
#: Side proposals: TCP offsets along the approach from the estimated centre, m.
SIDE_DEPTHS = (-0.01, 0.0, 0.01)
#: Antipodal pairs: at most this many points are paired (a seeded subset), the pair distance
#: lies within the hand's opening, the normals within this angle of the pair line.
ANTIPODAL_POINTS = 384
ANTIPODAL_MAX_ANGLE_DEG = 30.0
ANTIPODAL_MAX_PAIRS = 24
#: Neighbours of the normal estimate.
NORMAL_NEIGHBOURS = 12


def _frame(approach: np.ndarray, closing: np.ndarray) -> np.ndarray:
    """Rotation (3, 3) with hand z along ``approach`` and hand y along ``closing`` (made
    orthogonal to the approach)."""
    z = approach / np.linalg.norm(approach)
    y = closing - (closing @ z) * z
    y /= np.linalg.norm(y)
    return np.column_stack([np.cross(y, z), y, z])


def _pose(rot: np.ndarray, tcp: np.ndarray, tcp_local: np.ndarray) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = rot
    pose[:3, 3] = tcp - rot @ tcp_local
    return pose


def fingertip_offset(tcp_local, fingertip_z: float) -> float:
    """How far the fingertips reach past the TCP along the approach, m."""
    return float(fingertip_z - np.asarray(tcp_local, float)[2])


def estimate_normals(points: np.ndarray, viewpoint, k: int = NORMAL_NEIGHBOURS) -> np.ndarray:
    """Unit normals (n, 3) of ``points`` (n, 3) from the PCA of their ``k`` nearest neighbours
    (brute force: meant for a few hundred points), turned towards ``viewpoint``."""
    d2 = ((points[:, None, :] - points[None, :, :]) ** 2).sum(axis=2)
    idx = np.argsort(d2, axis=1)[:, : min(k, len(points))]
    nb = points[idx] - points[idx].mean(axis=1, keepdims=True)
    _, vecs = np.linalg.eigh(np.einsum("nki,nkj->nij", nb, nb))
    normals = vecs[:, :, 0]
    towards = np.asarray(viewpoint, float) - points
    flip = np.einsum("ij,ij->i", normals, towards) < 0
    normals[flip] *= -1.0
    return normals


def top_down(points, table_z, centre, tcp_local, fingertip_z) -> list[np.ndarray]:
    """Top-down proposals (module docstring)."""
    xy = points[:, :2] - points[:, :2].mean(axis=0)
    vals, vecs = np.linalg.eigh(xy.T @ xy / len(points))
    narrow, wide = vecs[:, 0], vecs[:, 1]
    proj = xy @ wide
    length = float(proj.max() - proj.min())
    angles = [narrow, wide, (narrow + wide) / np.sqrt(2), (narrow - wide) / np.sqrt(2)]
    centroid = points.mean(axis=0)
    spots = [np.asarray(centre, float)[:2], centroid[:2]]
    if vals[1] > 4.0 * max(vals[0], 1e-12):  # elongated: also along its length
        spots += [centre[:2] + 0.25 * length * wide, centre[:2] - 0.25 * length * wide]
    top = float(points[:, 2].max())
    reach = fingertip_offset(tcp_local, fingertip_z)
    out = []
    for closing in angles:
        rot = _frame(np.array([0.0, 0.0, -1.0]), np.array([closing[0], closing[1], 0.0]))
        for xy0 in spots:
            for depth in TOP_DOWN_DEPTHS:
                tip = max(top - depth, table_z + TABLE_GAP)
                out.append(_pose(rot, np.array([xy0[0], xy0[1], tip + reach]), tcp_local))
    return out


def side(points, table_z, centre, viewpoint, tcp_local, half_pad: float) -> list[np.ndarray]:
    """Side proposals (module docstring)."""
    centre = np.asarray(centre, float)
    view = centre - np.asarray(viewpoint, float)
    view[2] = 0.0
    if np.linalg.norm(view) < 1e-9:
        view = np.array([1.0, 0.0, 0.0])
    view /= np.linalg.norm(view)
    top = float(points[:, 2].max())
    low = table_z + half_pad + TABLE_GAP
    heights = sorted({max(low, z) for z in (table_z + 0.5 * (top - table_z), top - 0.02)})
    out = []
    for turn in np.deg2rad(SIDE_TURNS_DEG):
        c, s = np.cos(turn), np.sin(turn)
        approach = np.array([c * view[0] - s * view[1], s * view[0] + c * view[1], 0.0])
        closing = np.array([-approach[1], approach[0], 0.0])
        rot = _frame(approach, closing)
        for z in heights:
            for depth in SIDE_DEPTHS:
                tcp = np.array([centre[0], centre[1], z]) + depth * approach
                out.append(_pose(rot, tcp, tcp_local))
    return out


def antipodal(points, viewpoint, tcp_local, max_width, seed: int = 0) -> list[np.ndarray]:
    """Antipodal-pair proposals (module docstring); at most :data:`ANTIPODAL_MAX_PAIRS`."""
    rng = np.random.default_rng(seed)
    pts = points
    if len(pts) > ANTIPODAL_POINTS:
        pts = pts[rng.choice(len(pts), ANTIPODAL_POINTS, replace=False)]
    if len(pts) < NORMAL_NEIGHBOURS:
        return []
    normals = estimate_normals(pts, viewpoint)
    diff = pts[None, :, :] - pts[:, None, :]  # i -> j
    dist = np.linalg.norm(diff, axis=2)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = diff / dist[:, :, None]
    cos = np.cos(np.deg2rad(ANTIPODAL_MAX_ANGLE_DEG))
    # n_i faces away from j and n_j away from i: the surfaces at i and j face outwards.
    ok = (dist > 0.015) & (dist < max_width - 0.01)
    ok &= np.einsum("ik,ijk->ij", normals, u) < -cos
    ok &= np.einsum("jk,ijk->ij", normals, u) > cos
    ii, jj = np.nonzero(np.triu(ok, 1))
    if len(ii) == 0:
        return []
    pick = rng.permutation(len(ii))[:ANTIPODAL_MAX_PAIRS]
    view = np.asarray(viewpoint, float)
    out = []
    for i, j in zip(ii[pick], jj[pick], strict=True):
        closing = pts[j] - pts[i]
        mid = 0.5 * (pts[i] + pts[j])
        for approach in (np.array([0.0, 0.0, -1.0]), mid - view):
            a = approach - (approach @ closing) / (closing @ closing) * closing
            if np.linalg.norm(a) < 1e-6 or a[2] > 0.2 * np.linalg.norm(a):
                continue  # parallel to the closing line, or from below
            out.append(_pose(_frame(a, closing), mid, tcp_local))
    return out


def proposals(
    points,
    table_z: float,
    centre,
    viewpoint,
    tcp_local,
    fingertip_z: float,
    max_width: float,
    half_pad: float = 0.0085,
    seed: int = 0,
) -> np.ndarray:
    """All heuristic proposals as hand poses ``(m, 4, 4)``, world frame.

    Parameters
    ----------
    points : (n, 3) float
        The observed object points, world frame, metres.
    table_z : float
        Table height.
    centre : (3,) float
        The object's estimated centre (:func:`steingrasp.planning.estimate_center`).
    viewpoint : (3,) float or None
        The camera position; without it the side and antipodal families assume a camera on
        the −x side, level with the centre.
    tcp_local : (3,) float
        The TCP in the hand frame.
    fingertip_z : float
        The fingertips' reach along hand +z, hand frame, metres.
    max_width : float
        The hand's largest opening, metres.
    half_pad : float
        Half the pad's extent across the closing axis, metres (keeps side grasps off the table).
    seed : int
        Seed of the antipodal subset.
    """
    pts = np.asarray(points, dtype=float)
    tcp_local = np.asarray(tcp_local, dtype=float)
    centre = np.asarray(centre, dtype=float)
    if viewpoint is None:
        viewpoint = centre - np.array([0.5, 0.0, 0.0])
    out = top_down(pts, table_z, centre, tcp_local, fingertip_z)
    out += side(pts, table_z, centre, viewpoint, tcp_local, half_pad)
    out += antipodal(pts, viewpoint, tcp_local, max_width, seed)
    return np.stack(out)
