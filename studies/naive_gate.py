"""When the model is unsure, the naive grasp: a gate between the default's top grasp and the
naive top-down grasp, measured offline on validation runs that hold both methods' trials.

Issue 26, item 4: on held-out household categories the default loses to the naive top-down
grasp on some (boxes, flashlights) and wins on others. A gate picks, per view, the naive grasp
when it passes the strict collision check and the model does not prefer the default's top grasp
by more than a margin ``delta``: ``E(naive) - E(top) <= delta``, the energies of the default's
model min-max normalised over the default's pool and the naive grasp together (as the method
normalises its pool). Its outcome on a group is then the recorded outcome of the grasp it picks
(the run's naive or default trial at seed 0), so no trial is simulated here; the default is
planned again at seed 0 to get its pool, and a group counts only where that plan puts the
recorded top grasp first again.

The rule, fixed before any margin is scored: **among the margins whose every household
category (of the runs given) is at least the naive grasp's mean minus 0.05, the margin with the
highest mean over all the groups of the runs given; if none keeps every category, the margin
with the smallest worst-category shortfall.** Usage (from the repository root)::

    python studies/naive_gate.py reports/household_validation reports/validation_v3/runs \\
        --out reports/household_validation/gate
"""

from __future__ import annotations

import argparse
import collections
import json
import sys
from pathlib import Path

import numpy as np
from steingrasp import _core, plan
from steingrasp.baselines import top_down
from steingrasp.data.generate import Group
from steingrasp.experiment.categories import object_categories
from steingrasp.experiment.split_report import cluster_bootstrap, load_run
from steingrasp.grasps import tq_from_pose
from steingrasp.grippers import DEFAULT_GRIPPER, load_gripper
from steingrasp.methods import DEFAULT_METHOD
from steingrasp.methods.models import get_core_model
from steingrasp.methods.rerank import GRIPPER_POOL_MODELS, PROPOSAL_POOL_MODELS
from steingrasp.planning import VIEW_CENTROID_WEIGHT, estimate_center, prepare_cloud

#: The margins scored: -inf never picks the naive grasp (the default), +inf whenever it is free.
DELTAS = (-np.inf, 0.0, 0.05, 0.1, 0.2, 0.3, 0.5, np.inf)


def strict_row(view, pose: np.ndarray, width: float, gripper) -> dict:
    """The core's strict check of one grasp on the view (its camera the viewpoint), at the
    preshape nearest ``width`` (as the gate checks it; before 2026-12-25 ``rank`` was left to
    try every preshape, which passed 14 of 700 2F-85 naive grasps that fail fully open): the
    core's ranked row, ``{name: (1,) array}`` (``collision_free``, ``table_clearance``, ...)."""
    cloud = np.asarray(view.points, float)
    cam = np.asarray(view.camera_pose)[:3, 3]
    params = {"particles": 1, "iterations": 1, "seed": 0, "centroid_weight": VIEW_CENTROID_WEIGHT}
    preshapes = [int(np.argmin(np.abs(np.asarray(gripper.widths) - width)))]
    centre = estimate_center(cloud, cam).tolist()
    run = _core.SteinIcp(
        cloud, gripper, preshapes, float(view.table_z), centre, params, 1, cam.tolist(), 0.01
    )
    t, q = tq_from_pose(pose[None])
    return run.rank(np.hstack([t, q]), preshapes)


def strict_free(view, pose: np.ndarray, width: float, gripper) -> bool:
    """Whether :func:`strict_row` passes the grasp."""
    return bool(np.asarray(strict_row(view, pose, width, gripper)["collision_free"])[0])


def group_features(shard: dict, gripper, models) -> dict | None:
    """The gate's inputs for one group of a run (None where the plan differs from the record)."""
    meta = shard["group"]
    view = Group(**meta).view()
    grasps = plan(
        view.points,
        method=DEFAULT_METHOD,
        table_z=view.table_z,
        viewpoint=view.camera_pose[:3, 3],
        seed=int(shard["records"][0]["seed"]),
        threads=1,
        **shard["plan_params"],
    )
    if np.abs(grasps.tcp[0] - np.asarray(shard["records"][0]["tcp"])).max() > 1e-9:
        return None
    naive = top_down(view.points, view.table_z, gripper=gripper.name)
    poses = np.concatenate([grasps.poses, naive.poses])
    widths = np.concatenate([grasps.widths, naive.widths])
    t, q = tq_from_pose(poses)
    cloud = prepare_cloud(view.points)
    energy = sum(
        w * get_core_model(m, gripper)[0].energy(cloud, np.hstack([t, q]), widths)
        for m, w in models
    ) / sum(w for _, w in models)
    e = (energy - energy.min()) / max(float(np.ptp(energy)), 1e-12)
    return {
        "margin": float(e[-1] - e[0]),
        "naive_free": strict_free(view, naive.poses[0], float(naive.widths[0]), gripper),
    }


def rows_of(run: Path, gripper, models, limit: int = 0, method: str = DEFAULT_METHOD) -> list[dict]:
    """One row per group that the run's naive and default trials both hold a record of (the
    first ``limit`` of them; 0: all). ``method``: the run's name for the trials of today's
    default (a run made before it was released names it ``as-icp+proposals+ebm:MODEL``)."""
    shards, _ = load_run(run)
    by = collections.defaultdict(dict)
    for s in shards:
        by[s["group_name"]][s["method"]] = s
    rows = []
    todo = [g for g, m in sorted(by.items()) if {"naive", method} <= set(m)]
    todo = todo[:limit] if limit else todo
    for k, g in enumerate(todo):
        d = by[g][method]
        feats = group_features(d, gripper, models)
        print(f"\r{run.name}: {k + 1}/{len(todo)}", end="", file=sys.stderr)
        if feats is None:
            continue
        rows.append(
            {
                "group": f"{run.name}/{g}",
                "object": d["object"],
                "naive": bool(by[g]["naive"]["records"][0]["success"]),
                "default": bool(d["records"][0]["success"]),
                **feats,
            }
        )
    print(file=sys.stderr)
    return rows


def gated(rows: list[dict], delta: float) -> dict[str, float]:
    """``{group: success}`` of the gate with margin ``delta``."""
    pick = lambda r: r["naive_free"] and r["margin"] <= delta  # noqa: E731
    return {r["group"]: float(r["naive"] if pick(r) else r["default"]) for r in rows}


def score(rows: list[dict]) -> dict:
    """Per margin: overall mean and interval, share of naive picks, per-category means."""
    obj = {r["group"]: r["object"] for r in rows}
    cats = object_categories(set(obj.values()))
    naive = {r["group"]: float(r["naive"]) for r in rows}
    out = {}
    for delta in DELTAS:
        res = gated(rows, delta)
        per_cat = {}
        for c in sorted(set(cats.values())):
            gs = [g for g in res if cats.get(obj[g]) == c]
            per_cat[c] = {
                "gate": float(np.mean([res[g] for g in gs])),
                "naive": float(np.mean([naive[g] for g in gs])),
            }
        picks = [r["naive_free"] and r["margin"] <= delta for r in rows]
        out[str(delta)] = {
            "mean": float(np.mean(list(res.values()))),
            "ci": cluster_bootstrap(res, obj),
            "naive_picked": float(np.mean(picks)),
            "categories": per_cat,
            "worst_shortfall": max([v["naive"] - v["gate"] for v in per_cat.values()], default=0.0),
        }
    return out


def choose(table: dict) -> str:
    """The rule of the module docstring."""
    keep = [d for d, r in table.items() if r["worst_shortfall"] <= 0.05]
    if keep:
        return max(keep, key=lambda d: (table[d]["mean"], -DELTAS.index(float(d))))
    return min(table, key=lambda d: (table[d]["worst_shortfall"], -table[d]["mean"]))


def render(table: dict, chosen: str, argv: list[str], counts: dict) -> str:
    cats = sorted(next(iter(table.values()))["categories"])
    lines = [
        "# A gate between the default's top grasp and the naive grasp, on validation runs",
        "",
        f"Made by `python studies/naive_gate.py {' '.join(argv)}`; {counts}. The naive grasp "
        "is picked where it passes the strict check and E(naive) − E(top) ≤ δ (normalised "
        "energies of the default's model over its pool and the naive grasp).",
        "",
        "| δ | mean | 95 % | naive picked | worst category − naive | " + " | ".join(cats) + " |",
        "|---|---:|---|---:|---:|" + "---:|" * len(cats),
    ]
    for d, r in table.items():
        lo, hi = r["ci"]
        cells = " | ".join(f"{r['categories'][c]['gate']:.3f}" for c in cats)
        lines.append(
            f"| {d} | {r['mean']:.3f} | {lo:.3f}–{hi:.3f} | {r['naive_picked']:.0%} | "
            f"{-r['worst_shortfall']:+.3f} | {cells} |"
        )
    naive_cells = " | ".join(
        f"{next(iter(table.values()))['categories'][c]['naive']:.3f}" for c in cats
    )
    lines += [
        f"| naive | | | | | {naive_cells} |",
        "",
        f"**Chosen by the rule: δ = {chosen}.** A study: the default is not changed by it.",
        "",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="run folders with naive and the default")
    ap.add_argument("--out", type=Path, required=True, help="folder for the report")
    ap.add_argument("--limit", type=int, default=0, help="first N groups of each run (a check)")
    ap.add_argument(
        "--method",
        default=DEFAULT_METHOD,
        help="the runs' name for the default's trials (default: %(default)s)",
    )
    ap.add_argument(
        "--gripper",
        default=DEFAULT_GRIPPER,
        help="the runs' hand (their default's models: GRIPPER_POOL_MODELS; default: %(default)s)",
    )
    args = ap.parse_args(argv)
    gripper = load_gripper(args.gripper)
    models = GRIPPER_POOL_MODELS.get(gripper.name, PROPOSAL_POOL_MODELS)
    rows, counts = [], {}
    for run in args.runs:
        got = rows_of(run, gripper, models, args.limit, args.method)
        counts[run.name] = len(got)
        rows += got
    table = score(rows)
    chosen = choose(table)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "rows.json").write_text(json.dumps(rows, indent=0) + "\n")
    (args.out / "gate.json").write_text(json.dumps({"chosen": chosen, "table": table}, indent=1))
    text = render(table, chosen, argv or sys.argv[1:], counts)
    (args.out / "README.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
