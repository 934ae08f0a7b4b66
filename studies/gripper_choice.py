"""The rule of ``reports/gripper_choice/RULE.md``: candidates' top-1 success over two validation
runs pooled (each group once), their paired differences from the baseline candidate, per run
and against the naive grasp, 95 % bootstrap intervals over objects.

Every method must have finished the same groups within a run (``complete_rates``); the pooled
groups are keyed by run and group, the objects by object id (an object in both runs counts once
in the bootstrap). Usage (from the repository root)::

    python studies/gripper_choice.py reports/gripper_choice/runs_v reports/gripper_choice/runs_h \\
        --baseline as-icp+proposals+ebm:household_props_hard_v3_s1 \\
        --json reports/gripper_choice/choice.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from steingrasp.experiment.split_report import cluster_bootstrap, complete_rates, load_run

NAIVE = "naive"


def pooled_rates(runs: list[str]) -> tuple[dict, dict, dict]:
    """``({method: {(run, group): rate}}, {(run, group): object}, {run: methods})`` over the
    methods every run has."""
    rates: dict = {}
    objects: dict = {}
    per_run: dict = {}
    for run in runs:
        shards, _ = load_run(run)
        if not shards:
            raise SystemExit(f"{run}: no task shards")
        r, obj, _ = complete_rates(shards)
        per_run[run] = sorted(r)
        for method, groups in r.items():
            for g, x in groups.items():
                rates.setdefault(method, {})[(run, g)] = x
                objects[(run, g)] = obj[g]
    common = set.intersection(*(set(m) for m in per_run.values()))
    return {m: v for m, v in rates.items() if m in common}, objects, per_run


def difference(a: dict, b: dict, objects: dict) -> dict:
    """Mean of a − b over their common groups and its interval over objects."""
    common = sorted(set(a) & set(b))
    diff = {g: a[g] - b[g] for g in common}
    return {
        "mean": float(np.mean(list(diff.values()))),
        "ci": cluster_bootstrap(diff, {g: objects[g] for g in common}),
    }


def summary(rates: dict, objects: dict, runs: list[str], baseline: str) -> dict:
    """Per candidate: pooled mean and interval, per-run means, paired difference from the
    baseline and from naive (pooled and per run)."""
    out = {}
    for method, r in sorted(rates.items()):
        row = {
            "groups": len(r),
            "mean": float(np.mean(list(r.values()))),
            "ci": cluster_bootstrap(r, objects),
            "per_run": {
                run: float(np.mean([x for (rn, _), x in r.items() if rn == run])) for run in runs
            },
        }
        for name, other in (("baseline", baseline), ("naive", NAIVE)):
            if method != other and other in rates:
                row[f"minus_{name}"] = difference(r, rates[other], objects)
                row[f"minus_{name}_per_run"] = {
                    run: difference(
                        {g: x for g, x in r.items() if g[0] == run},
                        {g: x for g, x in rates[other].items() if g[0] == run},
                        objects,
                    )
                    for run in runs
                }
        out[method] = row
    return out


def _fmt(d: dict) -> str:
    return f"{d['mean']:+.3f} ({d['ci'][0]:+.3f}..{d['ci'][1]:+.3f})"


def table(result: dict, runs: list[str]) -> str:
    """A markdown table of :func:`summary`."""
    names = [Path(r).name for r in runs]
    head = "| method | groups | pooled | " + " | ".join(names) + " | − baseline | − naive |"
    lines = [head, "|---|---:|---:|" + "---:|" * len(runs) + "---:|---:|"]
    for method, row in result.items():
        per = " | ".join(f"{row['per_run'][r]:.3f}" for r in runs)
        base = _fmt(row["minus_baseline"]) if "minus_baseline" in row else ""
        naive = _fmt(row["minus_naive"]) if "minus_naive" in row else ""
        lines.append(
            f"| `{method}` | {row['groups']} | {row['mean']:.3f} | {per} | {base} | {naive} |"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+", help="experiment run folders, pooled")
    ap.add_argument("--baseline", required=True, help="the method the others are compared to")
    ap.add_argument("--json", type=Path, default=None, help="write the results here")
    args = ap.parse_args(argv)
    rates, objects, per_run = pooled_rates(args.runs)
    if args.baseline not in rates:
        raise SystemExit(f"{args.baseline!r} is not in every run ({per_run})")
    result = summary(rates, objects, args.runs, args.baseline)
    print(table(result, args.runs))
    if args.json:
        args.json.write_text(json.dumps({"runs": args.runs, "methods": result}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
