"""Benchmarks of AS-ICP: end-to-end plan times and the Rust core's SVGD step against numpy.

Run::

    python benches/plan_bench.py [--runs 7] [--json out.json]

It measures, in one run:

1. the wall time of ``steingrasp.plan(cloud, method="as-icp")`` at its defaults (32 particles
   per preshape x 7 preshapes, 100 iterations) on every bundled cloud
   (``assets/objects/*/views/*/cloud.ply``): median, min and max over ``--runs`` runs after one
   warm-up, and the median of each entry of ``grasps.timing_s``;
2. one SVGD step of ``_core.SteinIcp`` (one preshape group of J particles) and of the vectorised
   numpy reference in ``benches/reference_step.py`` at J = 64, 128, 256 on the mustard bottle,
   timed alternately, medians of ``--step-reps`` repetitions, and their ratio;

then prints markdown tables for the README and the target verdicts. Nothing is hard-coded: every
number printed is measured in this run.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

# The reference is single-threaded numpy: keep BLAS from spawning (and spinning) threads.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
import scipy  # noqa: E402
import steingrasp  # noqa: E402
from steingrasp import _core  # noqa: E402
from steingrasp.assets import asset_dir  # noqa: E402
from steingrasp.grippers import load_gripper  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from reference_step import ReferenceStein, SdfLattice, sanity_check  # noqa: E402

#: Targets of the verdicts.
PLAN_TARGET_S = 0.5
RATIO_TARGET = 20.0
#: Cloud and preshape of the step benchmark.
STEP_OBJECT = "006_mustard_bottle"
STEP_VIEW = "yaw000_h0.10"
STEP_PRESHAPE = 3


def log(msg: str) -> None:
    """Prints one progress line at once."""
    print(msg, flush=True)


def machine_info() -> dict:
    """CPU count and model, library versions and the load average.

    Returns
    -------
    dict
    """
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu_count": os.cpu_count(),
        "cpu_model": model,
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "steingrasp": steingrasp.__version__,
    }


def load_average() -> list[float] | None:
    """The 1, 5 and 15 minute load averages (None where the OS has none)."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def bundled_clouds(view_pattern: str) -> list[tuple[str, str, Path]]:
    """The bundled partial clouds whose view folder matches ``view_pattern``.

    Parameters
    ----------
    view_pattern : str
        Glob over the view folder names, e.g. ``"*"`` or ``"yaw000_h0.10"``.

    Returns
    -------
    list of (object, view, path)
    """
    root = asset_dir() / "objects"
    paths = sorted(root.glob(f"*/views/{view_pattern}/cloud.ply"))
    return [(p.parents[2].name, p.parent.name, p) for p in paths]


def bench_plan(points: np.ndarray, runs: int) -> dict:
    """Times ``steingrasp.plan(points, method="as-icp")`` after one warm-up.

    Parameters
    ----------
    points : (n, 3) float
        The cloud, world frame.
    runs : int
        Timed runs.

    Returns
    -------
    dict
        ``times_s`` (runs,), their ``median_s``, ``min_s``, ``max_s``, the median of every
        ``timing_s`` entry, and the grasp counts of the last run.
    """
    grasps = steingrasp.plan(points, method="as-icp")
    times: list[float] = []
    breakdown: dict[str, list[float]] = {}
    for _ in range(runs):
        t0 = time.perf_counter()
        grasps = steingrasp.plan(points, method="as-icp")
        times.append(time.perf_counter() - t0)
        for key, value in grasps.timing_s.items():
            breakdown.setdefault(key, []).append(float(value))
    return {
        "times_s": times,
        "median_s": statistics.median(times),
        "min_s": min(times),
        "max_s": max(times),
        "timing_s_median": {k: statistics.median(v) for k, v in breakdown.items()},
        "grasps": len(grasps),
        "collision_free": int(np.count_nonzero(grasps.collision_free)),
    }


def bench_steps(
    points: np.ndarray,
    gripper,
    particles: list[int],
    reps: int,
    preshape: int,
    kdtree_workers: int,
    seed: int = 0,
) -> list[dict]:
    """Times one SVGD step of the Rust core and of the numpy reference for each J.

    Both start from the same particles (the core's initial draw); after two warm-up steps each,
    steps are timed in alternating blocks of back-to-back steps (core block, reference block,
    ...), each after one untimed step, so that a change of machine load hits both alike.

    Parameters
    ----------
    points : (n, 3) float
        The cloud, world frame.
    gripper : steingrasp._core.Gripper
        The gripper model.
    particles : list of int
        The values of J.
    reps : int
        Timed steps of each.
    preshape : int
        The preshape of the group.
    kdtree_workers : int
        Threads of the reference's kd-tree queries.
    seed : int
        Seed of both.

    Returns
    -------
    list of dict
        Per J: ``core_s`` and ``reference_s`` (reps,), their medians and the ratio.
    """
    table_z = float(points[:, 2].min())
    sdf = SdfLattice.sample(gripper, preshape)
    out = []
    for j in particles:
        core = _core.SteinIcp(
            points, gripper, [preshape], table_z, None, {"particles": j, "seed": seed}
        )
        ref = ReferenceStein(
            points,
            gripper,
            preshape,
            j,
            seed,
            table_z=table_z,
            states=np.asarray(core.states),
            sdf=sdf,
            kdtree_workers=kdtree_workers,
        )
        row = _step_row(j, *_time_alternating(core, ref, reps))
        out.append(row)
        log(
            f"step J={j:4d}: Rust core {row['core_median_s'] * 1e3:8.3f} ms, numpy reference "
            f"{row['reference_median_s'] * 1e3:8.3f} ms, ratio {row['ratio']:6.1f}x "
            f"(medians of {reps})"
        )
    return out


def _time_alternating(core, ref, reps: int) -> tuple[list[float], list[float]]:
    """``(core_s, reference_s)``: at least ``reps`` timed steps of each, after two warm-up steps
    each, in alternating blocks (see :func:`bench_steps`)."""
    for _ in range(2):
        core.step()
        ref.step()
    core_s: list[float] = []
    ref_s: list[float] = []
    # Blocks of back-to-back steps, alternating core and reference blocks: a planner runs
    # its steps back to back (rayon's workers stay awake), and alternating the blocks
    # still spreads any change of machine load over both.
    # Each block starts with one untimed step, so both are timed in their steady state
    # (rayon's workers park while numpy runs; a planner keeps them busy).
    block = max(1, reps // 4)
    while len(core_s) < reps:
        core.step()
        for _ in range(block):
            t0 = time.perf_counter()
            core.step()
            core_s.append(time.perf_counter() - t0)
        ref.step()
        for _ in range(block):
            t0 = time.perf_counter()
            ref.step()
            ref_s.append(time.perf_counter() - t0)
    return core_s, ref_s


def _step_row(j: int, core_s: list[float], ref_s: list[float]) -> dict:
    """One J's row of :func:`bench_steps`: the step times, their medians and the ratio."""
    row = {
        "particles": j,
        "core_s": core_s,
        "reference_s": ref_s,
        "core_median_s": statistics.median(core_s),
        "reference_median_s": statistics.median(ref_s),
    }
    row["ratio"] = row["reference_median_s"] / row["core_median_s"]
    return row


def markdown_tables(result: dict) -> str:
    """The README tables of a result.

    Parameters
    ----------
    result : dict
        As built by :func:`main`.

    Returns
    -------
    str
    """
    m = result["machine"]
    lines = [
        f"Machine: {m['cpu_count']} logical CPUs ({m['cpu_model']}), {m['platform']}, "
        f"Python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}, "
        f"steingrasp {m['steingrasp']}; load average before/after "
        f"{result['load_before']} / {result['load_after']}.",
        "",
        f'AS-ICP end to end (`steingrasp.plan(cloud, method="as-icp")`, 32 particles × 7 '
        f"preshapes, 100 iterations; {result['runs']} runs after one warm-up):",
        "",
        "| Object | View | Points | Median (s) | Min (s) | Max (s) | SVGD (s) | Ranking (s) "
        "| Prepare (s) |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in result["plans"]:
        b = r["timing_s_median"]
        lines.append(
            f"| {r['object']} | {r['view']} | {r['points']} | {r['median_s']:.3f} "
            f"| {r['min_s']:.3f} | {r['max_s']:.3f} | {b.get('svgd_s', float('nan')):.3f} "
            f"| {b.get('ranking_s', float('nan')):.3f} | {b.get('prepare_s', float('nan')):.4f} |"
        )
    s = result["steps"]
    lines += [
        "",
        f"One SVGD step, one preshape group of J particles ({STEP_OBJECT} {STEP_VIEW}, "
        f"{s['points']} points, preshape {s['preshape']}; medians of {s['reps']}; numpy "
        f"reference with cKDTree workers={s['kdtree_workers']}):",
        "",
        "| J | Rust core (ms) | numpy reference (ms) | Ratio |",
        "|---:|---:|---:|---:|",
    ]
    for r in s["rows"]:
        lines.append(
            f"| {r['particles']} | {r['core_median_s'] * 1e3:.3f} "
            f"| {r['reference_median_s'] * 1e3:.3f} | {r['ratio']:.1f}× |"
        )
    return "\n".join(lines)


def verdicts(result: dict) -> list[str]:
    """The target verdicts: the worst cloud's median plan time and the smallest step ratio.

    Parameters
    ----------
    result : dict
        As built by :func:`main`.

    Returns
    -------
    list of str
    """
    plans = result["plans"]
    worst = max(plans, key=lambda r: r["median_s"])
    overall = statistics.median(r["median_s"] for r in plans)
    ok = worst["median_s"] <= PLAN_TARGET_S
    rows = result["steps"]["rows"]
    low = min(rows, key=lambda r: r["ratio"])
    ok_ratio = low["ratio"] >= RATIO_TARGET
    per_j = ", ".join(f"J={r['particles']}: {r['ratio']:.1f}×" for r in rows)
    return [
        f"AS-ICP median ≤ {PLAN_TARGET_S} s: {'PASS' if ok else 'FAIL'} "
        f"({worst['median_s']:.3f} s; worst cloud {worst['object']}/{worst['view']}, "
        f"median over {len(plans)} clouds {overall:.3f} s)",
        f"Rust/numpy step ratio ≥ {RATIO_TARGET:.0f}×: {'PASS' if ok_ratio else 'FAIL'} "
        f"({low['ratio']:.1f}×; smallest over J; {per_j})",
    ]


def main(argv: list[str] | None = None) -> int:
    """Runs the benchmarks, prints the tables and verdicts, optionally writes JSON.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (``sys.argv[1:]`` by default).

    Returns
    -------
    int
        The exit status.
    """
    args = _parse_args(argv)
    result: dict = {"machine": machine_info(), "load_before": load_average(), "runs": args.runs}
    m = result["machine"]
    log(
        f"machine: {m['cpu_count']} CPUs ({m['cpu_model']}), numpy {m['numpy']}, "
        f"scipy {m['scipy']}, steingrasp {m['steingrasp']}, load {result['load_before']}"
    )
    gripper = load_gripper()
    clouds = bundled_clouds(args.views)
    if not clouds:
        log(f"no bundled cloud matches --views {args.views!r}")
        return 2
    result["plans"] = _bench_plans(clouds, args.runs)
    step_points = _step_cloud(args.particles)
    result["steps"] = {
        "points": len(step_points),
        "preshape": STEP_PRESHAPE,
        "reps": args.step_reps,
        "kdtree_workers": args.kdtree_workers,
        "rows": bench_steps(
            step_points,
            gripper,
            args.particles,
            args.step_reps,
            STEP_PRESHAPE,
            args.kdtree_workers,
        ),
    }
    result["sanity"] = sanity_check(step_points, gripper, STEP_PRESHAPE, 64)
    result["load_after"] = load_average()
    _report(result, args.json)
    return 0


def _parse_args(argv: list[str] | None) -> argparse.Namespace:
    """The command line, checked (an argparse error unless the repetitions are positive)."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=7, help="timed plans per cloud (>= 5)")
    ap.add_argument("--step-reps", type=int, default=20, help="timed steps per J (>= 5)")
    ap.add_argument(
        "--particles",
        type=int,
        nargs="+",
        default=[64, 128, 256],
        help="values of J of the step benchmark",
    )
    ap.add_argument(
        "--views", default="*", help="glob over the view folders (default: every bundled view)"
    )
    ap.add_argument(
        "--kdtree-workers",
        type=int,
        default=1,
        help="threads of the reference's cKDTree queries (1: single-threaded like numpy)",
    )
    ap.add_argument("--json", type=Path, help="write every measurement to this file")
    args = ap.parse_args(argv)
    if args.runs < 1 or args.step_reps < 1:
        ap.error("--runs and --step-reps must be positive")
    if args.runs < 5 or args.step_reps < 5:
        log("note: fewer than 5 repetitions; medians are noisy")
    return args


def _bench_plans(clouds: list[tuple[str, str, Path]], runs: int) -> list[dict]:
    """:func:`bench_plan` on every cloud, logging each: one row per cloud."""
    log(f"AS-ICP plan on {len(clouds)} clouds, 1 warm-up + {runs} runs each")
    plans = []
    for obj, view, path in clouds:
        points = steingrasp.load_cloud(path)
        r = {"object": obj, "view": view, "points": len(points), **bench_plan(points, runs)}
        plans.append(r)
        b = r["timing_s_median"]
        log(
            f"plan {obj}/{view} ({len(points)} pts): median {r['median_s']:.3f} s "
            f"[{r['min_s']:.3f}, {r['max_s']:.3f}], svgd {b.get('svgd_s', float('nan')):.3f} s, "
            f"ranking {b.get('ranking_s', float('nan')):.3f} s, "
            f"{r['collision_free']}/{r['grasps']} collision-free"
        )
    return plans


def _step_cloud(particles: list[int]) -> np.ndarray:
    """The cloud of the step benchmark (:data:`STEP_OBJECT`, :data:`STEP_VIEW`), logged."""
    step_path = asset_dir() / "objects" / STEP_OBJECT / "views" / STEP_VIEW / "cloud.ply"
    step_points = steingrasp.load_cloud(step_path)
    log(
        f"SVGD step on {STEP_OBJECT}/{STEP_VIEW} ({len(step_points)} pts), preshape "
        f"{STEP_PRESHAPE}, J = {particles}"
    )
    return step_points


def _report(result: dict, json_path: Path | None) -> None:
    """Prints the tables and the verdicts (stored in ``result``); writes ``json_path`` if any."""
    print()
    print(markdown_tables(result))
    print()
    result["verdicts"] = verdicts(result)
    for line in result["verdicts"]:
        print(line)
    if json_path is not None:
        json_path.write_text(json.dumps(result, indent=2) + "\n")
        log(f"wrote {json_path}")


if __name__ == "__main__":
    sys.exit(main())
