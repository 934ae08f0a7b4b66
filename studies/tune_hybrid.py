"""Tuning the learned planners on training objects only (the unseen objects stay the test).

Usage::

    python studies/tune_hybrid.py --method hybrid --groups 48 --seeds 2 --workers 2 \
        --config '{}' --config '{"collision_weight": 5}' [--out runs/tune] [--json PATH]

Each ``--config`` is a JSON object of extra keyword arguments of :func:`steingrasp.plan`. Every
config runs through the experiment's machinery (one resumable shard per method and group) on the
same groups: every k-th group of the training objects from ``--offset`` on, so that ``--groups``
of them are used.
Prints, per config, the top grasp's success rate (mean group success), the share of top grasps the
planner found collision-free, and the outcome counts.
"""

from __future__ import annotations

import argparse
import collections
import hashlib
import json
from pathlib import Path

import numpy as np
from steingrasp.cli.datasets import object_meshes
from steingrasp.data import groups_for
from steingrasp.experiment.run import load_task_shard, run_experiment, tasks_for


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--method", default="hybrid")
    parser.add_argument("--config", action="append", default=None, help="JSON planner kwargs")
    parser.add_argument("--groups", type=int, default=48)
    parser.add_argument("--offset", type=int, default=0, help="start the stride at this group")
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path("runs/tune"))
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    groups = groups_for(object_meshes("train"))
    groups = groups[args.offset :: max(1, len(groups) // args.groups)][: args.groups]
    rows = []
    for text in args.config or ["{}"]:
        extra = json.loads(text)
        params = {"iterations": 100, "particles": 32, **extra}
        tag = hashlib.sha1(json.dumps(params, sort_keys=True).encode()).hexdigest()[:10]
        out = args.out / f"{args.method.replace(':', '_')}_{tag}"
        tasks = tasks_for([args.method], groups, {})
        result = run_experiment(tasks, out, args.seeds, params, args.workers, progress=False)
        if result["failed"]:
            raise SystemExit(f"failed tasks: {result['failed']}")
        shards = [load_task_shard(out / "shards" / f"{t.name}.json") for t in tasks]
        recs = [r for s in shards for r in s["records"][: args.seeds]]
        rates = [np.mean([r["success"] for r in s["records"][: args.seeds]]) for s in shards]
        row = {
            "config": extra,
            "mean": float(np.mean(rates)),
            "top_collision_free": float(np.mean([r["collision_free"] for r in recs])),
            "reasons": dict(collections.Counter(r["reason"] for r in recs)),
            "groups": len(shards),
            "seeds": args.seeds,
            "offset": args.offset,
        }
        rows.append(row)
        print(
            f"{json.dumps(extra):50s} mean {row['mean']:.3f}  top free "
            f"{row['top_collision_free']:.2f}  {row['reasons']}",
            flush=True,
        )
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"method": args.method, "rows": rows}, indent=1) + "\n")


if __name__ == "__main__":
    main()
