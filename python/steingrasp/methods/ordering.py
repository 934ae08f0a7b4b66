"""Final orders of a pool of grasps: what comes first, then by which energy.

Every function takes and returns the core's result arrays (``poses``, ``width``,
``collision_free``, ``matching_error``, clearances, …), re-ordered best first, with ``energy``
and ``score`` (in [0, 1]; 0 for the grasps that did not pass the first key) set.
"""

from __future__ import annotations

import numpy as np

from .. import _core

#: Gate of ``hybrid+rerank``'s final order: table clearance above this (the core's default
#: ``table_clearance``; a plan's own ``table_clearance`` replaces it),
RERANK_TABLE_CLEARANCE = float(_core.default_params()["table_clearance"])
#: hull at most this deep into the observed points (the core's clearance is the signed distance),
RERANK_OBJECT_TOLERANCE = 0.005
#: and at most this far into the unseen space beyond ``occlusion_tolerance``, metres.
RERANK_OCCLUSION_TOLERANCE = 0.03
#: A scene's obstacles get no tolerance: a neighbour is not the object the fingers may press
#: into, so the gate keeps the strict check's clearance from them (the core's
#: ``object_clearance``), metres.
RERANK_OBSTACLE_CLEARANCE = float(_core.default_params()["object_clearance"])


def norm01(x: np.ndarray) -> np.ndarray:
    """Min–max normalisation to [0, 1] (zeros when constant; NaN counts as the worst)."""
    x = np.where(np.isfinite(x), x, np.nanmax(x) if np.isfinite(x).any() else 0.0)
    span = float(x.max() - x.min()) if len(x) else 0.0
    return (x - x.min()) / span if span > 0 else np.zeros_like(x)


def by_energy_and_error(result: dict, energy: np.ndarray, error_weight: float) -> dict:
    """Collision-free (strict check) first, then by norm(energy) + w·norm(matching error):
    the order of ``ebm``, ``hybrid`` and (w = 1) ``hybrid-metrics``."""
    err = np.asarray(result["matching_error"], float)
    free = np.asarray(result["collision_free"], bool)
    combined = (norm01(energy) + error_weight * norm01(err)) / (1.0 + error_weight)
    order = np.lexsort((combined, ~free))
    out = {k: np.asarray(v)[order] for k, v in result.items()}
    out["energy"] = energy[order]
    out["score"] = np.where(out["collision_free"], 1.0 - combined[order], 0.0)
    return out


def rerank_gate(result: dict, table_clearance: float = RERANK_TABLE_CLEARANCE) -> np.ndarray:
    """``(m,)`` bool: the grasps that ``hybrid+rerank`` puts first (see the constants above);
    a diverged (non-finite) pose never passes."""
    poses = np.asarray(result["poses"], float)
    occluded = np.asarray(result["occluded_depth"], float)  # −inf without a viewpoint
    # +inf without obstacles (and in pools ranked before the core had them).
    obstacle = np.asarray(result.get("obstacle_clearance", np.full(len(poses), np.inf)), float)
    return (
        np.isfinite(poses).all(axis=1)
        & (np.asarray(result["table_clearance"], float) > table_clearance)
        & (np.asarray(result["object_clearance"], float) > -RERANK_OBJECT_TOLERANCE)
        & (obstacle > RERANK_OBSTACLE_CLEARANCE)
        & ~(occluded > RERANK_OCCLUSION_TOLERANCE)
    )


#: Observed points a grasp's closing region must hold to count as enclosing the object
#: (:func:`encloses_points`).
ENCLOSING_MIN_POINTS = 1


def encloses_points(result: dict, min_points: int = ENCLOSING_MIN_POINTS) -> np.ndarray:
    """``(m,)`` bool: the pool's grasps with at least ``min_points`` observed points in the
    closing region between the pads (the core's ``points_in_grasp``). A grasp of empty air
    beside a sparsely seen object passes the strict check and can score well; this key puts
    the grasps that close on something first."""
    return np.asarray(result["points_in_grasp"]) >= min_points


def ensemble_order(
    energies: list,
    weights: list,
    first: np.ndarray,
    second: np.ndarray | None = None,
    extra: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """``(order (m,), combined (m,))``: the pool's indices, best first, and its weighted mean of
    the min–max normalised ``energies`` plus ``extra``. The arguments are
    :func:`by_ensemble`'s."""
    combined = sum(w * norm01(e) for w, e in zip(weights, energies, strict=True)) / sum(weights)
    if extra is not None:
        combined = combined + np.asarray(extra, float)
    first = np.asarray(first, bool)
    keys = (combined, ~first) if second is None else (combined, ~np.asarray(second, bool), ~first)
    return np.lexsort(keys), combined


def take_order(
    result: dict, order: np.ndarray, energy: np.ndarray, combined: np.ndarray, first: np.ndarray
) -> dict:
    """The pool ``result`` in ``order`` (:func:`ensemble_order`), ``energy`` (the first model's)
    and ``score`` (1 − ``combined`` where ``first``, else 0) in the same order."""
    out = {k: np.asarray(v)[order] for k, v in result.items() if k not in ("energy", "score")}
    out["energy"] = np.asarray(energy)[order]
    out["score"] = np.where(np.asarray(first, bool)[order], 1.0 - combined[order], 0.0)
    return out


def by_ensemble(
    result: dict,
    energies: list,
    weights: list,
    first: np.ndarray,
    second: np.ndarray | None = None,
    extra: np.ndarray | None = None,
) -> dict:
    """The grasps where ``first`` is true first, among them those where ``second`` is (when
    given), then by the weighted mean of the min–max normalised ``energies`` plus ``extra``
    (when given; lowest first); ``energy`` keeps the first model's.

    Parameters
    ----------
    result : dict of (m, ...) arrays
        The pool.
    energies : list of (m,) arrays
        One per model.
    weights : list of float
        One per model, >= 0, not all 0.
    first : (m,) bool
        The first sort key: the strict collision flag (``as-icp+ebm``) or
        :func:`rerank_gate` (``hybrid+rerank``).
    second : (m,) bool, optional
        The second key (:func:`encloses_points`), or None.
    extra : (m,) float, optional
        A term added to the normalised energy (:mod:`.middle_prior`'s, weighted), or None.
    """
    order, combined = ensemble_order(energies, weights, first, second, extra)
    return take_order(result, order, energies[0], combined, first)


__all__ = [
    "RERANK_OBJECT_TOLERANCE",
    "RERANK_OBSTACLE_CLEARANCE",
    "RERANK_OCCLUSION_TOLERANCE",
    "RERANK_TABLE_CLEARANCE",
    "by_energy_and_error",
    "ENCLOSING_MIN_POINTS",
    "by_ensemble",
    "ensemble_order",
    "take_order",
    "encloses_points",
    "norm01",
    "rerank_gate",
]
