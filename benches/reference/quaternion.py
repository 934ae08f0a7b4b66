"""Quaternion algebra (``rust/pose.rs``), broadcasting over leading axes."""

from __future__ import annotations

import math

import numpy as np


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotates points by quaternions with the homogeneous quadratic form of ``pose::rotate``.

    Parameters
    ----------
    q : (..., 4) float
        Quaternions ``(w, x, y, z)`` (unit for a rotation).
    v : (..., 3) float
        Points; broadcast against ``q``.

    Returns
    -------
    (..., 3) float
        ``(w^2 - u.u) v + 2 (u.v) u + 2 w (u x v)``.
    """
    w = q[..., :1]
    u = q[..., 1:]
    uu = np.sum(u * u, axis=-1, keepdims=True)
    uv = np.sum(u * v, axis=-1, keepdims=True)
    return v * (w * w - uu) + u * (2.0 * uv) + np.cross(u, v) * (2.0 * w)


def conjugate(q: np.ndarray) -> np.ndarray:
    """The conjugate quaternions, ``(..., 4)``."""
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def contract_jacobian(q: np.ndarray, v: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``contract(r, rotate_jacobian(q, v))``: the row vector r times ``d(R(q) v)/dq``.

    Parameters
    ----------
    q : (..., 4) float
        Quaternions ``(w, x, y, z)``.
    v : (..., 3) float
        The rotated points.
    r : (..., 3) float
        The row vectors (e.g. ``dc/dx``).

    Returns
    -------
    (..., 4) float
        ``(r . dRv/dw, r . dRv/dx, r . dRv/dy, r . dRv/dz)``.
    """
    w = q[..., :1]
    u = q[..., 1:]
    rv = np.sum(r * v, axis=-1, keepdims=True)
    ru = np.sum(r * u, axis=-1, keepdims=True)
    uv = np.sum(u * v, axis=-1, keepdims=True)
    g0 = 2.0 * w * rv + 2.0 * np.sum(r * np.cross(u, v), axis=-1, keepdims=True)
    # Column k of the Jacobian: -2 u_k v + 2 v_k u + 2 (u.v) e_k + 2 w (e_k x v), so
    # r . col_k = -2 u_k (r.v) + 2 v_k (r.u) + 2 (u.v) r_k + 2 w (v x r)_k.
    gu = -2.0 * u * rv + 2.0 * v * ru + 2.0 * uv * r + 2.0 * w * np.cross(v, r)
    return np.concatenate([g0, gu], axis=-1)


def contract_inv_jacobian(q: np.ndarray, v: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``contract(r, rotate_inv_jacobian(q, v))`` (``R(q)^T v`` with respect to q), ``(..., 4)``."""
    g = contract_jacobian(conjugate(q), v, r)
    return g * np.array([1.0, -1.0, -1.0, -1.0])


def normalize(q: np.ndarray) -> np.ndarray:
    """Unit quaternions ``(..., 4)``; the identity where the norm vanishes (``pose::normalize``)."""
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    bad = ~(np.isfinite(n) & (n >= 1e-12))
    out = q / np.where(bad, 1.0, n)
    return np.where(bad, np.array([1.0, 0.0, 0.0, 0.0]), out)


def random_quaternions(rng: np.random.Generator, n: int) -> np.ndarray:
    """Uniform random rotations (Shoemake 1992), ``(n, 4)``, as ``pose::random_quaternion``."""
    u1, u2, u3 = rng.random((3, n))
    a = np.sqrt(1.0 - u1)
    b = np.sqrt(u1)
    tau = 2.0 * math.pi
    return np.stack(
        [a * np.sin(tau * u2), a * np.cos(tau * u2), b * np.sin(tau * u3), b * np.cos(tau * u3)],
        axis=-1,
    )
