"""Paired differences of group success between methods of two experiment run folders.

A run that measures a new default beside the naive grasp (``reports/test_v4``) leaves the
methods it did not rerun in the run before it (``reports/test_v3``): the same groups, the same
seeds, the same protocol and pinned stack (each run's ``environment.json`` says so; this script
refuses runs whose recorded protocol or simulator differ). For each pair ``RUN_A:METHOD_A
RUN_B:METHOD_B`` it prints the mean over the groups both finished of success(A) − success(B),
with a 95 % bootstrap interval over objects (``split_report.cluster_bootstrap``).

    python studies/paired_runs.py reports/test_v4:as-icp+proposals+ebm reports/test_v3:as-icp \\
        [--key probability] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from steingrasp.experiment.split_report import cluster_bootstrap, complete_rates, load_run

#: What must agree between two runs for their verdicts to be compared.
SAME = ("protocol", "mujoco", "mujoco-core", "coacd", "trimesh", "numpy")


def run_rates(spec: str, key: str) -> tuple[dict, dict, dict]:
    """``(rates {group: x}, objects {group: object}, versions)`` of ``RUN:METHOD`` (the run is
    what comes before the first colon: a method may name a model, ``METHOD:MODEL``)."""
    run, _, method = spec.partition(":")
    shards, runs = load_run(run)
    if not shards:
        raise SystemExit(f"{run}: no task shards")
    rates, obj, _ = complete_rates([s for s in shards if s["method"] == method], key=key)
    if method not in rates:
        raise SystemExit(f"{run}: no finished group of {method!r} (with {key!r})")
    return rates[method], obj, (runs[0]["versions"] if runs else {})


def paired(a_spec: str, b_spec: str, key: str) -> dict:
    """The difference A − B over the groups both finished."""
    a, obj_a, va = run_rates(a_spec, key)
    b, obj_b, vb = run_rates(b_spec, key)
    differ = [k for k in SAME if va.get(k) != vb.get(k)]
    if differ:
        raise SystemExit(f"{a_spec} and {b_spec} ran under other {', '.join(differ)}")
    common = sorted(set(a) & set(b))
    diff = {g: a[g] - b[g] for g in common}
    obj = {g: obj_a.get(g, obj_b.get(g)) for g in common}
    return {
        "a": a_spec,
        "b": b_spec,
        "key": key,
        "groups": len(common),
        "objects": len(set(obj.values())),
        "mean_a": float(np.mean([a[g] for g in common])),
        "mean_b": float(np.mean([b[g] for g in common])),
        "difference": float(np.mean(list(diff.values()))),
        "ci": cluster_bootstrap(diff, obj),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("pairs", nargs="+", help="RUN:METHOD RUN:METHOD, repeated")
    ap.add_argument("--key", default="success", help="success, or probability (scored runs)")
    ap.add_argument("--json", type=Path, default=None, help="write the results here")
    args = ap.parse_args(argv)
    if len(args.pairs) % 2:
        ap.error("give the runs in pairs: A B [A B ...]")
    out = [paired(a, b, args.key) for a, b in zip(args.pairs[::2], args.pairs[1::2], strict=True)]
    for r in out:
        lo, hi = r["ci"]
        print(
            f"{r['a']} - {r['b']} ({r['key']}, {r['groups']} groups, {r['objects']} objects): "
            f"{r['mean_a']:.3f} - {r['mean_b']:.3f} = {r['difference']:+.3f} ({lo:+.3f}..{hi:+.3f})"
        )
    if args.json:
        args.json.write_text(json.dumps({"argv": sys.argv[1:], "pairs": out}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
