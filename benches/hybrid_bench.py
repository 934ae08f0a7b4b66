"""Timing of the learned methods against AS-ICP, same run, with the paper's breakdown, and the
speed targets of issue 15.

Usage: ``python benches/hybrid_bench.py [--runs N] [--methods a,b,...] [--json PATH]``. On every
bundled view (with its viewpoint), ``--runs`` plans of each method after one warm-up; prints the
medians over views of the per-view median: overall time, the worst view, and for the learned
methods the SVGD time (with the energy when the loop runs in the core), the energy and gradient
time (``hybrid+cost``), the fallback time (``+fallback``), the re-ranking time and the model
loading time, measured in a fresh process (the first plan of a session pays it). Then
``--runs`` fresh ``steingrasp plan`` processes of the default and of ``as-icp`` on the demo
view, alternately: wall time and peak resident memory of each process (``os.wait4``). All
methods are timed in the same run; the verdicts compare medians of the same run.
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
from steingrasp.planning import DEFAULT_METHOD
from steingrasp.views import View

LOAD_SNIPPET = """
import time
t0 = time.perf_counter()
from steingrasp.methods.models import get_core_model
ebm, load_s = get_core_model()
print(time.perf_counter() - t0)
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument(
        "--methods",
        default="as-icp,as-icp+proposals+ebm,as-icp+ebm,hybrid,hybrid+fallback,hybrid+rerank,"
        "hybrid+rerank3,hybrid+cost",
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
        float(
            subprocess.run(
                [sys.executable, "-c", LOAD_SNIPPET], capture_output=True, text=True, check=True
            ).stdout.split()[-1]
        )
        for _ in range(args.runs)
    ]
    fresh = fresh_processes(args.runs)
    total = {m: statistics.median(v) for m, v in rows.items()}
    out = {
        "views": len(folders),
        "runs": args.runs,
        "total_s": total,
        "worst_view_s": {m: max(v) for m, v in rows.items()},
        "stages_s": {
            m: {k: statistics.median(v) for k, v in st.items() if v} for m, st in stages.items()
        },
        "model_load_fresh_process_s": statistics.median(loads),
        "fresh_plan": fresh,
        "targets": targets(total, fresh),
    }
    print(json.dumps(out, indent=1))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=1))


def fresh_processes(runs: int) -> dict:
    """Median wall seconds and peak resident MiB of fresh ``steingrasp plan`` processes on the
    demo view, the default method and ``as-icp`` alternately, as GNU time (``/usr/bin/time``)
    reports them for each process (a forked child's own ``ru_maxrss`` would count the parent's
    pages from before the exec)."""
    import shutil
    import tempfile

    gnu_time = shutil.which("time", path="/usr/bin:/bin")
    if gnu_time is None:
        raise RuntimeError("GNU time (/usr/bin/time) is needed: apt-get install time")
    view = asset_dir() / "objects" / "006_mustard_bottle" / "views" / "yaw000_h0.70"
    exe = Path(sys.executable).with_name("steingrasp")
    methods = {"default": [], "as-icp": ["--method", "as-icp"]}
    out: dict = {name: {"wall_s": [], "peak_mib": []} for name in methods}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(runs):
            for name, extra in methods.items():
                report = Path(tmp) / "time.txt"
                cmd = [
                    gnu_time,
                    "-f",
                    "%e %M",
                    "-o",
                    str(report),
                    str(exe),
                    "plan",
                    str(view / "cloud.ply"),
                    "-o",
                    f"{tmp}/g.json",
                    "-q",
                    *extra,
                ]
                subprocess.run(cmd, check=True)
                wall, kib = report.read_text().split()[-2:]
                out[name]["wall_s"].append(float(wall))
                out[name]["peak_mib"].append(float(kib) / 1024)
    return {n: {k: statistics.median(v) for k, v in d.items()} for n, d in out.items()}


def targets(total: dict, fresh: dict) -> dict:
    """Issue 15's speed targets as measured ratios and verdicts (medians of this run)."""
    out = {}

    def check(name, ratio, limit):
        out[name] = {"ratio": ratio, "limit": limit, "met": bool(ratio <= limit)}
        print(f"{name}: {ratio:.2f} (target <= {limit}) {'met' if ratio <= limit else 'MISSED'}")

    if "as-icp" in total and DEFAULT_METHOD in total:
        check("default / as-icp, plan time", total[DEFAULT_METHOD] / total["as-icp"], 1.0)
    if "as-icp" in total and "hybrid" in total:
        check("hybrid / as-icp, plan time", total["hybrid"] / total["as-icp"], 0.6)
    d, a = fresh["default"], fresh["as-icp"]
    check("fresh plan default / as-icp, wall", d["wall_s"] / a["wall_s"], 1.5)
    check("fresh plan default / as-icp, peak memory", d["peak_mib"] / a["peak_mib"], 2.0)
    return out


if __name__ == "__main__":
    main()
