"""The paper's "SVGD followed by SGD" for the default, online on the labelled validation groups.

AS-ICP's SVGD can be followed by ``refine_iterations`` of plain gradient descent per particle
(no kernel, no repulsion; ``PlanParams::refine_iterations`` in the core). The refinement moves
every candidate, so the labelled pools cannot score it offline: this study plans the default
(``as-icp+ebm``, planner seed 0) with each refinement length on the groups of
``data/frozen_validation``, executes the top grasp in the evaluator, and compares it, group by
group, with the default's top grasp without refinement, read from the labelled pool (the same
seed-0 plan: ``reports/validation_v2`` checked that offline equals online). Records are written
after every group, so a run resumes.

Usage (from ``studies/``)::

    python sgd_refinement.py --pool ../data/frozen_validation --refine 30 \\
        --features ../reports/validation_v2/features.npz --out ../reports/validation_v2/refine
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from online import pool_reasons, reasons, run_online
from pool_ensembles import CANDIDATES, ensemble_keys
from pool_ranking import bootstrap, paired, top1


def run_refined(pool: Path, refine: int, out: Path) -> dict[str, dict]:
    """``{group: record}`` of the default planned with ``refine`` refinement iterations on every
    pool group (resumes from ``out``)."""
    return run_online(pool, out, f"refine {refine}", refine_iterations=refine)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pool", type=Path, required=True, help="folder of labelled pool shards")
    ap.add_argument("--refine", default="30,100", help="comma-separated refinement lengths")
    ap.add_argument("--features", type=Path, required=True, help="pool_ranking.py's features")
    ap.add_argument("--out", type=Path, required=True, help="folder for records and report")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    f = dict(np.load(args.features, allow_pickle=False))
    name, members = next(iter(CANDIDATES.items()))
    base = top1(f, ensemble_keys(members))
    m, lo, hi = bootstrap(base)
    lines = [
        "# The default with SGD after SVGD, on the validation groups",
        "",
        f"Made by `python studies/sgd_refinement.py {' '.join(argv or sys.argv[1:])}`: "
        "`as-icp+ebm` at planner seed 0 with `refine_iterations` of plain gradient descent after "
        "AS-ICP's 100 SVGD iterations, the top grasp executed; against the default without "
        "refinement (the labelled pool's top grasp, the same plan), paired over objects.",
        "",
        "| refinement iterations | groups | top-1 | 95 % CI (objects) | − default (paired) | "
        "failures by reason |",
        "|---:|---:|---:|---|---|---|",
        f"| 0 (the default) | {len(base)} | {m:.3f} | {lo:.3f}–{hi:.3f} | – | "
        f"{reasons(pool_reasons(f, members))} |",
    ]
    gains = []
    for refine in [int(r) for r in args.refine.split(",") if r]:
        rec = run_refined(args.pool, refine, args.out / f"refine_{refine}.json")
        res = {g: r["success"] for g, r in rec.items()}
        m, lo, hi = bootstrap(res)
        d = paired(res, base)
        gains.append(d[1] > 0)
        lines.append(
            f"| {refine} | {len(res)} | {m:.3f} | {lo:.3f}–{hi:.3f} | "
            f"{d[0]:+.3f} ({d[1]:+.3f}..{d[2]:+.3f}) | "
            f"{reasons([r['reason'] for r in rec.values()])} |"
        )
    lines += [
        "",
        "## Decision: "
        + ("a refinement gains; adopt it on these numbers" if any(gains) else "not adopted"),
        "",
        "Without the kernel, each particle descends into its own minimum of the matching cost, "
        "so the pads settle tighter on the observed surface; the table shows more top grasps "
        "that penetrate the object at the grasp pose and fewer that hold. (That the pool also "
        "loses diversity is a guess, not measured here.) `refine_iterations` stays in the core "
        "(default 0) for users who want the paper's "
        "AS-ICP; the default does not use it. Plan times are not reported: the study ran beside "
        "a two-worker experiment on a two-core machine.",
    ]
    (args.out / "README.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
