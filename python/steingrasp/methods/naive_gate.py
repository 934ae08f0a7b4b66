"""The naive-grasp gate of the default's order: when the models do not prefer the pool's top
grasp to the naive top-down grasp by more than a margin, the naive grasp goes first.

Issue 26, item 4 ("where the models are unsure, the order may prefer the simplest grasp"): the
naive grasp (:func:`steingrasp.baselines.top_down_pose`, fully open) takes the first place when
it passes the strict check fully open (the core's ``rank`` at the widest preshape, the
request's obstacles included) and its normalised energy is at most the top grasp's plus
``delta``; the energies of the pool's models, each min–max normalised over the pool and the
naive grasp together, then averaged by weight. Chosen on validation by ``reports/naive_gate``.
"""

from __future__ import annotations

import numpy as np

from ..baselines import top_down_pose
from ..grasps import tq_from_pose
from .middle_prior import middle_offsets
from .ordering import norm01
from .request import PlanRequest


def naive_state(req: PlanRequest) -> tuple[np.ndarray, int]:
    """The naive grasp as a core state ``(1, 7)`` and the index of the preshape nearest the
    hand's largest opening (the naive grasp opens fully)."""
    pose = top_down_pose(req.cloud, req.table_z, req.gripper.tcp)
    t, q = tq_from_pose(pose[None])
    widths = np.asarray(req.gripper.widths, float)
    return np.hstack([t, q]), int(np.argmin(np.abs(widths - float(req.gripper.max_width))))


def naive_first(
    req: PlanRequest,
    pool: dict,
    models: list,
    delta: float,
    middle_weight: float = 0.0,
    pool_energies: list | None = None,
) -> dict:
    """``pool`` (ordered, best first; the core's result arrays with ``energy`` and ``score``)
    with the naive grasp put first where the gate of the module docstring passes; the pool
    unchanged otherwise (and always when ``delta`` is −inf or the pool is empty).

    ``models``: ``[(ebm, weight), ...]`` of the core energy models that ordered the pool.
    ``middle_weight``: the weight of :mod:`.middle_prior`'s term in that order (0: none); the
    gate compares the naive grasp and the top grasp with it too. ``pool_energies``: each model's
    energies ``(m,)`` of the pool in its order, if known (then only the naive grasp is scored).
    """
    poses = np.asarray(pool["poses"], float)
    if delta == -np.inf or len(poses) == 0:
        return pool
    state, preshape = naive_state(req)
    run = req.stein_icp([preshape], {**req.params, "particles": 1})
    row = run.rank(state, [preshape])  # checked fully open, as it is executed
    if not bool(np.asarray(row["collision_free"])[0]):
        return pool
    widths = np.concatenate([np.asarray(pool["width"], float), np.asarray(row["width"], float)])
    both = np.vstack([poses, np.asarray(row["poses"], float)])
    if pool_energies is None:
        energies = [ebm.energy(req.cloud, both, widths, threads=req.threads) for ebm, _ in models]
    else:  # a grasp's energy does not depend on the others scored with it
        naive = [
            ebm.energy(req.cloud, both[-1:], widths[-1:], threads=req.threads) for ebm, _ in models
        ]
        energies = [np.concatenate([e, n]) for e, n in zip(pool_energies, naive, strict=True)]
    weights = [w for _, w in models]
    combined = sum(w * norm01(e) for w, e in zip(weights, energies, strict=True)) / sum(weights)
    if middle_weight:
        combined = combined + middle_weight * middle_offsets(req.cloud, both, req.gripper.tcp)
    if combined[-1] - combined[0] > delta:
        return pool
    out = {
        k: np.concatenate([np.asarray(row[k]), np.asarray(v)]) for k, v in pool.items() if k in row
    }
    out["energy"] = np.concatenate([energies[0][-1:], np.asarray(pool["energy"], float)])
    out["score"] = np.concatenate([[1.0 - combined[-1]], np.asarray(pool["score"], float)])
    return out


__all__ = ["naive_first", "naive_state"]
