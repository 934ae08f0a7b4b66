"""The model-free methods: AS-ICP, the heuristic proposals, and both in one pool."""

from __future__ import annotations

import time

import numpy as np

from .. import _core
from ..grasps import tq_from_pose
from .request import PlanRequest


def run_svgd(req: PlanRequest):
    """AS-ICP's SVGD over all preshapes (and the optional refinement: the core's step switches
    to it past ``iterations``), with a progress bar when asked; the finished core run."""
    run = req.stein_icp()
    defaults = _core.default_params()
    iterations = sum(
        int(req.params.get(k, defaults[k])) for k in ("iterations", "refine_iterations")
    )
    bar = None
    if req.progress:
        from tqdm import tqdm

        bar = tqdm(total=iterations, desc="AS-ICP", unit="it", leave=False, delay=1.0)
    chunk = 10
    while run.iteration < iterations:
        for _ in range(min(chunk, iterations - run.iteration)):
            run.step()
        if bar is not None:
            bar.update(run.iteration - bar.n)
    if bar is not None:
        bar.close()
    return run


def plan_as_icp(req: PlanRequest) -> tuple[dict, dict]:
    """``as-icp``: Annealed Stein ICP over all preshapes; the core's result arrays and timings."""
    t0 = time.perf_counter()
    run = run_svgd(req)
    t1 = time.perf_counter()
    result = run.finish()
    t2 = time.perf_counter()
    return result, {"svgd_s": t1 - t0, "ranking_s": t2 - t1}


def proposal_states(req: PlanRequest) -> np.ndarray:
    """The heuristic proposals (:mod:`steingrasp.proposals`) as core states ``(m, 7)``."""
    from ..proposals import proposals

    cloud, gripper = req.cloud, req.gripper
    centre = np.asarray(cloud.mean(axis=0) if req.centroid is None else req.centroid, dtype=float)
    reach = float(np.asarray(gripper.hull_vertices(0))[:, 2].max())
    poses = proposals(
        cloud,
        req.table_z,
        centre,
        req.viewpoint,
        gripper.tcp,
        reach,
        gripper.max_width,
        seed=int(req.params["seed"]),
    )
    t, q = tq_from_pose(poses)
    return np.hstack([t, q])


def plan_proposals(req: PlanRequest) -> tuple[dict, dict]:
    """``proposals``: the heuristic proposals alone, ranked as AS-ICP ranks its particles."""
    t0 = time.perf_counter()
    run = req.stein_icp([0], {**req.params, "particles": 1})
    states = proposal_states(req)
    t1 = time.perf_counter()
    result = run.rank(states)
    return result, {"proposals_s": t1 - t0, "ranking_s": time.perf_counter() - t1}


def plan_as_icp_proposals(req: PlanRequest) -> tuple[dict, dict]:
    """``as-icp+proposals``: AS-ICP's particles and the proposals in one pool, ranked together."""
    t0 = time.perf_counter()
    run = run_svgd(req)
    t1 = time.perf_counter()
    result = run.rank(np.vstack([run.states, proposal_states(req)]))
    return result, {"svgd_s": t1 - t0, "ranking_s": time.perf_counter() - t1}


__all__ = [
    "plan_as_icp",
    "plan_as_icp_proposals",
    "plan_proposals",
    "proposal_states",
    "run_svgd",
]
