"""The learned methods with the EBM in the loop: the paper's hybrid (the EBM inside Stein ICP),
the EBM alone, the weakly integrated baseline, and their variants.

``hybrid``: one preshape (the widest) is optimised; every iteration the EBM's gradient ∇E of
each particle goes to the core, which combines it with the matching gradient by the dynamic
weight w = ‖∇E‖ / ‖N ḡ‖ (``SteinIcp.step_hybrid``). At the end each particle takes the preshape
of lowest non-colliding matching error and the grasps are ordered collision-free first, then
by energy (``ERROR_WEIGHT`` mixes in the min–max normalised matching error).
``hybrid-metrics`` re-orders AS-ICP's grasps by ``norm(energy) + norm(matching error)``.
``hybrid+fallback`` (``hybrid+cost+fallback``) is ``hybrid`` (``hybrid+cost``) with AS-ICP's
grasps as a fallback pool when no particle ends collision-free. ``hybrid+cost`` adds PartialError
(penalises approaches near horizontal or from below) and PointInGrasp (rewards cloud points
inside the closing region) to the energy. ``hybrid+rerank`` (``hybrid+rerank3``) is
``hybrid+fallback`` ordered by :func:`steingrasp.methods.rerank.rerank_pool`.

Where the constants come from: ``reports/tuning`` (``studies/tune_hybrid.py``) and
``docs/history.md`` ("Measurements behind the learned methods' constants").
"""

from __future__ import annotations

import functools
import time

import numpy as np

from .. import _core
from .as_icp import plan_as_icp
from .models import get_core_model, model_pairs
from .ordering import by_energy_and_error
from .request import PlanRequest
from .rerank import rerank_pool

#: Scale of the energy (and of the extra costs) in the hybrid update, an inverse temperature
#: (``reports/tuning``).
ENERGY_WEIGHT = 10.0
#: Power p of the energy's fade (1 − k/K)^p over the iterations k of K; 0 keeps it constant.
ENERGY_DECAY = 0.0
#: Weight of the normalised matching error against the normalised energy in the final order of
#: ``ebm``, ``hybrid`` and ``hybrid+cost``: 0, the energy alone (``reports/tuning``).
ERROR_WEIGHT = 0.0
#: ``hybrid-metrics`` keeps its definition, norm(energy) + norm(matching error).
METRICS_ERROR_WEIGHT = 1.0
#: The costs of ``hybrid+cost``: weight of PartialError and of PointInGrasp, and the approach
#: z-component above which PartialError grows (−0.5: less than 30° below horizontal).
PARTIAL_ERROR_WEIGHT = 1.0
POINT_IN_GRASP_WEIGHT = 1.0
PARTIAL_ERROR_ONSET = -0.5


def _pop_weight(params: dict, name: str, default: float) -> float:
    """``params.pop(name, default)`` as a float; ValueError unless finite and >= 0."""
    value = float(params.pop(name, default))
    if not (np.isfinite(value) and value >= 0):
        raise ValueError(f"{name} must be finite and >= 0, got {value}")
    return value


def _rotation_and_jacobian(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation matrices ``(J, 3, 3)`` of quaternions ``(J, 4)`` (w, x, y, z), normalised first,
    and ``dR/dq`` ``(J, 3, 3, 4)`` with respect to the unnormalised quaternion."""
    norm = np.maximum(np.linalg.norm(q, axis=1, keepdims=True), 1e-12)
    u = q / norm
    w, x, y, z = u.T
    o = np.zeros_like(w)
    rot = np.stack(
        [
            1 - 2 * (y * y + z * z),
            2 * (x * y - w * z),
            2 * (x * z + w * y),
            2 * (x * y + w * z),
            1 - 2 * (x * x + z * z),
            2 * (y * z - w * x),
            2 * (x * z - w * y),
            2 * (y * z + w * x),
            1 - 2 * (x * x + y * y),
        ],
        axis=1,
    ).reshape(-1, 3, 3)
    d_unit = np.stack(
        [  # rows R00..R22, columns d/dw, d/dx, d/dy, d/dz
            [o, o, -4 * y, -4 * z],
            [-2 * z, 2 * y, 2 * x, -2 * w],
            [2 * y, 2 * z, 2 * w, 2 * x],
            [2 * z, 2 * y, 2 * x, 2 * w],
            [o, -4 * x, o, -4 * z],
            [-2 * x, -2 * w, 2 * z, 2 * y],
            [-2 * y, 2 * z, -2 * w, 2 * x],
            [2 * x, 2 * w, 2 * z, 2 * y],
            [o, -4 * x, -4 * y, o],
        ]
    ).transpose(2, 0, 1)
    # Through the normalisation: d(q/|q|)/dq = (I − u uᵀ) / |q|.
    tangent = (np.eye(4)[None] - u[:, :, None] * u[:, None, :]) / norm[:, :, None]
    return rot, (d_unit @ tangent).reshape(-1, 3, 3, 4)


def cost_gradients(tq: np.ndarray, cloud: np.ndarray, gripper, width: float) -> np.ndarray:
    """Gradient ``(J, 7)`` of PartialError + PointInGrasp at poses ``(J, 7)`` (analytic, numpy;
    ``tests/test_hybrid.py`` holds it to torch's autograd).

    PartialError = relu(a_z − onset)² with ``a_z`` the approach's world z; PointInGrasp =
    −mean over cloud points of a soft indicator of the closing region (sigmoids 2 mm wide).
    """
    tq = np.asarray(tq, dtype=np.float64)
    pts = np.asarray(cloud, dtype=np.float64)
    rot, d_rot = _rotation_and_jacobian(tq[:, 3:])
    d = pts[None] - tq[:, None, :3]  # (J, N, 3) world offsets from the hand origin
    local = np.einsum("jik,jni->jnk", rot, d) - np.asarray(gripper.tcp, dtype=np.float64)
    half = np.array([0.01, width / 2, 0.02])
    soft = 1.0 / (1.0 + np.exp(-(half - np.abs(local)) / 0.002))  # (J, N, 3)
    inside = soft.prod(axis=2)
    # d(−mean inside)/d local: each factor's sigmoid derivative, times the other two.
    d_local = (inside[..., None] * (1 - soft) * np.sign(local) / 0.002) / len(pts)
    grad_t = -np.einsum("jik,jnk->ji", rot, d_local)
    grad_rot = np.einsum("jni,jnk->jik", d, d_local)  # dL/dR_ik = Σ_n d_i · dL/dlocal_k
    grad_rot *= POINT_IN_GRASP_WEIGHT
    approach_z = rot[:, 2, 2]
    grad_rot[:, 2, 2] += PARTIAL_ERROR_WEIGHT * 2 * np.maximum(approach_z - PARTIAL_ERROR_ONSET, 0)
    grad_q = np.einsum("jik,jikq->jq", grad_rot, d_rot)
    return np.hstack([POINT_IN_GRASP_WEIGHT * grad_t, grad_q])


def plan_learned(req: PlanRequest, *, use_matching: bool, costs: bool) -> tuple[dict, dict]:
    """The ``ebm``, ``hybrid`` and ``hybrid+cost`` methods (see the module docstring). The energy
    and its gradient come from the Rust core; ``ebm`` and ``hybrid`` run their whole loop there
    (``SteinIcp.run_with_energy``), ``hybrid+cost`` adds its costs between core steps."""
    params = dict(req.params)
    ebm, load_s = get_core_model(params.pop("model", None), req.gripper)
    energy_weight = _pop_weight(params, "energy_weight", ENERGY_WEIGHT)
    energy_decay = _pop_weight(params, "energy_decay", ENERGY_DECAY)
    error_weight = _pop_weight(params, "error_weight", ERROR_WEIGHT)
    if not use_matching:  # the EBM alone: no matching, no centre pull; collisions still count
        params["match_weight"] = 0.0
        params["centroid_weight"] = 0.0
    gripper = req.gripper
    preshape = int(np.argmax(gripper.widths))
    width = float(gripper.widths[preshape])
    t0 = time.perf_counter()
    run = req.stein_icp([preshape], params)
    feats = ebm.object_features(req.cloud)
    t1 = time.perf_counter()
    iterations = int(params.get("iterations", _core.default_params()["iterations"]))
    bar = None
    if req.progress:
        from tqdm import tqdm

        bar = tqdm(
            total=iterations,
            desc="hybrid" if use_matching else "ebm",
            unit="it",
            leave=False,
            delay=1.0,
        )
    loop = _energy_loop_with_costs if costs else _energy_loop_in_core
    energy_s = loop(
        req, run, ebm, feats, width, iterations, energy_weight, energy_decay, use_matching, bar
    )
    if bar is not None:
        bar.close()
    t2 = time.perf_counter()
    result = run.finish(list(range(len(gripper.widths))))
    poses = np.asarray(result["poses"], dtype=float)
    energy = ebm.energy(None, poses, result["width"], features=feats, threads=req.threads)
    result = by_energy_and_error(result, energy, error_weight)
    t3 = time.perf_counter()
    return result, {
        "ebm_load_s": load_s,
        "features_s": t1 - t0,
        "svgd_s": (t2 - t1) - energy_s,
        "energy_s": energy_s,
        "ranking_s": t3 - t2,
    }


def _energy_loop_in_core(req, run, ebm, feats, width, iterations, weight, decay, matching, bar):
    """The whole loop in the core, ten iterations a call (for the progress bar); returns the
    seconds the core spent on the energy."""
    (preshape,) = ebm.preshape_of([width])
    feature, centroid = feats
    energy_s = 0.0
    while run.iteration < iterations:
        done, seconds = run.run_with_energy(
            ebm.core,
            feature,
            list(map(float, centroid)),
            int(preshape),
            weight,
            decay,
            matching,
            10,
        )
        energy_s += seconds
        if bar is not None:
            bar.update(done)
    return energy_s


def _energy_loop_with_costs(req, run, ebm, feats, width, iterations, weight, decay, matching, bar):
    """``hybrid+cost``: the core's energy gradient plus the costs (numpy), one core step per
    iteration; returns the seconds spent on energy and costs."""
    energy_s = 0.0
    while run.iteration < iterations:
        states = np.asarray(run.states)
        te = time.perf_counter()
        _, grad = ebm.energy(
            None,
            states,
            np.full(len(states), width),
            grad=True,
            features=feats,
            threads=req.threads,
        )
        grad = grad + cost_gradients(states, req.cloud, req.gripper, width)
        # (1 − k/K)^p: late iterations leave the particles to matching and collision.
        fade = (1.0 - run.iteration / iterations) ** decay if decay else 1.0
        grad = weight * fade * grad
        energy_s += time.perf_counter() - te
        if matching:
            run.step_hybrid(grad)
        else:
            run.step(-grad)
        if bar is not None:
            bar.update()
    return energy_s


def plan_hybrid_metrics(req: PlanRequest) -> tuple[dict, dict]:
    """``hybrid-metrics``: AS-ICP over all preshapes, its grasps re-ordered by norm(energy) +
    norm(error), the paper's weakly integrated baseline."""
    params = dict(req.params)
    ebm, load_s = get_core_model(params.pop("model", None), req.gripper)
    for name in ("energy_weight", "energy_decay"):  # no SVGD with the energy here
        params.pop(name, None)
    error_weight = _pop_weight(params, "error_weight", METRICS_ERROR_WEIGHT)
    result, timing = plan_as_icp(req.with_params(params))
    t0 = time.perf_counter()
    poses = np.asarray(result["poses"], float)
    energy = ebm.energy(req.cloud, poses, result["width"], threads=req.threads)
    result = by_energy_and_error(result, energy, error_weight)
    return result, {"ebm_load_s": load_s, **timing, "energy_s": time.perf_counter() - t0}


def plan_hybrid_fallback(
    req: PlanRequest, *, costs: bool = False, rerank: tuple = ()
) -> tuple[dict, dict]:
    """``hybrid`` (``hybrid+cost`` with ``costs``); when none of its particles ends
    collision-free, AS-ICP's grasps over all preshapes join the pool, which is then ordered as the
    hybrid orders (collision-free first, then energy). With ``rerank``, ``(model, weight)`` pairs
    beside the plan's model (``params["rerank_models"]`` replaces them), the pool is ordered by
    :func:`~steingrasp.methods.rerank.rerank_pool` (``hybrid+rerank``, ``hybrid+rerank3``)."""
    params = dict(req.params)
    partners = model_pairs(params.pop("rerank_models", rerank)) if rerank else ()
    req = req.with_params(params)
    result, timing = plan_learned(req, use_matching=True, costs=costs)
    timing["fallback_s"] = 0.0
    pool = result
    if not np.asarray(result["collision_free"], bool).any():
        t0 = time.perf_counter()
        error_weight = float(params.get("error_weight", ERROR_WEIGHT))
        extra, _ = plan_hybrid_metrics(req.with_params({**params, "error_weight": error_weight}))
        keys = [k for k in result if k in extra and k not in ("energy", "score")]
        pool = {k: np.concatenate([np.asarray(result[k]), np.asarray(extra[k])]) for k in keys}
        energy = np.concatenate([result["energy"], extra["energy"]])
        pool = by_energy_and_error(pool, energy, error_weight)
        timing["fallback_s"] = time.perf_counter() - t0
    if not rerank:
        return pool, timing
    t0 = time.perf_counter()
    pool = rerank_pool(req, pool, partners)
    timing["rerank_s"] = time.perf_counter() - t0
    return pool, timing


def hybrid_methods() -> dict:
    """``{name: planner}`` of this module's methods."""
    from .rerank import RERANK3_MODELS, RERANK_MODELS

    fallback = plan_hybrid_fallback
    return {
        "ebm": functools.partial(plan_learned, use_matching=False, costs=False),
        "hybrid-metrics": plan_hybrid_metrics,
        "hybrid": functools.partial(plan_learned, use_matching=True, costs=False),
        "hybrid+cost": functools.partial(plan_learned, use_matching=True, costs=True),
        "hybrid+fallback": fallback,
        "hybrid+cost+fallback": functools.partial(fallback, costs=True),
        "hybrid+rerank": functools.partial(fallback, rerank=RERANK_MODELS),
        "hybrid+rerank3": functools.partial(fallback, rerank=RERANK3_MODELS),
    }


__all__ = [
    "cost_gradients",
    "hybrid_methods",
    "plan_hybrid_fallback",
    "plan_hybrid_metrics",
    "plan_learned",
]
