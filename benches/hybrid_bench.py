"""Timing of the hybrid planner against AS-ICP, same run, with the paper's breakdown.

Usage: ``python benches/hybrid_bench.py [--runs N] [--json PATH]``. On every bundled view (with
its viewpoint), ``--runs`` plans of each method after one warm-up; prints the medians over views
of the per-view median: overall time, and for the hybrid the SVGD-with-ICP time, the energy and
gradient time and the EBM loading time. The EBM loading is measured in a fresh process (the
first plan of a session pays it; later plans reuse the cached model).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

import steingrasp
from steingrasp.assets import asset_dir
from steingrasp.views import View

LOAD_SNIPPET = """
import time
t0 = time.perf_counter()
from steingrasp.hybrid import get_model
ebm, load_s = get_model("ycb_group")
print(time.perf_counter() - t0)
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    folders = sorted(p.parent for p in (asset_dir() / "objects").glob("*/views/*/view.json"))
    rows = {"as-icp": [], "hybrid": []}
    stages = {"svgd_s": [], "energy_s": [], "features_s": [], "ranking_s": []}
    for f in folders:
        v = View.load(f)
        kw = dict(table_z=v.table_z, viewpoint=v.camera_pose[:3, 3])
        for method in rows:
            steingrasp.plan(v.points, method=method, **kw)  # warm-up (caches, model)
            times, parts = [], []
            for seed in range(args.runs):
                g = steingrasp.plan(v.points, method=method, seed=seed, **kw)
                times.append(g.timing_s["total_s"])
                parts.append(g.timing_s)
            rows[method].append(statistics.median(times))
            if method == "hybrid":
                for k in stages:
                    stages[k].append(statistics.median(p[k] for p in parts))
    loads = [
        float(subprocess.run([sys.executable, "-c", LOAD_SNIPPET], capture_output=True,
                             text=True, check=True).stdout.split()[-1])
        for _ in range(args.runs)
    ]  # fmt: skip
    out = {
        "views": len(folders),
        "runs": args.runs,
        "as_icp_total_s": statistics.median(rows["as-icp"]),
        "hybrid_total_s": statistics.median(rows["hybrid"]),
        "hybrid_worst_view_s": max(rows["hybrid"]),
        "hybrid_stages_s": {k: statistics.median(v) for k, v in stages.items()},
        "ebm_load_fresh_process_s": statistics.median(loads),
    }
    print(json.dumps(out, indent=1))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
