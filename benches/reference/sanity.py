"""Sanity check of the reference against the core."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree
from steingrasp import _core

from .particles import ReferenceStein
from .potential import collision_gradient, matching_gradient
from .sdf import SdfLattice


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
    out |= _check_sdf(gripper, preshape, seed, sdf)
    out |= _check_gradients(cloud, gripper, preshape, J, seed, sdf, table_z)
    for label, iterations in (("gamma=1", 1), ("default", 100)):
        out |= _check_step(cloud, gripper, preshape, J, seed, sdf, table_z, label, iterations)
    _report(out, J)
    return out


def _check_sdf(gripper, preshape: int, seed: int, sdf: SdfLattice) -> dict:
    """Check (1): the numpy SDF lookup against ``gripper.signed_distance`` at random probes in
    and around the lattice (max abs errors of the distance and of its gradient)."""
    out: dict = {}
    rng = np.random.default_rng(seed)
    lo = sdf.origin - 0.01
    hi = sdf.origin + (sdf.dims - 1) * sdf.resolution + 0.01
    probe = lo + rng.random((4000, 3)) * (hi - lo)
    d_core, g_core = gripper.signed_distance(probe, preshape)
    d_ref, g_ref = sdf.query(probe)
    out["sdf_max_abs_err_m"] = float(np.max(np.abs(d_ref - d_core)))
    out["sdf_grad_max_abs_err"] = float(np.max(np.abs(g_ref - g_core)))
    return out


def _check_gradients(
    cloud: np.ndarray, gripper, preshape: int, J: int, seed: int, sdf: SdfLattice, table_z: float
) -> dict:
    """Check (2): full-batch matching and collision gradients against ``_core.matching_cost``
    and ``_core.collision`` at the core's initial particles (max errors relative to the core's
    largest component)."""
    out: dict = {}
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
    return out


def _check_step(
    cloud: np.ndarray,
    gripper,
    preshape: int,
    J: int,
    seed: int,
    sdf: SdfLattice,
    table_z: float,
    label: str,
    iterations: int,
) -> dict:
    """Check (3): one step of the reference and of ``_core.SteinIcp`` from the same particles
    with ``iterations`` (the cosines of the mean and per-particle translation updates)."""
    out: dict = {}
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
    return out


def _report(out: dict, J: int) -> None:
    """Prints the numbers of :func:`sanity_check`."""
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
