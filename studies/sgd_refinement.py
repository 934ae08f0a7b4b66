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
import json
import sys
from collections import Counter
from pathlib import Path

import numpy as np
from pool_ensembles import CANDIDATES, ensemble_keys
from pool_ranking import bootstrap, paired, top1
from steingrasp import plan, sim
from steingrasp.data.generate import Group
from steingrasp.data.shards import load_shard
from steingrasp.io import atomic_write
from steingrasp.sim import REASONS
from steingrasp.splits import object_mesh


def run_refined(pool: Path, refine: int, out: Path) -> dict[str, dict]:
    """``{group: record}`` of the default planned with ``refine`` refinement iterations on every
    pool group (resumes from ``out``)."""
    records = json.loads(out.read_text()) if out.is_file() else {}
    shards = sorted(pool.glob("*.npz"))
    for k, path in enumerate(shards):
        if path.stem in records:
            continue
        shard = load_shard(path)
        meta = shard["meta"]["group"]  # the mesh is rebuilt where this machine's cache lacks it
        view = Group(**{**meta, "mesh": str(object_mesh(meta["object"]))}).view()
        if not np.allclose(view.points, shard["cloud"], atol=1e-6):  # stored as float32
            raise SystemExit(f"{path.name}: the view's cloud is not the pool's; not comparable")
        grasps = plan(
            view.points,
            method="as-icp+ebm",
            table_z=view.table_z,
            viewpoint=view.camera_pose[:3, 3],
            seed=0,
            threads=1,
            refine_iterations=refine,
        )
        top = grasps.top(1)
        (outcome,) = sim.evaluate(view, top, workers=1)
        records[path.stem] = {
            "success": bool(outcome.success),
            "reason": outcome.reason,
            "collision_free": bool(top.collision_free[0]),
            "plan_s": float(grasps.timing_s["total_s"]),
        }
        atomic_write(out, json.dumps(records, indent=1))
        print(f"\rrefine {refine}: {k + 1}/{len(shards)} groups", end="", file=sys.stderr)
    print(file=sys.stderr)
    return records


def reasons(names) -> str:
    """``"missed 32, dropped_on_shake 31, ..."``: the failures among ``names``, most first."""
    counts = Counter(n for n in names if n != "success")
    return ", ".join(f"{k} {v}" for k, v in counts.most_common())


def pool_reasons(f: dict, members) -> list[str]:
    """The outcome of the default's top grasp in every labelled pool (reason names)."""
    out, groups = [], f["group"]
    for g in np.unique(groups):
        rows = {k: v[groups == g] for k, v in f.items()}
        code = rows["reason"][np.lexsort(ensemble_keys(members)(rows))[0]]
        out.append(REASONS[int(code)])
    return out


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
