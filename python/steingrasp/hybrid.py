"""The learned methods: the EBM inside Stein ICP (the paper's hybrid), the EBM alone, and the
weakly integrated baseline that re-ranks AS-ICP grasps by energy.

``hybrid``: one preshape (the widest) is optimised; every iteration the EBM's gradient ∇E of
each particle goes to the core, which combines it with the matching gradient by the dynamic
weight w = ‖∇E‖ / ‖N ḡ‖ (``SteinIcp.step_hybrid``). At the end each particle takes the preshape
of lowest non-colliding matching error and the grasps are ordered collision-free first, then
by energy (``ERROR_WEIGHT`` mixes in the min–max normalised matching error; ``hybrid-metrics``
orders by ``norm(energy) + norm(matching error)``).
``hybrid+fallback`` (``hybrid+cost+fallback``) is ``hybrid`` (``hybrid+cost``) with AS-ICP's
grasps as a fallback pool when no particle ends collision-free. ``hybrid+cost`` adds PartialError
(penalises approaches near horizontal or from below) and PointInGrasp (rewards cloud points
inside the closing region) to the energy.
``hybrid+rerank`` is ``hybrid+fallback`` with another final order: the min–max normalised
energies of two models (the plan's and :data:`RERANK_MODEL`) averaged, and instead of the strict
collision flag first, a looser gate first (:func:`rerank_gate`): clear of the table, at most
:data:`RERANK_OBJECT_TOLERANCE` into the observed points and :data:`RERANK_OCCLUSION_TOLERANCE`
into the unseen space. The strict flag is still reported per grasp. ``hybrid+rerank3`` is the
same with three models in the mean (:data:`RERANK3_MODELS`): the plan's, the third-round model
and the first-round one.
"""

from __future__ import annotations

import functools
import time

import numpy as np

from . import _core

#: Scale of the energy (and of the extra costs) in the hybrid update, an inverse temperature.
#: The dynamic weight gives the matching term the energy gradient's magnitude, so this scale sets
#: both against the centre pull and the collision penalty. Chosen on the 32 bundled views (seed 0,
#: top grasp lift-and-shaken): 13/32 at 10, 10/32 at 30, and at 1 the centre pull swamps both
#: (1/8 on a subset); AS-ICP scored 8/32 on the same views. The bundled objects are training
#: objects, so the experiment's unseen objects are the fair test of this choice.
ENERGY_WEIGHT = 10.0
#: Power p of the energy's fade (1 − k/K)^p over the iterations k of K; 0 keeps it constant.
ENERGY_DECAY = 0.0
#: Weight of the normalised matching error against the normalised energy in the final order of
#: ``ebm``, ``hybrid`` and ``hybrid+cost``: 0, the energy alone. Measured on training objects
#: (48 groups × 2 seeds, twice, ``studies/tune_hybrid.py``, ``reports/tuning/``): with the
#: second-round model the top grasp held in 52 % / 44 % of trials at 0 against 46 % / 38 % at 1
#: (the same particles, only re-ordered); with the first-round model 50 % against 42 %.
ERROR_WEIGHT = 0.0
#: ``hybrid-metrics`` keeps its definition, norm(energy) + norm(matching error).
METRICS_ERROR_WEIGHT = 1.0
#: The costs of ``hybrid+cost``: weight of PartialError and of PointInGrasp, and the approach
#: z-component above which PartialError grows (−0.5: less than 30° below horizontal).
PARTIAL_ERROR_WEIGHT = 1.0
POINT_IN_GRASP_WEIGHT = 1.0
PARTIAL_ERROR_ONSET = -0.5
#: The re-ranking of ``hybrid+rerank``, chosen on fully labelled plans (``hybrid+fallback`` with
#: ``ycb_round2``, planner seed 2000, not an experiment seed; every one of the pool's grasps
#: lift-and-shaken, ``studies/rerank_pool.py``, ``reports/rerank/``): the top grasp held in 60 %
#: of the 440 groups against 48 % for the strict flag first and one model. The strict flag
#: rejects many grasps that hold: the finger hull is up to 6 mm fatter than MuJoCo's finger
#: geoms, and the unseen space behind the surface is often empty.
#: Second model of the ensemble and its weight against the plan's model (weight 1).
RERANK_MODEL = "ycb_group"
RERANK_MODEL_WEIGHT = 0.5
#: The other models of ``hybrid+rerank``'s ensemble, ``(model, weight)`` pairs.
RERANK_MODELS = ((RERANK_MODEL, RERANK_MODEL_WEIGHT),)
#: ``hybrid+rerank3``: the third-round model ``ycb_round3`` (trained on the pool's training
#: objects too) joins at the plan model's weight. On the pool's groups that model never saw
#: (144 unseen, 44 of its validation groups) the top grasp held in 63.8 % against 62.2 %
#: (``studies/rerank_pool.py``), flat between weights 0.5 and 1.
RERANK3_MODELS = (("ycb_round3", 1.0), (RERANK_MODEL, RERANK_MODEL_WEIGHT))
#: ``as-icp+ebm``: AS-ICP's grasps over all preshapes, collision-free by the strict check first,
#: then by the weighted mean of the min–max normalised energies of these ``(model, weight)``
#: pairs (``params["rerank_models"]`` replaces them). The paper's weakly integrated baseline
#: re-ranks the same pool by one model's energy plus the matching error (``hybrid-metrics``).
#: Chosen on labelled pools of the validation objects (``reports/validation_v2``): the ``hard``
#: variant trained on ``data/frozen_train`` (collision-free failures as negatives) and the YCB
#: second-round model, the best of the single models and ensembles tried there.
POOL_MODELS = (("frozen_hard", 1.0), ("ycb_round2", 1.0))
#: Gate of the final order: table clearance above this (the core's default ``table_clearance``;
#: a plan's own ``table_clearance`` replaces it),
RERANK_TABLE_CLEARANCE = float(_core.default_params()["table_clearance"])
#: hull at most this deep into the observed points (the core's clearance is the signed distance),
RERANK_OBJECT_TOLERANCE = 0.005
#: and at most this far into the unseen space beyond ``occlusion_tolerance``, metres.
RERANK_OCCLUSION_TOLERANCE = 0.03


@functools.lru_cache(maxsize=4)
def _cached_model(path: str):
    from .ebm import load_model

    return load_model(path)


def get_model(model=None) -> tuple[object, float]:
    """The EBM ``model`` (a bundled name or a ``.safetensors`` path; None: the default model),
    cached per process, and the seconds this call spent loading it, including the first import
    of torch."""
    t0 = time.perf_counter()
    from .ebm.checkpoint import DEFAULT_MODEL, model_paths

    ebm = _cached_model(str(model_paths(model or DEFAULT_MODEL)[0].resolve()))
    return ebm, time.perf_counter() - t0


@functools.lru_cache(maxsize=8)
def _cached_core_model(path: str):
    from .ebm.inference import CoreEBM

    return CoreEBM(path)


def get_core_model(model=None) -> tuple[object, float]:
    """As :func:`get_model`, the energy computed in the Rust core (no torch): what the methods
    that only score grasps use (``as-icp+ebm``). Same energies as torch's up to float rounding
    (``tests/test_ebm_core.py``)."""
    t0 = time.perf_counter()
    from .ebm.files import DEFAULT_MODEL, model_paths

    ebm = _cached_core_model(str(model_paths(model or DEFAULT_MODEL)[0].resolve()))
    return ebm, time.perf_counter() - t0


def _pop_weight(params: dict, name: str, default: float) -> float:
    """``params.pop(name, default)`` as a float; ValueError unless finite and >= 0."""
    value = float(params.pop(name, default))
    if not (np.isfinite(value) and value >= 0):
        raise ValueError(f"{name} must be finite and >= 0, got {value}")
    return value


def _rerank_models(pairs) -> tuple:
    """``pairs`` of (model, weight) as a tuple; ValueError on an empty list, a malformed pair
    or a weight that is not finite and >= 0."""
    try:
        out = tuple((str(m), float(w)) for m, w in pairs)
    except (TypeError, ValueError) as e:
        raise ValueError(f"rerank_models must be (model, weight) pairs, got {pairs!r}") from e
    if not out:
        raise ValueError("rerank_models must name at least one model")
    for name, w in out:
        if not (np.isfinite(w) and w >= 0):
            raise ValueError(f"rerank_models weight of {name} must be finite and >= 0, got {w}")
    return out


def _norm01(x: np.ndarray) -> np.ndarray:
    """Min–max normalisation to [0, 1] (zeros when constant; NaN counts as the worst)."""
    x = np.where(np.isfinite(x), x, np.nanmax(x) if np.isfinite(x).any() else 0.0)
    span = float(x.max() - x.min()) if len(x) else 0.0
    return (x - x.min()) / span if span > 0 else np.zeros_like(x)


def _reorder(result: dict, energy: np.ndarray, error_weight: float) -> dict:
    """Result arrays ordered collision-free first, then by norm(energy) + w·norm(error)."""
    err = np.asarray(result["matching_error"], float)
    free = np.asarray(result["collision_free"], bool)
    combined = (_norm01(energy) + error_weight * _norm01(err)) / (1.0 + error_weight)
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
    return (
        np.isfinite(poses).all(axis=1)
        & (np.asarray(result["table_clearance"], float) > table_clearance)
        & (np.asarray(result["object_clearance"], float) > -RERANK_OBJECT_TOLERANCE)
        & ~(occluded > RERANK_OCCLUSION_TOLERANCE)
    )


def _rerank(
    result: dict, energies: list[np.ndarray], weights: list[float],
    table_clearance: float = RERANK_TABLE_CLEARANCE,
) -> dict:  # fmt: skip
    """Result arrays ordered by :func:`rerank_gate` first, then by the weighted mean of the
    min–max normalised ``energies``; ``energy`` keeps the plan's model (the first)."""
    combined = sum(w * _norm01(e) for w, e in zip(weights, energies, strict=True)) / sum(weights)
    ok = rerank_gate(result, table_clearance)
    order = np.lexsort((combined, ~ok))
    out = {k: np.asarray(v)[order] for k, v in result.items() if k not in ("energy", "score")}
    out["energy"] = np.asarray(energies[0])[order]
    out["score"] = np.where(ok[order], 1.0 - combined[order], 0.0)
    return out


def cost_gradients(tq: np.ndarray, cloud: np.ndarray, gripper, width: float) -> np.ndarray:
    """Gradient ``(J, 7)`` of PartialError + PointInGrasp at poses ``(J, 7)`` (torch autograd).

    PartialError = relu(a_z − onset)² with ``a_z`` the approach's world z; PointInGrasp =
    −mean over cloud points of a soft indicator of the closing region (sigmoids 2 mm wide).
    """
    import torch

    from .ebm.model import quat_to_matrix

    x = torch.as_tensor(tq, dtype=torch.float64).requires_grad_(True)
    rot = quat_to_matrix(x[:, 3:])
    approach_z = rot[:, 2, 2]
    partial = torch.relu(approach_z - PARTIAL_ERROR_ONSET) ** 2
    pts = torch.as_tensor(np.asarray(cloud, dtype=np.float64))
    tcp = torch.as_tensor(np.asarray(gripper.tcp, dtype=np.float64))
    local = torch.einsum("jik,jni->jnk", rot, pts[None] - x[:, None, :3]) - tcp
    half = torch.tensor([0.01, width / 2, 0.02], dtype=torch.float64)
    inside = torch.sigmoid((half - local.abs()) / 0.002).prod(dim=2)
    in_grasp = -inside.mean(dim=1)
    total = PARTIAL_ERROR_WEIGHT * partial + POINT_IN_GRASP_WEIGHT * in_grasp
    (g,) = torch.autograd.grad(total.sum(), x)
    return g.numpy()


def plan_learned(
    cloud, gripper, table_z, centroid, params, threads, progress, viewpoint, occlusion_tolerance,
    *, use_matching: bool, costs: bool,
) -> tuple[dict, dict]:  # fmt: skip
    """The ``ebm``, ``hybrid`` and ``hybrid+cost`` methods (see the module docstring)."""
    params = dict(params)
    ebm, load_s = get_model(params.pop("model", None))
    energy_weight = _pop_weight(params, "energy_weight", ENERGY_WEIGHT)
    energy_decay = _pop_weight(params, "energy_decay", ENERGY_DECAY)
    error_weight = _pop_weight(params, "error_weight", ERROR_WEIGHT)
    if not use_matching:  # the EBM alone: no matching, no centre pull; collisions still count
        params["match_weight"] = 0.0
        params["centroid_weight"] = 0.0
    preshape = int(np.argmax(gripper.widths))
    width = float(gripper.widths[preshape])
    t0 = time.perf_counter()
    run = _core.SteinIcp(
        cloud, gripper, [preshape], table_z, centroid, params, threads, viewpoint,
        occlusion_tolerance,
    )  # fmt: skip
    feats = ebm.object_features(cloud)
    t1 = time.perf_counter()
    iterations = int(params.get("iterations", _core.default_params()["iterations"]))
    energy_s = 0.0
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=iterations, desc="hybrid" if use_matching else "ebm", unit="it",
                   leave=False, delay=1.0)  # fmt: skip
    import torch

    # One torch thread: the per-iteration batch is small, and the core's threads run between.
    torch_threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        while run.iteration < iterations:
            states = np.asarray(run.states)
            te = time.perf_counter()
            _, grad = ebm.energy(
                None, states, np.full(len(states), width), grad=True, features=feats
            )
            if costs:
                grad = grad + cost_gradients(states, cloud, gripper, width)
            # (1 − k/K)^p: late iterations leave the particles to matching and collision.
            fade = (1.0 - run.iteration / iterations) ** energy_decay if energy_decay else 1.0
            grad = energy_weight * fade * grad
            energy_s += time.perf_counter() - te
            if use_matching:
                run.step_hybrid(grad)
            else:
                run.step(-grad)
            if bar is not None:
                bar.update()
    finally:
        torch.set_num_threads(torch_threads)
    if bar is not None:
        bar.close()
    t2 = time.perf_counter()
    result = run.finish(list(range(len(gripper.widths))))
    poses = np.asarray(result["poses"], dtype=float)
    energy = ebm.energy(None, poses, result["width"], features=feats)
    result = _reorder(result, energy, error_weight)
    t3 = time.perf_counter()
    svgd_s = (t2 - t1) - energy_s
    return result, {
        "ebm_load_s": load_s,
        "features_s": t1 - t0,
        "svgd_s": svgd_s,
        "energy_s": energy_s,
        "ranking_s": t3 - t2,
    }


def plan_hybrid_metrics(
    cloud, gripper, table_z, centroid, params, threads, progress, viewpoint, occlusion_tolerance
) -> tuple[dict, dict]:
    """AS-ICP over all preshapes, its grasps re-ordered by norm(energy) + norm(error)."""
    from .planning import _plan_as_icp

    params = dict(params)
    ebm, load_s = get_model(params.pop("model", None))
    for name in ("energy_weight", "energy_decay"):  # no SVGD with the energy here
        params.pop(name, None)
    error_weight = _pop_weight(params, "error_weight", METRICS_ERROR_WEIGHT)
    result, timing = _plan_as_icp(
        cloud, gripper, table_z, centroid, params, threads, progress, viewpoint,
        occlusion_tolerance,
    )  # fmt: skip
    t0 = time.perf_counter()
    energy = ebm.energy(cloud, np.asarray(result["poses"], float), result["width"])
    result = _reorder(result, energy, error_weight)
    return result, {"ebm_load_s": load_s, **timing, "energy_s": time.perf_counter() - t0}


def plan_hybrid_fallback(
    cloud, gripper, table_z, centroid, params, threads, progress, viewpoint, occlusion_tolerance,
    *, costs: bool = False, rerank: tuple = (),
) -> tuple[dict, dict]:  # fmt: skip
    """``hybrid`` (``hybrid+cost`` with ``costs``); when none of its particles ends
    collision-free, AS-ICP's grasps over all preshapes join the pool, which is then ordered as the
    hybrid orders (collision-free first, then energy). The hybrid optimises one preshape, and the
    energy's pull into the object leaves a fifth to a quarter of its plans without a collision-free
    particle, whose top grasps hold less often (a third of them in the experiment); AS-ICP almost
    always has collision-free grasps for the energy to choose from. With ``rerank``, ``(model,
    weight)`` pairs of the ensemble beside the plan's model (weight 1; ``params["rerank_models"]``
    replaces them), the pool (with or without the fallback) is ordered by :func:`_rerank`
    (``hybrid+rerank``, ``hybrid+rerank3``)."""
    params = dict(params)
    partners = _rerank_models(params.pop("rerank_models", rerank)) if rerank else ()
    args = (cloud, gripper, table_z, centroid, params, threads, progress, viewpoint,
            occlusion_tolerance)  # fmt: skip
    result, timing = plan_learned(*args, use_matching=True, costs=costs)
    timing["fallback_s"] = 0.0
    pool = result
    if not np.asarray(result["collision_free"], bool).any():
        t0 = time.perf_counter()
        error_weight = float(params.get("error_weight", ERROR_WEIGHT))
        extra, _ = plan_hybrid_metrics(
            *args[:4], {**params, "error_weight": error_weight}, *args[5:]
        )
        keys = [k for k in result if k in extra and k not in ("energy", "score")]
        pool = {k: np.concatenate([np.asarray(result[k]), np.asarray(extra[k])]) for k in keys}
        energy = np.concatenate([result["energy"], extra["energy"]])
        pool = _reorder(pool, energy, error_weight)
        timing["fallback_s"] = time.perf_counter() - t0
    if not rerank:
        return pool, timing
    t0 = time.perf_counter()
    poses = np.asarray(pool["poses"], float)
    widths = np.asarray(pool["width"], float)
    energies = [np.asarray(pool["energy"], float)]
    energies += [get_model(name)[0].energy(cloud, poses, widths) for name, _ in partners]
    weights = [1.0] + [w for _, w in partners]
    table = float(params.get("table_clearance", RERANK_TABLE_CLEARANCE))
    pool = _rerank(pool, energies, weights, table)
    timing["rerank_s"] = time.perf_counter() - t0
    return pool, timing


def plan_pool_rank(
    cloud, gripper, table_z, centroid, params, threads, progress, viewpoint, occlusion_tolerance,
    *, models: tuple = POOL_MODELS,
) -> tuple[dict, dict]:  # fmt: skip
    """``as-icp+ebm``: AS-ICP over all preshapes (the pool its training data labels), ordered
    collision-free first, then by the ensemble's normalised energies (:data:`POOL_MODELS`;
    ``model=`` puts one model in their place)."""
    from .planning import _plan_as_icp

    params = dict(params)
    if "model" in params:  # ``as-icp+ebm:MODEL``: that model alone
        models = ((params.pop("model"), 1.0),)
    models = _rerank_models(params.pop("rerank_models", models))
    for name in ("energy_weight", "energy_decay", "error_weight"):  # no SVGD energy here
        params.pop(name, None)
    loaded = [(get_core_model(name), w) for name, w in models]
    result, timing = _plan_as_icp(
        cloud, gripper, table_z, centroid, params, threads, progress, viewpoint,
        occlusion_tolerance,
    )  # fmt: skip
    t0 = time.perf_counter()
    poses = np.asarray(result["poses"], float)
    widths = np.asarray(result["width"], float)
    energies = [ebm.energy(cloud, poses, widths, threads=threads) for (ebm, _), _ in loaded]
    weights = [w for _, w in loaded]
    combined = sum(w * _norm01(e) for w, e in zip(weights, energies, strict=True)) / sum(weights)
    free = np.asarray(result["collision_free"], bool)
    order = np.lexsort((combined, ~free))
    out = {k: np.asarray(v)[order] for k, v in result.items()}
    out["energy"] = energies[0][order]
    out["score"] = np.where(out["collision_free"], 1.0 - combined[order], 0.0)
    load_s = sum(s for (_, s), _ in loaded)
    return out, {"ebm_load_s": load_s, **timing, "energy_s": time.perf_counter() - t0}


def register(methods: dict) -> None:
    """Adds the learned methods to the planner registry."""
    methods["ebm"] = functools.partial(plan_learned, use_matching=False, costs=False)
    methods["hybrid-metrics"] = plan_hybrid_metrics
    methods["hybrid"] = functools.partial(plan_learned, use_matching=True, costs=False)
    methods["hybrid+cost"] = functools.partial(plan_learned, use_matching=True, costs=True)
    methods["hybrid+fallback"] = plan_hybrid_fallback
    methods["hybrid+cost+fallback"] = functools.partial(plan_hybrid_fallback, costs=True)
    methods["hybrid+rerank"] = functools.partial(plan_hybrid_fallback, rerank=RERANK_MODELS)
    methods["hybrid+rerank3"] = functools.partial(plan_hybrid_fallback, rerank=RERANK3_MODELS)
    methods["as-icp+ebm"] = plan_pool_rank


__all__ = [
    "cost_gradients",
    "get_core_model",
    "get_model",
    "plan_hybrid_fallback",
    "plan_hybrid_metrics",
    "plan_learned",
    "plan_pool_rank",
    "register",
    "rerank_gate",
]
