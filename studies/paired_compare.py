"""Paired differences of group success between experiment methods, on the trials they share.

Usage::

    python studies/paired_compare.py reports/experiment BASE OTHER [OTHER ...]

For every group that BASE and OTHER both ran, the success rates are taken over the seeds both
ran, and the difference OTHER − BASE is averaged over groups (all, training, unseen objects),
with a 95 % bootstrap interval over groups (``steingrasp.experiment.report.bootstrap_ci``).
Methods are named as in the report (``hybrid+fallback:ycb_round2``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from steingrasp.experiment.report import bootstrap_ci
from steingrasp.experiment.run import load_task_shard


def outcomes(run_dir: Path) -> dict:
    """method -> group -> (split, {seed: success})."""
    out: dict = {}
    for path in sorted((run_dir / "shards").glob("*.json")):
        s = load_task_shard(path)
        seeds = {r["seed"]: bool(r["success"]) for r in s["records"]}
        out.setdefault(s["method"], {})[s["group_name"]] = (s["split"], seeds)
    return out


def paired(base: dict, other: dict, split: str) -> list[float]:
    """Per-group differences other − base over the shared seeds of the groups of ``split``
    (``"all"``, ``"train"`` or ``"unseen"``)."""
    diffs = []
    for group, (sp, mine) in base.items():
        if group not in other or (split != "all" and sp != split):
            continue
        theirs = other[group][1]
        seeds = sorted(set(mine) & set(theirs))
        if seeds:
            diffs.append(np.mean([theirs[k] for k in seeds]) - np.mean([mine[k] for k in seeds]))
    return diffs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("base")
    parser.add_argument("others", nargs="+")
    args = parser.parse_args()
    data = outcomes(args.run_dir)
    for name in [args.base, *args.others]:
        if name not in data:
            raise SystemExit(f"no shards of {name!r}; methods: {', '.join(sorted(data))}")
    for name in args.others:
        for split in ("all", "train", "unseen"):
            d = paired(data[args.base], data[name], split)
            lo, hi = bootstrap_ci(d)
            gain = f"{100 * np.mean(d):+.1f} points (95 % {100 * lo:+.1f}..{100 * hi:+.1f})"
            print(f"{name} − {args.base} [{split}]: {len(d)} groups, {gain}")


if __name__ == "__main__":
    main()
