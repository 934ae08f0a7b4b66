"""Methods that re-order a finished pool by an ensemble of energy models: the default
``as-icp+ebm``, and the ensemble step of ``hybrid+rerank`` / ``hybrid+rerank3``.

The constants' choices and their measurements are in ``reports/validation_v3/models``
(``POOL_MODELS``), ``reports/household_choice`` (``PROPOSAL_POOL_MODELS``,
``ENCLOSING_FIRST``), ``reports/rerank`` and ``docs/history.md``
(``RERANK_*``).
"""

from __future__ import annotations

import time

import numpy as np

from .as_icp import plan_as_icp, plan_as_icp_proposals
from .middle_prior import middle_offsets
from .models import get_core_model, model_pairs
from .naive_gate import naive_first
from .ordering import (
    RERANK_TABLE_CLEARANCE,
    by_ensemble,
    encloses_points,
    ensemble_order,
    rerank_gate,
    take_order,
)
from .request import PlanRequest

#: ``as-icp+ebm``: the ``(model, weight)`` pairs whose normalised energies, averaged, order
#: AS-ICP's collision-free grasps (``params["rerank_models"]`` replaces them). Chosen on labelled
#: pools of the validation objects only, relabelled under protocol 3, among models trained on
#: protocol-3 labels (``reports/validation_v3/models``; before: ``frozen_hard`` + ``ycb_round2``).
POOL_MODELS = (("frozen_hard_v3", 1.0), ("frozen_hard_v3_s1", 1.0))
#: ``as-icp+proposals+ebm`` (the default): the same for AS-ICP's grasps and the proposals in one
#: pool. Chosen on unseen household validation objects and the frozen validation pools by a rule
#: fixed before scoring (``reports/model_choice_v2``): the model trained on the Franka's data
#: (the frozen and household training sets and their labelled proposals) beside the joint model
#: that also learned the 2F-85's (each grasp with its own hand's points), +5.0 points
#: (+2.7..+7.3) over the first alone on 600 household validation groups (before:
#: ``household_props_hard_v3_s1`` alone, ``reports/household_choice``); and a third, the joint
#: model's recipe trained with a second view of 922 of the 954 household training objects
#: (``reports/validation_extra``: +1.6 points, +0.4..+2.9, on 1000 new household validation
#: groups; +2.7 on the 300 that confirmed it). The joint models are bundled as their copies
#: with the Franka's point sets (``steingrasp ebm retarget joint_props_hard_v3_s1 --gripper
#: franka_panda``; the bytes the validation and test runs used) so that a plain install plans
#: without the ``train`` extra that retargeting needs.
PROPOSAL_POOL_MODELS = (
    ("household_props_hard_v3_s1", 1.0),
    ("joint_props_hard_v3_s1_franka", 1.0),
    ("joint_view1_props_hard_v3_s1_franka", 1.0),
)
#: ``as-icp+proposals+ebm`` for another hand: the models that order its pool, by gripper name,
#: chosen on validation (``reports/gripper_choice``). A hand without an entry gets
#: :data:`PROPOSAL_POOL_MODELS`, which score its grasps with its own point sets.
#: The 2F-85's: one model trained on the Franka's data and the 2F-85's own, each grasp seen
#: with its own hand's points (0.844 on validation against 0.777 for the Franka's model on the
#: 2F-85's points and 0.520 on the Franka's).
GRIPPER_POOL_MODELS: dict[str, tuple] = {"robotiq_2f85": (("joint_props_hard_v3_s1", 1.0),)}
#: ``as-icp+proposals+ebm``: among the collision-free grasps, those that enclose observed points
#: (:func:`~steingrasp.methods.ordering.encloses_points`) first (``params["enclosing_first"]``
#: overrides it). Off: on the household validation run it gained +3.2 points (-0.2..+6.8), short
#: of its rule (``reports/household_choice``).
ENCLOSING_FIRST = False
#: ``as-icp+proposals+ebm``: the naive top-down grasp goes first where it passes the strict
#: check and the models' normalised energy of it is at most the top grasp's plus this margin
#: (:func:`~steingrasp.methods.naive_gate.naive_first`; ``params["naive_gate"]`` overrides
#: it; −inf: never). Chosen on validation by a rule fixed before scoring
#: (``reports/naive_gate``): +0.5 points on unseen household validation objects (+0.0..+1.2),
#: flashlights from 1.3 points below naive to 1.2 above.
NAIVE_GATE = 0.0
#: ``as-icp+proposals+ebm``: the weight of the grasp-near-the-middle term on long clouds
#: (:mod:`~steingrasp.methods.middle_prior`) added to the models' normalised energy, in the
#: order and in the naive gate (``params["middle_weight"]`` overrides it; 0: off). Off: on 700
#: new household validation groups, weight 0.2 gained +0.7 points (-0.4..+1.9), short of the
#: point its rule asks (``reports/validation_extra2``).
MIDDLE_WEIGHT = 0.0
#: The gate was measured for these hands on single objects only: another hand, or a scene with
#: obstacles (``--scene``), keeps it off.
NAIVE_GATE_GRIPPERS = ("franka_panda",)
#: The hands whose default order (``as-icp+proposals+ebm``) was chosen on validation; the
#: learned methods warn for any other (``steingrasp.planning``), and the default's for any hand
#: not listed (``reports/gripper_choice``).
VALIDATED_GRIPPERS = ("franka_panda", "robotiq_2f85")
#: ``hybrid+rerank``: the model beside the plan's (weight 1) and its weight
#: (``reports/rerank``, chosen on training objects).
RERANK_MODEL = "ycb_group"
RERANK_MODEL_WEIGHT = 0.5
RERANK_MODELS = ((RERANK_MODEL, RERANK_MODEL_WEIGHT),)
#: ``hybrid+rerank3``: the third-round model joins at the plan model's weight (``reports/rerank``).
RERANK3_MODELS = (("ycb_round3", 1.0), (RERANK_MODEL, RERANK_MODEL_WEIGHT))

#: Parameters of the hybrid loop that mean nothing to a method without SVGD on the energy.
_HYBRID_ONLY = ("energy_weight", "energy_decay", "error_weight")


def plan_pool_rank(
    req: PlanRequest,
    *,
    models: tuple = POOL_MODELS,
    base=plan_as_icp,
    enclosing: bool = False,
    naive_gate: float = -np.inf,
    middle_weight: float = 0.0,
):
    """``as-icp+ebm``: AS-ICP over all preshapes (the pool its training data labels), ordered
    collision-free first, then by the ensemble's normalised energies (:data:`POOL_MODELS`;
    ``model=`` puts one model in their place). The energies come from the Rust core.

    ``base`` is the planner whose pool is ordered (:func:`plan_pool_rank_proposals` passes
    AS-ICP's grasps and the heuristic proposals together); it returns ``(result, timing)``.
    ``enclosing``: among the collision-free grasps, those that enclose observed points first
    (``params["enclosing_first"]`` overrides it). ``naive_gate``: the margin of
    :func:`~steingrasp.methods.naive_gate.naive_first` (``params["naive_gate"]`` overrides it;
    −inf: off). ``middle_weight``: the weight of the grasp-near-the-middle term
    (:func:`~steingrasp.methods.middle_prior.middle_offsets`; ``params["middle_weight"]``
    overrides it; 0: off).
    """
    params = dict(req.params)
    if "model" in params:  # ``as-icp+ebm:MODEL``: that model alone
        models = ((params.pop("model"), 1.0),)
    models = model_pairs(params.pop("rerank_models", models))
    enclosing = bool(params.pop("enclosing_first", enclosing))
    naive_gate = float(params.pop("naive_gate", naive_gate))
    middle_weight = float(params.pop("middle_weight", middle_weight))
    for name in _HYBRID_ONLY:
        params.pop(name, None)
    loaded = [(get_core_model(name, req.gripper), w) for name, w in models]
    result, timing = base(req.with_params(params))
    t0 = time.perf_counter()
    poses = np.asarray(result["poses"], float)
    widths = np.asarray(result["width"], float)
    energies = [ebm.energy(req.cloud, poses, widths, threads=req.threads) for (ebm, _), _ in loaded]
    second = encloses_points(result) if enclosing else None
    extra = (
        middle_weight * middle_offsets(req.cloud, poses, req.gripper.tcp) if middle_weight else None
    )
    weights = [w for _, w in loaded]
    free = result["collision_free"]
    order, combined = ensemble_order(energies, weights, free, second, extra)
    out = take_order(result, order, energies[0], combined, free)
    gate_models = [(ebm, w) for (ebm, _), w in loaded]
    ordered_energies = [e[order] for e in energies]  # the gate scores only the naive grasp anew
    out = naive_first(
        req.with_params(params), out, gate_models, naive_gate, middle_weight, ordered_energies
    )
    load_s = sum(s for (_, s), _ in loaded)
    return out, {"ebm_load_s": load_s, **timing, "energy_s": time.perf_counter() - t0}


def plan_pool_rank_proposals(req: PlanRequest, *, models: tuple | None = None):
    """``as-icp+proposals+ebm`` (the default): AS-ICP's 224 grasps and the heuristic proposals
    (:mod:`steingrasp.proposals`, about 60 per view) in one pool, in ``as-icp+ebm``'s order:
    collision-free by the strict check first, then the models' mean min–max normalised energy
    over the whole pool (:data:`PROPOSAL_POOL_MODELS`). The pool was chosen on labelled
    validation pools (``reports/validation_v2/proposals``), its model on household and frozen
    validation sets (``reports/household_choice``). With :data:`ENCLOSING_FIRST`, the
    collision-free grasps that enclose observed points come first; then the naive grasp may
    take the first place (:data:`NAIVE_GATE`, for the hands of :data:`NAIVE_GATE_GRIPPERS`
    without obstacles). Another hand's pool is
    ordered by its models of :data:`GRIPPER_POOL_MODELS` where it has some."""
    if models is None:
        models = GRIPPER_POOL_MODELS.get(req.gripper.name, PROPOSAL_POOL_MODELS)
    measured = req.gripper.name in NAIVE_GATE_GRIPPERS and req.obstacles is None
    return plan_pool_rank(
        req,
        models=models,
        base=plan_as_icp_proposals,
        enclosing=ENCLOSING_FIRST,
        naive_gate=NAIVE_GATE if measured else -np.inf,
        middle_weight=MIDDLE_WEIGHT,
    )


def rerank_pool(req: PlanRequest, pool: dict, partners: tuple) -> dict:
    """``hybrid+rerank``'s final order of a finished pool: :func:`rerank_gate` first, then the
    mean of the plan model's energy (``pool["energy"]``, weight 1) and the ``partners``'
    ``(model, weight)`` energies, all min–max normalised (the core's energies)."""
    poses = np.asarray(pool["poses"], float)
    widths = np.asarray(pool["width"], float)
    energies = [np.asarray(pool["energy"], float)]
    energies += [
        get_core_model(name, req.gripper)[0].energy(req.cloud, poses, widths, threads=req.threads)
        for name, _ in partners
    ]
    weights = [1.0] + [w for _, w in partners]
    table = float(req.params.get("table_clearance", RERANK_TABLE_CLEARANCE))
    return by_ensemble(pool, energies, weights, rerank_gate(pool, table))


__all__ = [
    "GRIPPER_POOL_MODELS",
    "MIDDLE_WEIGHT",
    "NAIVE_GATE",
    "NAIVE_GATE_GRIPPERS",
    "POOL_MODELS",
    "PROPOSAL_POOL_MODELS",
    "RERANK3_MODELS",
    "RERANK_MODEL",
    "RERANK_MODELS",
    "RERANK_MODEL_WEIGHT",
    "VALIDATED_GRIPPERS",
    "plan_pool_rank",
    "plan_pool_rank_proposals",
    "rerank_pool",
]
