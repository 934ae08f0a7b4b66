"""Why the strict check refuses the naive grasp: per household category of a run, its naive
trials by outcome and by what the core's strict check (fully open, the view's camera the
viewpoint) says of the naive pose: free, within the table margin (``table_clearance`` 3 mm),
into the unseen space behind the visible surface, or both. A diagnosis, not a choice.

Usage (from the repository root)::

    python studies/naive_refusals.py reports/gripper_choice_v2/runs --gripper robotiq_2f85 \\
        --categories flashlight,wrench,box
"""

from __future__ import annotations

import argparse
import collections
import sys
from pathlib import Path

import numpy as np
from steingrasp.baselines import top_down
from steingrasp.data.generate import Group
from steingrasp.experiment.split_report import load_run
from steingrasp.grippers import DEFAULT_GRIPPER, load_gripper

sys.path.insert(0, str(Path(__file__).parent))
from naive_gate import strict_row  # noqa: E402

#: The core's default table margin (``PlanParams::table_clearance``), metres.
TABLE_MARGIN = 0.003


def naive_check(shard: dict, gripper) -> tuple[str, float]:
    """``(verdict, table clearance in metres)`` of the strict check of a naive shard's pose."""
    view = Group(**shard["group"]).view()
    naive = top_down(view.points, view.table_z, gripper=gripper.name)
    r = strict_row(view, naive.poses[0], float(naive.widths[0]), gripper)
    table = float(np.asarray(r["table_clearance"])[0])
    if bool(np.asarray(r["collision_free"])[0]):
        return "free", table
    parts = ["table margin"] if table <= TABLE_MARGIN else []
    parts += ["unseen space"] if float(np.asarray(r["occluded_depth"])[0]) > 0 else []
    return " + ".join(parts) or "observed points", table


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("--gripper", default=DEFAULT_GRIPPER)
    ap.add_argument("--categories", required=True, help="comma-separated household categories")
    args = ap.parse_args(argv)
    gripper = load_gripper(args.gripper)
    cats = args.categories.split(",")
    counts: dict = collections.defaultdict(collections.Counter)
    clearance: dict = collections.defaultdict(list)
    shards, _ = load_run(args.run)
    for s in shards:
        cat = next((c for c in cats if s["object"].startswith(f"hh_{c}_")), None)
        if s["method"] != "naive" or cat is None:
            continue
        verdict, table = naive_check(s, gripper)
        held = "held" if s["records"][0]["success"] else "failed"
        counts[cat][f"{held}, {verdict}"] += 1
        clearance[cat].append(table)
    for cat in cats:
        med = np.median(clearance[cat]) * 1000 if clearance[cat] else float("nan")
        print(f"{cat}: {dict(sorted(counts[cat].items()))}; median table clearance {med:.1f} mm")
    return 0


if __name__ == "__main__":
    sys.exit(main())
