"""``steingrasp experiment``: run (or resume) every method on every group, and its reports."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .. import _core
from ..grippers import DEFAULT_GRIPPER, description_path
from .datasets import OBJECT_SETS, household_members, object_ids, object_meshes


def _bundled_groups():
    """Groups of the bundled views (their folders stand in for the meshes)."""
    from ..assets import asset_dir
    from ..data.generate import Group
    from ..views import View

    out = []
    for obj in sorted((asset_dir() / "objects").iterdir()):
        for i, folder in enumerate(sorted(obj.glob("views/*/"))):
            v = View.load(folder)
            out.append(Group(obj.name, str(folder), v.yaw_deg, v.camera_height, i))
    return out


#: The methods of the committed experiment: both rounds of the data loop, every variant.
EXPERIMENT_METHODS = (
    "naive",
    "as-icp",
    "ebm:ycb_group",
    "hybrid-metrics:ycb_group",
    "hybrid:ycb_group",
    "hybrid+cost:ycb_group",
    "hybrid:ycb_round2",
    "hybrid+cost:ycb_round2",
    "hybrid+fallback:ycb_round2",
    "hybrid+cost+fallback:ycb_round2",
    "hybrid+rerank:ycb_round2",
    "hybrid+rerank3:ycb_round2",
)


#: ``--quick``: a run small enough for CI (two bundled groups, two seeds, short plans).
QUICK = {"groups": 2, "seeds": 2, "iterations": 30, "particles": 8}


def _cmd_experiment_run(args: argparse.Namespace) -> int:
    import numpy as np

    from ..data import groups_for
    from ..experiment import build_report, run_experiment, tasks_for
    from ..objects.splits import evaluation_groups
    from ..objects.splits import split_of as frozen_split_of

    split_of = frozen_split_of()
    if args.quick or args.objects == "bundled":
        groups = _bundled_groups()
    elif args.views == "paper":
        groups = groups_for(object_meshes(args.objects))
    else:
        # Objects in a seeded order, so that a partial run covers both sources of a split.
        ids = object_ids(args.objects)
        ids = [ids[i] for i in np.random.default_rng(0).permutation(len(ids))]
        if household_members(ids):
            from ..objects.household.extra import household_part_of
            from ..objects.household.groups import household_evaluation_groups

            groups = household_evaluation_groups(ids)
            split_of = household_part_of()
        else:
            groups = evaluation_groups(ids)
    seeds, params = args.seeds, {"iterations": args.iterations, "particles": args.particles}
    if args.quick:
        groups = groups[:: max(1, len(groups) // QUICK["groups"])][: QUICK["groups"]]
        seeds = QUICK["seeds"]
        params = {"iterations": QUICK["iterations"], "particles": QUICK["particles"]}
    if args.gripper and args.gripper != DEFAULT_GRIPPER:
        # Only another hand is recorded, so runs of the default hand keep their parameters.
        description_path(args.gripper)  # an unknown gripper stops here, before any task
        params["gripper"] = args.gripper
    if args.limit:
        groups = groups[: args.limit]
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    tasks = tasks_for(methods, groups, split_of)
    from ..experiment.run import check_run_environment, record_invocation

    # Before anything is written: a run made under another simulator is not extended.
    check_run_environment(args.out)
    record_invocation(args.out, sys.argv[1:])
    if not args.quiet:
        print(f"{len(tasks)} tasks ({len(methods)} methods x {len(groups)} groups, {seeds} seeds)")
    result = run_experiment(
        tasks, args.out, seeds, params, args.workers, not args.quiet, executor=args.executor
    )
    for name, err in result["failed"].items():
        print(f"steingrasp: task {name} failed: {err}", file=sys.stderr)
    from ..experiment.split_report import build_split_report, is_split_run

    if is_split_run(args.out):
        summary = build_split_report(args.out, title=f"Experiment on {args.objects}")
        if not args.quiet:
            print(
                f"done {len(result['done'])}, already there {len(result['skipped'])} in "
                f"{result['elapsed_s']:.0f} s; wrote {Path(args.out) / 'README.md'}"
            )
            for m, s in summary["methods"].items():
                print(f"  {m:15s} mean {s['mean']:.3f} over {summary['groups']} groups")
        return 1 if result["failed"] else 0
    report = build_report(args.out)
    if not args.quiet:
        print(
            f"done {len(result['done'])}, already there {len(result['skipped'])} in "
            f"{result['elapsed_s']:.0f} s; wrote {Path(args.out) / 'report.md'}"
        )
        for m, s in report["methods"].items():
            print(f"  {m:15s} mean {s['mean']:.3f} over {s['groups']} groups")
    return 1 if result["failed"] else 0


def _cmd_experiment_report(args: argparse.Namespace) -> int:
    from ..experiment import build_report
    from ..experiment.split_report import build_split_report, is_split_run

    if is_split_run(args.run):
        methods = args.methods.split(",") if args.methods else None
        build_split_report(args.run, args.output, args.title, args.seeds, methods)
        print(f"wrote {Path(args.output or args.run) / 'README.md'}")
        return 0
    build_report(args.run, args.output)
    print(f"wrote {Path(args.output or args.run) / 'report.md'}")
    return 0


def _cmd_experiment_score(args: argparse.Namespace) -> int:
    from ..experiment.probability import score_run

    result = score_run(
        args.run, args.trials, args.seed, workers=args.workers, progress=not args.quiet
    )
    if not args.quiet:
        print(
            f"scored {len(result['done'])}, already scored {len(result['skipped'])}, failed "
            f"{len(result['failed'])} in {result['elapsed_s']:.0f} s; rebuild the report with "
            f"'steingrasp experiment report {args.run}'"
        )
    for name, err in result["failed"].items():
        print(f"steingrasp: shard {name} failed: {err}", file=sys.stderr)
    return 1 if result["failed"] else 0


def add_experiment_parser(sub) -> None:
    """The ``experiment`` commands."""
    ex = sub.add_parser("experiment", help="every method on every group; the paper's tables")
    xsub = ex.add_subparsers(dest="experiment_command", required=True)
    xr = xsub.add_parser("run", help="run (or resume) an experiment and write its report")
    xr.add_argument(
        "--methods",
        default=",".join(EXPERIMENT_METHODS),
        help="comma-separated; METHOD:MODEL runs a learned method with another model",
    )
    xr.add_argument(
        "--objects", default="validation", help=f"bundled, {OBJECT_SETS}, or object ids"
    )
    xr.add_argument(
        "--views",
        choices=("eval", "paper"),
        default="eval",
        help="eval: the frozen split's evaluation views (the paper's camera protocol with depth "
        "noise and missing pixels; steingrasp.objects.splits); paper: the 8 noise-free views",
    )
    xr.add_argument("--seeds", type=int, default=10)
    core = _core.default_params()  # the one source of the planner's defaults
    xr.add_argument("--iterations", type=int, default=core["iterations"])
    xr.add_argument("--particles", type=int, default=core["particles"])
    xr.add_argument(
        "--gripper",
        default=DEFAULT_GRIPPER,
        help="gripper name or gripper.json: the hand that plans and executes every method's "
        "grasps, the naive grasp's too",
    )
    xr.add_argument("--workers", type=int, default=1, help="parallel tasks (local executor)")
    xr.add_argument("--executor", choices=("local", "ray"), default="local")
    xr.add_argument("--limit", type=int, default=0, help="only the first N groups (0: all)")
    xr.add_argument("--quick", action="store_true", help="a small run for CI")
    xr.add_argument(
        "-o",
        "--output",
        "--out",
        dest="out",
        type=Path,
        default=Path("runs/experiment"),
        help="run folder (resumable; default: runs/experiment)",
    )
    xr.add_argument("-q", "--quiet", action="store_true")
    xr.set_defaults(func=_cmd_experiment_run)
    xs = xsub.add_parser(
        "score",
        help="add each recorded top grasp's success probability over perturbed worlds",
    )
    xs.add_argument("run", type=Path, help="run folder (resumes: scored shards are skipped)")
    xs.add_argument("--trials", type=int, default=5, help="perturbed worlds per grasp")
    xs.add_argument("--seed", type=int, default=0, help="seed of the worlds")
    xs.add_argument("--workers", type=int, default=1, help="parallel shards")
    xs.add_argument("-q", "--quiet", action="store_true")
    xs.set_defaults(func=_cmd_experiment_score)
    xp = xsub.add_parser("report", help="rebuild the report of a run folder")
    xp.add_argument("run", type=Path)
    xp.add_argument("-o", "--output", type=Path, default=None)
    xp.add_argument("--title", default="Test split report", help="title of a split run's report")
    xp.add_argument(
        "--seeds",
        type=int,
        default=None,
        help="a split run's report over the first N seeds of every group (default: all the run "
        "asked for; a run being extended reports its complete seeds this way)",
    )
    xp.add_argument("--methods", default=None, help="a split run's report of these methods only")
    xp.set_defaults(func=_cmd_experiment_report)
