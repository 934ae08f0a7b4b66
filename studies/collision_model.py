"""The default planned with the evaluator's collision model, online on the validation groups.

Issue 14's lever 5: the planner's hand (``franka_panda``, one convex hull per body) is up to a
few millimetres fatter than the finger geoms MuJoCo collides, so the strict check rejects
grasps that hold, and the SVGD's collision penalty pushes particles away from them.
``franka_panda_geoms`` describes the same hand with one part per MuJoCo collision geom
(``tests/test_collision_model.py`` holds the two to each other). Both the SVGD and the final
check change, so the pools cannot score it offline: this study plans the default (``as-icp+ebm``,
seed 0) with that gripper on the groups of ``data/frozen_validation``, executes the top grasp,
and compares it with the default's top grasp read from the labelled pool.

Usage (from ``studies/``)::

    python collision_model.py --pool ../data/frozen_validation \\
        --features ../reports/validation_v2/features.npz --out ../reports/validation_v2/geoms
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from online import pool_reasons, reasons, run_online
from pool_ensembles import CANDIDATES, ensemble_keys
from pool_ranking import bootstrap, paired, top1

GRIPPER = "franka_panda_geoms"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pool", type=Path, required=True, help="folder of labelled pool shards")
    ap.add_argument("--features", type=Path, required=True, help="pool_ranking.py's features")
    ap.add_argument("--out", type=Path, required=True, help="folder for records and report")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    f = dict(np.load(args.features, allow_pickle=False))
    members = next(iter(CANDIDATES.values()))
    base = top1(f, ensemble_keys(members))
    base_free = np.mean(
        list(top1({**f, "label": f["collision_free"]}, ensemble_keys(members)).values())
    )
    rec = run_online(args.pool, args.out / f"{GRIPPER}.json", GRIPPER, gripper=GRIPPER)
    res = {g: r["success"] for g, r in rec.items()}
    rows = []
    for name, r, why, free in (
        ("`franka_panda` (the default)", base, pool_reasons(f, members), base_free),
        (
            f"`{GRIPPER}`",
            res,
            [r["reason"] for r in rec.values()],
            np.mean([r["collision_free"] for r in rec.values()]),
        ),
    ):
        m, lo, hi = bootstrap(r)
        d = paired(r, base)
        rows.append(
            f"| {name} | {len(r)} | {m:.3f} | {lo:.3f}–{hi:.3f} | "
            f"{d[0]:+.3f} ({d[1]:+.3f}..{d[2]:+.3f}) | "
            f"{free:.3f} | {reasons(why)} |"
        )
    d = paired(res, base)
    lines = [
        "# The default with the evaluator's collision model, on the validation groups",
        "",
        f"Made by `python studies/collision_model.py {' '.join(argv or sys.argv[1:])}`: "
        f"`as-icp+ebm` at planner seed 0 with `gripper={GRIPPER}` (SVGD and strict check), the "
        "top grasp executed; against the default's top grasp (the labelled pool's, the same "
        "plan with `franka_panda`), paired over objects.",
        "",
        "| gripper | groups | top-1 | 95 % CI (objects) | − default (paired) | "
        "top grasp strict-free | failures by reason |",
        "|---|---:|---:|---|---|---:|---|",
        *rows,
        "",
        "## Decision: " + ("adopt it" if d[1] > 0 else "not adopted"),
        "",
        (
            "The paired interval is above zero."
            if d[1] > 0
            else "The paired interval includes zero or lies below it; the default keeps "
            "`franka_panda`."
        ),
    ]
    (args.out / "README.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
