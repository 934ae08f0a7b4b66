"""A vectorised numpy reference of one SVGD-ICP step of ``steingrasp._core.SteinIcp``.

This is the baseline that ``benches/plan_bench.py`` times against the Rust core. It implements
the same maths as ``rust/planner/step.rs`` (``potential_gradients`` and ``step``), ``rust/icp.rs``,
``rust/collision.rs``, ``rust/sdf.rs``, ``rust/svgd.rs`` and ``rust/pose.rs``, for the particles
of ONE preshape group, with the same amount of work per step:

* a mini-batch of ``batch`` inner-surface points per particle (drawn with replacement), moved by
  ``(t, q)`` and matched to their nearest cloud points (``scipy.spatial.cKDTree``, exact, within
  the cut-off; the core uses an O(1) approximate band grid), truncated-quadratic cost gradient;
* the TCP-to-centroid pull;
* the collision penalty of a mini-batch of ``collision_batch`` object points, looked up in a dense
  signed-distance lattice with trilinear interpolation (the lattice is the core's own grid,
  sampled once through ``gripper.signed_distance`` outside any timed region), plus the table
  term over the hull vertices;
* the SVGD direction with the product kernel (RBF on t, ``exp(-(1 - (q_i.q_j)^2) / h)`` on q,
  median heuristic), the annealing factor, Adam and the quaternion renormalisation.

Everything is vectorised over particles and points; there is no Python loop over particles.
Run ``python benches/reference_step.py`` for the sanity check against the core.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree
from steingrasp import _core
from steingrasp.grippers import load_description

__all__ = ["ReferenceStein", "SdfLattice", "annealing", "sanity_check"]


# --------------------------------------------------------------------------------------------
# Quaternion algebra (rust/pose.rs), broadcasting over leading axes.
# --------------------------------------------------------------------------------------------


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


def annealing(k: int, iterations: int, cycles: int, power: float) -> float:
    """The cyclical annealing factor ``gamma(k)`` of ``svgd::annealing``."""
    c = max(iterations // max(cycles, 1), 1)
    if k + c >= iterations:
        return 1.0
    return ((k % c + 1) / c) ** power


# --------------------------------------------------------------------------------------------
# The signed-distance lattice (rust/sdf.rs) in numpy.
# --------------------------------------------------------------------------------------------


class SdfLattice:
    """The core's signed-distance grid of one preshape, resampled into a numpy array.

    The lattice is the one ``Gripper::set_grid_bounds`` lays out (the hull vertices' bounding box
    grown by the description's padding, at its resolution); its values are read back through
    ``gripper.signed_distance`` at the lattice points, so the trilinear lookup here reproduces the
    core's lookups (up to rounding).

    Parameters
    ----------
    values : (nx, ny, nz) float
        Signed distances at the lattice points, metres (negative inside).
    origin : (3,) float
        The lattice point of index (0, 0, 0), hand frame, metres.
    resolution : float
        Lattice spacing, metres.
    """

    def __init__(self, values: np.ndarray, origin: np.ndarray, resolution: float) -> None:
        self.values = np.ascontiguousarray(values, dtype=np.float64)
        self.flat = self.values.ravel()
        self.origin = np.asarray(origin, dtype=np.float64).reshape(3)
        self.resolution = float(resolution)
        self.dims = np.array(self.values.shape, dtype=np.intp)
        _, ny, nz = self.values.shape
        # Strides of the flat (C-order, z fastest) array and the offsets of the 8 cell corners.
        self.strides = np.array([ny * nz, nz, 1], dtype=np.intp)

    @classmethod
    def sample(cls, gripper, preshape: int) -> SdfLattice:
        """Samples the core's grid of ``preshape`` on its own lattice.

        Parameters
        ----------
        gripper : steingrasp._core.Gripper
            The gripper model.
        preshape : int
            Index of the preshape.

        Returns
        -------
        SdfLattice
        """
        desc = load_description_for(gripper)
        res = float(desc["sdf"]["resolution"])
        pad = float(desc["sdf"]["padding"])
        hv = np.asarray(gripper.hull_vertices(preshape))
        lo = hv.min(axis=0) - pad
        hi = hv.max(axis=0) + pad
        dims = np.maximum(np.ceil((hi - lo) / res).astype(np.intp) + 1, 2)
        axes = [lo[k] + np.arange(dims[k]) * res for k in range(3)]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        d, _ = gripper.signed_distance(np.ascontiguousarray(grid), preshape)
        return cls(np.asarray(d).reshape(tuple(dims)), lo, res)

    def query(self, p_local: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance and gradient at hand-frame points (``SdfGrid::query``).

        Parameters
        ----------
        p_local : (..., 3) float
            Points in the hand frame, metres.

        Returns
        -------
        d : (...) float
            Trilinear signed distance; outside the grid, that at the nearest grid point plus the
            distance to the grid.
        grad : (..., 3) float
            Its gradient; outside the grid, the unit vector pointing away from it.
        """
        shape = p_local.shape[:-1]
        p = p_local.reshape(-1, 3)
        rel = (p - self.origin) / self.resolution
        maxi = (self.dims - 1).astype(np.float64)
        xc = np.clip(rel, 0.0, maxi)
        outside = (rel - xc) * self.resolution
        cell = np.minimum(np.floor(xc).astype(np.intp), self.dims - 2)
        f = xc - cell
        base = cell @ self.strides
        sx, sy, sz = self.strides
        v = self.flat
        c000 = v[base]
        c100 = v[base + sx]
        c010 = v[base + sy]
        c110 = v[base + sx + sy]
        c001 = v[base + sz]
        c101 = v[base + sx + sz]
        c011 = v[base + sy + sz]
        c111 = v[base + sx + sy + sz]
        fx, fy, fz = f[:, 0], f[:, 1], f[:, 2]
        c00 = c000 + (c100 - c000) * fx
        c10 = c010 + (c110 - c010) * fx
        c01 = c001 + (c101 - c001) * fx
        c11 = c011 + (c111 - c011) * fx
        c0 = c00 + (c10 - c00) * fy
        c1 = c01 + (c11 - c01) * fy
        value = c0 + (c1 - c0) * fz
        dx = ((c100 - c000) * (1.0 - fy) + (c110 - c010) * fy) * (1.0 - fz) + (
            (c101 - c001) * (1.0 - fy) + (c111 - c011) * fy
        ) * fz
        dy = (c10 - c00) * (1.0 - fz) + (c11 - c01) * fz
        dz = c1 - c0
        grad = np.stack([dx, dy, dz], axis=-1) / self.resolution
        out = np.linalg.norm(outside, axis=-1)
        far = out > 0.0
        if np.any(far):
            value = np.where(far, value + out, value)
            grad = np.where(far[:, None], outside / np.where(far, out, 1.0)[:, None], grad)
        return value.reshape(shape), grad.reshape(shape + (3,))


def load_description_for(gripper) -> dict:
    """The parsed ``gripper.json`` of a loaded core gripper."""
    return load_description(gripper.path)


# --------------------------------------------------------------------------------------------
# The potential's gradient (rust/icp.rs, rust/collision.rs, rust/planner/step.rs).
# --------------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------------
# The particle state.
# --------------------------------------------------------------------------------------------


class ReferenceStein:
    """One preshape group of Stein ICP particles, stepped in vectorised numpy.

    Parameters
    ----------
    cloud : (n, 3) float array-like
        The object cloud, world frame, metres.
    gripper : steingrasp._core.Gripper
        The gripper model (inner surface, hull vertices, signed-distance grid).
    preshape : int
        The preshape of the group.
    J : int
        Number of particles.
    seed : int
        Seed of the initial particles and of the mini-batches.
    table_z : float, optional
        Height of the table plane; no table term when None.
    centroid : (3,) float, optional
        Target of the TCP pull; the cloud's centroid by default.
    states : (J, 7) float, optional
        Initial particles ``(t, q)`` (e.g. the core's); drawn as the core draws them otherwise
        (uniform orientations without approach from below, TCPs around the centroid).
    sdf : SdfLattice, optional
        A precomputed lattice of ``preshape`` (sampled here when None).
    kdtree_workers : int
        Threads of the kd-tree queries (1: single-threaded, as numpy; -1: all cores).
    batch, collision_batch, cutoff, length_scale, match_weight, centroid_weight, \
collision_weight, collision_margin, learning_rate, bandwidth_t, iterations, cycles, power, \
init_spread, max_approach_z
        The planner parameters, with the defaults of ``planner::PlanParams``.
    """

    def __init__(
        self,
        cloud,
        gripper,
        preshape: int,
        J: int = 32,
        seed: int = 0,
        *,
        table_z: float | None = None,
        centroid=None,
        states: np.ndarray | None = None,
        sdf: SdfLattice | None = None,
        kdtree_workers: int = 1,
        batch: int = 100,
        collision_batch: int = 128,
        cutoff: float = 0.02,
        length_scale: float = 0.01,
        match_weight: float = 1.0,
        centroid_weight: float = 0.05,
        collision_weight: float = 1.0,
        collision_margin: float = 0.004,
        learning_rate: float = 0.01,
        bandwidth_t: float = 0.02,
        iterations: int = 100,
        cycles: int = 10,
        power: float = 10.0,
        init_spread: float = 0.02,
        max_approach_z: float = 0.2,
    ) -> None:
        self.cloud = np.ascontiguousarray(cloud, dtype=np.float64).reshape(-1, 3)
        self.tree = cKDTree(self.cloud)
        self.surface = np.ascontiguousarray(gripper.inner_surface(preshape))
        self.hull = np.ascontiguousarray(gripper.hull_vertices(preshape))
        self.tcp = np.asarray(gripper.tcp, dtype=np.float64)
        self.sdf = SdfLattice.sample(gripper, preshape) if sdf is None else sdf
        self.table_z = None if table_z is None else float(table_z)
        self.centroid = (
            self.cloud.mean(axis=0) if centroid is None else np.asarray(centroid, float).reshape(3)
        )
        self.J = int(J)
        self.workers = int(kdtree_workers)
        self.batch = int(batch)
        self.collision_batch = int(collision_batch)
        self.cutoff = float(cutoff)
        self.length_scale = float(length_scale)
        self.match_weight = float(match_weight)
        self.centroid_weight = float(centroid_weight)
        self.collision_weight = float(collision_weight)
        self.margin = float(collision_margin)
        self.lr = float(learning_rate)
        self.sigma_t = float(bandwidth_t)
        self.iterations = int(iterations)
        self.cycles = int(cycles)
        self.power = float(power)
        self.rng = np.random.default_rng(seed)
        if states is None:
            states = self._initial_states(init_spread, max_approach_z)
        self.states = np.array(states, dtype=np.float64).reshape(self.J, 7)
        self.states[:, 3:] = normalize(self.states[:, 3:])
        self.m = np.zeros((self.J, 7))
        self.v = np.zeros((self.J, 7))
        self.adam_steps = 0
        self.iteration = 0

    def _initial_states(self, spread: float, max_approach_z: float) -> np.ndarray:
        """Initial particles ``(J, 7)``: redraws (vectorised) every approach from below."""
        q = random_quaternions(self.rng, self.J)
        while True:
            bad = rotate(q, np.array([0.0, 0.0, 1.0]))[:, 2] > max_approach_z
            if not bad.any():
                break
            q[bad] = random_quaternions(self.rng, int(bad.sum()))
        tcp = self.centroid + self.rng.normal(0.0, max(spread, 0.0), (self.J, 3))
        t = tcp - rotate(q, self.tcp)
        return np.concatenate([t, q], axis=1)

    def potential_gradients(self) -> np.ndarray:
        """``grad U`` (matching, TCP pull, collision) of every particle on fresh mini-batches.

        Returns
        -------
        (J, 7) float
        """
        t = self.states[:, :3]
        q = self.states[:, 3:]
        inv_l2 = 1.0 / (self.length_scale * self.length_scale)
        ns = len(self.surface)
        s_idx = self.rng.integers(0, ns, (self.J, min(self.batch, ns)))
        _, gm = matching_gradient(
            self.tree,
            self.cloud,
            t,
            q,
            self.surface[s_idx],
            self.cutoff,
            self.length_scale,
            self.workers,
        )
        n = len(self.cloud)
        p_idx = self.rng.integers(0, n, (self.J, min(self.collision_batch, n)))
        _, gc = collision_gradient(
            self.sdf, t, q, self.cloud[p_idx], self.hull, self.table_z, self.margin
        )
        # U_c = w |R tcp + t - c|^2 / L^2.
        r = (rotate(q, self.tcp) + t - self.centroid) * (2.0 * inv_l2)
        gp = np.concatenate([r, contract_jacobian(q, self.tcp, r)], axis=1)
        return (
            self.match_weight * gm + self.centroid_weight * gp + self.collision_weight * inv_l2 * gc
        )

    def step(self) -> None:
        """One SVGD iteration: scores, kernel, annealed direction, Adam, renormalisation."""
        scores = -self.potential_gradients()
        h_q = median_bandwidth(self.states[:, 3:])
        gamma = annealing(self.iteration, self.iterations, self.cycles, self.power)
        phi = svgd_direction(self.states, scores, self.sigma_t, h_q, gamma)
        b1, b2 = 0.9, 0.999
        self.adam_steps += 1
        c1 = 1.0 - b1**self.adam_steps
        c2 = 1.0 - b2**self.adam_steps
        self.m = b1 * self.m + (1.0 - b1) * phi
        self.v = b2 * self.v + (1.0 - b2) * phi * phi
        self.states += self.lr * (self.m / c1) / (np.sqrt(self.v / c2) + 1e-8)
        self.states[:, 3:] = normalize(self.states[:, 3:])
        self.iteration += 1


# --------------------------------------------------------------------------------------------
# Sanity check against the core.
# --------------------------------------------------------------------------------------------


def _cosine(a: np.ndarray, b: np.ndarray) -> float:
    na = float(np.linalg.norm(a))
    nb = float(np.linalg.norm(b))
    return float(np.dot(a, b) / (na * nb)) if na > 0 and nb > 0 else float("nan")


def sanity_check(
    cloud, gripper, preshape: int = 3, J: int = 64, seed: int = 0, sdf: SdfLattice | None = None
) -> dict:
    """Compares the reference with the core and prints the agreement (asserts nothing).

    Three checks: (1) the numpy SDF lookup against ``gripper.signed_distance``; (2) full-batch
    matching and collision gradients against ``_core.matching_cost`` and ``_core.collision`` at
    the core's initial particles (exact kd-tree correspondences on both sides); (3) one step of
    the reference and of ``_core.SteinIcp`` from the same particles: the cosine similarity of the
    mean translation update, once with gamma = 1 (``iterations=1``, so the mini-batch gradient
    matters) and once at the defaults (gamma ~ 1e-10 at step 0: repulsion only). The
    mini-batches differ, so (3) agrees only roughly; > 0.5 is the expected range.

    Parameters
    ----------
    cloud : (n, 3) float
        Object cloud, world frame.
    gripper : steingrasp._core.Gripper
        The gripper model.
    preshape : int
        Preshape of the group.
    J : int
        Particles.
    seed : int
        Seed of both runs.
    sdf : SdfLattice, optional
        Precomputed lattice of ``preshape``.

    Returns
    -------
    dict
        The printed numbers.
    """
    cloud = np.ascontiguousarray(cloud, dtype=np.float64)
    table_z = float(cloud[:, 2].min())
    sdf = SdfLattice.sample(gripper, preshape) if sdf is None else sdf
    out: dict = {}

    rng = np.random.default_rng(seed)
    lo = sdf.origin - 0.01
    hi = sdf.origin + (sdf.dims - 1) * sdf.resolution + 0.01
    probe = lo + rng.random((4000, 3)) * (hi - lo)
    d_core, g_core = gripper.signed_distance(probe, preshape)
    d_ref, g_ref = sdf.query(probe)
    out["sdf_max_abs_err_m"] = float(np.max(np.abs(d_ref - d_core)))
    out["sdf_grad_max_abs_err"] = float(np.max(np.abs(g_ref - g_core)))

    core = _core.SteinIcp(cloud, gripper, [preshape], table_z, None, {"particles": J, "seed": seed})
    s0 = np.asarray(core.states)
    t0, q0 = s0[:, :3], s0[:, 3:]
    surface = np.asarray(gripper.inner_surface(preshape))
    _, gm_core = _core.matching_cost(cloud, gripper, preshape, s0)
    _, gm_ref = matching_gradient(
        cKDTree(cloud), cloud, t0, q0, np.broadcast_to(surface, (J,) + surface.shape), 0.02, 0.01
    )
    # The core's matching_error uses the exact nearest point with no cut-off on the search.
    scale = np.max(np.abs(gm_core)) + 1e-300
    out["matching_grad_max_rel_err"] = float(np.max(np.abs(gm_ref - gm_core)) / scale)
    _, gc_core, _, _ = _core.collision(cloud, gripper, preshape, s0, table_z, 0.004)
    _, gc_ref = collision_gradient(
        sdf,
        t0,
        q0,
        np.broadcast_to(cloud, (J,) + cloud.shape),
        np.asarray(gripper.hull_vertices(preshape)),
        table_z,
        0.004,
    )
    scale = np.max(np.abs(gc_core)) + 1e-300
    out["collision_grad_max_rel_err"] = float(np.max(np.abs(gc_ref - gc_core)) / scale)

    for label, iterations in (("gamma=1", 1), ("default", 100)):
        core = _core.SteinIcp(
            cloud,
            gripper,
            [preshape],
            table_z,
            None,
            {"particles": J, "seed": seed, "iterations": iterations},
        )
        s0 = np.asarray(core.states)
        ref = ReferenceStein(
            cloud,
            gripper,
            preshape,
            J,
            seed,
            table_z=table_z,
            states=s0,
            sdf=sdf,
            iterations=iterations,
        )
        core.step()
        ref.step()
        dc = np.asarray(core.states)[:, :3] - s0[:, :3]
        dr = ref.states[:, :3] - s0[:, :3]
        out[f"step_{label}_mean_dt_cosine"] = _cosine(dc.mean(axis=0), dr.mean(axis=0))
        per = [_cosine(a, b) for a, b in zip(dc, dr, strict=True)]
        out[f"step_{label}_per_particle_dt_cosine_median"] = float(np.nanmedian(per))

    print(
        "sanity: SDF lookup max |err| {:.2e} m (grad {:.2e}); full-batch gradient max rel err: "
        "matching {:.2e}, collision {:.2e}".format(
            out["sdf_max_abs_err_m"],
            out["sdf_grad_max_abs_err"],
            out["matching_grad_max_rel_err"],
            out["collision_grad_max_rel_err"],
        )
    )
    for label in ("gamma=1", "default"):
        print(
            f"sanity: one step ({label}, J={J}): cosine of mean translation update "
            f"{out[f'step_{label}_mean_dt_cosine']:.3f}, median per-particle cosine "
            f"{out[f'step_{label}_per_particle_dt_cosine_median']:.3f}"
        )
    return out


if __name__ == "__main__":
    from steingrasp import load_cloud
    from steingrasp.assets import example_cloud
    from steingrasp.grippers import load_gripper

    sanity_check(
        load_cloud(example_cloud("006_mustard_bottle", "yaw000_h0.10")), load_gripper(), 3, 64
    )
