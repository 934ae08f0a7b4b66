"""AS-ICP's ranking time on a few bundled views, to compare two builds in one sitting.

Usage: ``python benches/rank_views.py [--runs N] [VIEW ...]`` (a view is
``OBJECT/views/NAME``; by default the four slowest to rank). For each view: ``--runs`` plans
(seeds 0..N-1) with ``method="as-icp"`` and no viewpoint after one warm-up, and the medians of
the ranking time and the whole plan. To compare builds, run it alternately with each build on
``PYTHONPATH`` (see ``benches/results/rank_ab.txt``).
"""

from __future__ import annotations

import argparse
import statistics

import steingrasp
from steingrasp.assets import asset_dir
from steingrasp.io import load_cloud

SLOWEST = (
    "006_mustard_bottle/views/yaw270_h0.10",
    "006_mustard_bottle/views/yaw090_h0.10",
    "005_tomato_soup_can/views/yaw000_h0.10",
    "025_mug/views/yaw000_h0.10",
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("views", nargs="*", default=list(SLOWEST))
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    for view in args.views:
        pts = load_cloud(asset_dir() / "objects" / view / "cloud.ply")
        steingrasp.plan(pts, method="as-icp")  # warm-up
        plans = [steingrasp.plan(pts, method="as-icp", seed=s) for s in range(args.runs)]
        ranking = statistics.median(g.timing_s["ranking_s"] for g in plans)
        total = statistics.median(g.timing_s["total_s"] for g in plans)
        print(f"{view} {len(pts)} ranking {ranking:.3f} total {total:.3f}")


if __name__ == "__main__":
    main()
