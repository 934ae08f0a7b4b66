"""Plans AS-ICP on every bundled view (with its camera as viewpoint) and prints, per view, how
many grasps are collision-free and hold cloud points between the pads.

Geometry only: whether the grasps hold in a simulator is the evaluator's job. Run from the
repository root: ``python studies/view_summary.py``.
"""

from __future__ import annotations

import argparse

import steingrasp
from steingrasp.assets import asset_dir
from steingrasp.views import View


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    folders = sorted(p.parent for p in (asset_dir() / "objects").glob("*/views/*/view.json"))
    with_grasp = 0
    print(f"{'object':22s} {'view':14s} {'points':>6s} {'holding':>7s} {'best width':>10s} score")
    for folder in folders:
        view = View.load(folder)
        grasps = steingrasp.plan(
            view.points, table_z=view.table_z, viewpoint=view.camera_pose[:3, 3], seed=args.seed
        )
        holding = int((grasps.scores > 0).sum())
        with_grasp += holding > 0
        print(
            f"{folder.parents[1].name:22s} {folder.name:14s} {len(view.points):6d} {holding:7d} "
            f"{grasps.widths[0] * 1000:8.1f} mm {grasps.scores[0]:.3f}"
        )
    print(f"views with at least one holding, collision-free grasp: {with_grasp} / {len(folders)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
