"""The potential's gradient (``rust/icp.rs``, ``rust/collision.rs``, ``rust/planner/step.rs``)."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .quaternion import conjugate, contract_inv_jacobian, contract_jacobian, rotate
from .sdf import SdfLattice


def matching_gradient(
    tree: cKDTree,
    cloud: np.ndarray,
    t: np.ndarray,
    q: np.ndarray,
    s_local: np.ndarray,
    cutoff: float,
    length_scale: float,
    workers: int = 1,
) -> tuple[np.ndarray, np.ndarray]:
    """Truncated-quadratic matching cost and its gradient (``icp::matching_cost_with``).

    Parameters
    ----------
    tree : scipy.spatial.cKDTree
        kd-tree over ``cloud``.
    cloud : (n, 3) float
        The object cloud, world frame.
    t : (J, 3) float
        Translations.
    q : (J, 4) float
        Unit quaternions.
    s_local : (J, B, 3) float
        The source (inner-surface) points of each particle, hand frame.
    cutoff, length_scale : float
        The cut-off tau and the length scale L, metres.
    workers : int
        Threads of the kd-tree query (-1: all cores).

    Returns
    -------
    cost : (J,) float
        ``1/B sum_i min(|x_i - y_i|^2, tau^2) / L^2``.
    grad : (J, 7) float
        ``dc/d(t, q)`` with the correspondences held fixed (quaternion part not projected).
    """
    j, b, _ = s_local.shape
    n = max(b, 1)
    inv_l2 = 1.0 / (length_scale * length_scale)
    cut2 = cutoff * cutoff
    x = rotate(q[:, None, :], s_local) + t[:, None, :]
    _, nn = tree.query(x.reshape(-1, 3), k=1, distance_upper_bound=cutoff, workers=workers)
    nn = nn.reshape(j, b)
    found = nn < len(cloud)
    y = cloud[np.where(found, nn, 0)]
    diff = x - y
    d2 = np.sum(diff * diff, axis=-1)
    hit = found & (d2 < cut2)
    cost = np.where(hit, d2, cut2).sum(axis=1) * inv_l2 / n
    r = diff * (hit * (2.0 * inv_l2 / n))[..., None]
    grad = np.empty((j, 7))
    grad[:, :3] = r.sum(axis=1)
    grad[:, 3:] = contract_jacobian(q[:, None, :], s_local, r).sum(axis=1)
    return cost, grad


def collision_gradient(
    sdf: SdfLattice,
    t: np.ndarray,
    q: np.ndarray,
    p_world: np.ndarray,
    hull_vertices: np.ndarray,
    table_z: float | None,
    margin: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Collision penalty against object points and the table, and its gradient.

    Same as ``collision::collision_penalty``: ``sum (m - d)^2`` over the signed distances ``d``
    below the margin ``m`` of the object points and of the hull vertices' heights over the table.

    Parameters
    ----------
    sdf : SdfLattice
        The preshape's signed-distance lattice.
    t : (J, 3) float
        Translations.
    q : (J, 4) float
        Unit quaternions.
    p_world : (J, C, 3) float
        Object points of each particle, world frame.
    hull_vertices : (V, 3) float
        Vertices of the solid parts, hand frame.
    table_z : float or None
        Height of the table plane (no table term when None).
    margin : float
        Signed distances below this are penalised, metres.

    Returns
    -------
    penalty : (J,) float
        Sum of squared margin violations, m^2.
    grad : (J, 7) float
        ``d penalty / d(t, q)``.
    """
    rel = p_world - t[:, None, :]
    qb = q[:, None, :]
    local = rotate(conjugate(qb), rel)
    d, g_local = sdf.query(local)
    viol = np.where(d < margin, margin - d, 0.0)
    penalty = np.sum(viol * viol, axis=1)
    coef = (-2.0 * viol)[..., None]
    # dd/dt = -R grad_local ; dd/dq = grad_local . d(R^T rel)/dq.
    grad = np.empty((len(t), 7))
    grad[:, :3] = np.sum(coef * -rotate(qb, g_local), axis=1)
    grad[:, 3:] = np.sum(coef * contract_inv_jacobian(qb, rel, g_local), axis=1)
    if table_z is not None:
        hv = np.broadcast_to(hull_vertices, (len(t),) + hull_vertices.shape)
        h = rotate(qb, hv)[..., 2] + t[:, None, 2] - table_z
        e = np.where(h < margin, margin - h, 0.0)
        penalty += np.sum(e * e, axis=1)
        c = -2.0 * e
        grad[:, 2] += c.sum(axis=1)
        r = np.zeros(hv.shape)
        r[..., 2] = c
        grad[:, 3:] += contract_jacobian(qb, hv, r).sum(axis=1)
    return penalty, grad
