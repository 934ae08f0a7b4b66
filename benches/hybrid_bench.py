"""Timing of the hybrid planner against AS-ICP, same run, with the paper's breakdown.

Usage: ``python benches/hybrid_bench.py [--runs N] [--methods a,b,...] [--json PATH]``. On every
bundled view (with its viewpoint), ``--runs`` plans of each method after one warm-up; prints the
medians over views of the per-view median: overall time, the worst view, and for the learned
methods the SVGD-with-ICP time, the energy and gradient time, the fallback time (``+fallback``),
the re-ranking time (``hybrid+rerank``, ``hybrid+rerank3``) and the EBM loading time. All methods
are timed in the same run. The EBM loading is measured in a fresh process (the first plan of a
session pays it; later plans reuse the cached model).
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
from steingrasp.methods.models import get_model
ebm, load_s = get_model()
print(time.perf_counter() - t0)
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument(
        "--methods",
        default="as-icp,hybrid,hybrid+fallback,hybrid+rerank,hybrid+rerank3,hybrid+cost",
    )
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    folders = sorted(p.parent for p in (asset_dir() / "objects").glob("*/views/*/view.json"))
    rows = {m.strip(): [] for m in args.methods.split(",") if m.strip()}
    names = ("svgd_s", "energy_s", "features_s", "ranking_s", "fallback_s", "rerank_s")
    stages = {m: {k: [] for k in names} for m in rows}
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
            for k in stages[method]:
                if k in parts[0]:
                    stages[method][k].append(statistics.median(p[k] for p in parts))
    loads = [
        float(subprocess.run([sys.executable, "-c", LOAD_SNIPPET], capture_output=True,
                             text=True, check=True).stdout.split()[-1])
        for _ in range(args.runs)
    ]  # fmt: skip
    out = {
        "views": len(folders),
        "runs": args.runs,
        "total_s": {m: statistics.median(v) for m, v in rows.items()},
        "worst_view_s": {m: max(v) for m, v in rows.items()},
        "stages_s": {
            m: {k: statistics.median(v) for k, v in st.items() if v} for m, st in stages.items()
        },
        "ebm_load_fresh_process_s": statistics.median(loads),
    }
    print(json.dumps(out, indent=1))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
