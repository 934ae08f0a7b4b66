"""Annealing, the quaternion bandwidth and the SVGD direction (``rust/svgd.rs``)."""

from __future__ import annotations

import math

import numpy as np


def annealing(k: int, iterations: int, cycles: int, power: float) -> float:
    """The cyclical annealing factor ``gamma(k)`` of ``svgd::annealing``."""
    c = max(iterations // max(cycles, 1), 1)
    if k + c >= iterations:
        return 1.0
    return ((k % c + 1) / c) ** power


def median_bandwidth(q: np.ndarray) -> float:
    """Median-heuristic quaternion bandwidth ``median(1 - (q_i.q_j)^2) / ln(J + 1)``.

    Takes the upper median of the ``i < j`` pairs, as ``svgd::median_bandwidth``.

    Parameters
    ----------
    q : (J, 4) float
        Unit quaternions.

    Returns
    -------
    float
    """
    n = len(q)
    iu = np.triu_indices(n, k=1)
    dots = (q @ q.T)[iu]
    d = np.maximum(1.0 - dots * dots, 0.0)
    if d.size == 0:
        return 1.0
    mid = d.size // 2
    h = float(np.partition(d, mid)[mid]) / math.log(n + 1.0)
    return h if h > 1e-8 else 1.0


def svgd_direction(
    states: np.ndarray, scores: np.ndarray, sigma_t: float, h_q: float, gamma: float
) -> np.ndarray:
    """The SVGD direction of one group (``svgd::direction``).

    Parameters
    ----------
    states : (J, 7) float
        Particles ``(t, q)``.
    scores : (J, 7) float
        ``grad log p`` at each particle.
    sigma_t : float
        Translation bandwidth, metres.
    h_q : float
        Quaternion bandwidth.
    gamma : float
        Annealing factor on the attraction.

    Returns
    -------
    (J, 7) float
        phi, its quaternion part projected onto the tangent space at each particle's q.
    """
    t = states[:, :3]
    q = states[:, 3:]
    j = len(states)
    s2 = sigma_t * sigma_t
    sq = np.sum(t * t, axis=1)
    dt2 = np.maximum(sq[:, None] + sq[None, :] - 2.0 * (t @ t.T), 0.0)
    qd = q @ q.T
    k = np.exp(-dt2 / (2.0 * s2) - (1.0 - qd * qd) / h_q)  # symmetric: k[j, i] = k(j, i)
    ksum = k.sum(axis=0)
    phi = gamma * (k.T @ scores)
    # sum_j dk(j, i)/dt_j = -sum_j k_ji (t_j - t_i) / s2 ; dk/dq_j = 2 k_ji (q_j.q_i) q_i / h.
    phi[:, :3] += (t * ksum[:, None] - k.T @ t) / s2
    phi[:, 3:] += q * (2.0 / h_q) * np.sum(k * qd, axis=0)[:, None]
    phi /= max(j, 1)
    pq = phi[:, 3:]
    phi[:, 3:] = pq - np.sum(q * pq, axis=1, keepdims=True) * q
    return phi
