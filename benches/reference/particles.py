"""The particle state: one preshape group stepped in vectorised numpy."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .potential import collision_gradient, matching_gradient
from .quaternion import contract_jacobian, normalize, random_quaternions, rotate
from .sdf import SdfLattice
from .svgd import annealing, median_bandwidth, svgd_direction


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
