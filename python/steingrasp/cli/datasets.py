"""``steingrasp data``: generate labelled grasp datasets and summarise them."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .. import _core

#: Names ``--objects`` accepts besides object ids (see :func:`object_ids`).
OBJECT_SETS = (
    "train, validation, test, all (the frozen split), ycb-train, ycb-unseen, ycb, "
    "household-train, household-validation, household-test (the household split), "
    "household-validation-extra, household-validation-extra2 (objects 50-99 and 100-149 of "
    "each validation category), "
    "household-excluded (training objects of a held-out household category); "
    "household-PART:K the first K of each category; -NAME leaves out"
)


def object_ids(spec: str) -> list[str]:
    """Object ids of a comma-separated list of ids and set names, in the order given, each
    object once: ``train``, ``validation``, ``test`` and ``all`` name the frozen split
    (``assets/splits/frozen.json``); ``ycb-train``, ``ycb-unseen`` (also ``unseen``) and ``ycb``
    the YCB split it started from (``assets/splits/ycb.json``); ``household-train``,
    ``household-validation`` and ``household-test`` the household split
    (``assets/splits/household.json``, whole categories held out), and ``household-excluded``
    the frozen split's training objects of a category the household split holds out (a YCB
    mug, its ``frozen_train_excluded``). A token ``-NAME`` (a set or an id) removes those
    objects from what the tokens before it named: ``train,-household-excluded``;
    ``household-<part>:K`` names the first K objects of each category of a part;
    ``household-validation-extra`` and ``household-validation-extra2`` the supplements of more
    validation objects (``steingrasp.objects.household.extra``)."""
    from ..objects.splits import load_frozen_split
    from ..objects.ycb import load_split

    ycb, frozen = load_split(), load_frozen_split()
    named = {k: frozen[k] for k in ("train", "validation", "test")}
    named["all"] = frozen["train"] + frozen["validation"] + frozen["test"]
    named["ycb-train"] = ycb["train"]
    named["ycb-unseen"] = named["unseen"] = ycb["unseen"]
    named["ycb"] = sorted(ycb["train"] + ycb["unseen"])
    tokens = [tok.strip() for tok in spec.split(",") if tok.strip()]
    if any(tok.lstrip("-").startswith("household-") for tok in tokens):
        from ..objects.household.extra import EXTRA_PARTS, extra_validation_objects
        from ..objects.household.split import PARTS, household_objects, load_household_split

        named.update({f"household-{part}": household_objects(part) for part in PARTS})
        for extra in EXTRA_PARTS:
            named[f"household-{extra}"] = extra_validation_objects(part=extra)
        named["household-excluded"] = sorted(load_household_split()["frozen_train_excluded"])
        for tok in tokens:
            part, _, k = tok.lstrip("-").removeprefix("household-").partition(":")
            if tok.lstrip("-").startswith("household-") and k:
                if part not in (*PARTS, *EXTRA_PARTS) or not k.isdigit() or int(k) < 1:
                    raise ValueError(
                        f"{tok!r}: household-PART:K, PART one of {(*PARTS, *EXTRA_PARTS)}, K >= 1"
                    )
                named[tok.lstrip("-")] = (
                    extra_validation_objects(int(k), part=part)
                    if part in EXTRA_PARTS
                    else household_objects(part, per_category=int(k))
                )
    ids: dict[str, None] = {}
    for tok in tokens:
        if tok.startswith("-"):
            for i in named.get(tok[1:], [tok[1:]]):
                ids.pop(i, None)
        else:
            ids.update(dict.fromkeys(named.get(tok, [tok])))
    return list(ids)


def object_meshes(spec: str) -> dict[str, Path]:
    """``{id: mesh}`` of :func:`object_ids` (YCB ids and procedural ``pb_NNN``)."""
    from ..objects.splits import object_mesh

    return {i: object_mesh(i) for i in object_ids(spec)}


def household_members(ids: list[str]) -> bool:
    """True if every id is an object of the household split, False if none is; ValueError for
    a mix (the two splits draw their views differently)."""
    from ..objects.household.extra import household_records

    if not any(i.startswith(("hh_", "rs_")) for i in ids):
        return False
    members = household_records()
    inside = [i in members for i in ids]
    if all(inside):
        return True
    strays = [i for i, ok in zip(ids, inside, strict=True) if not ok and i[:3] in ("hh_", "rs_")]
    if strays:
        raise ValueError(
            f"{strays[0]} is not an object of the household split (assets/splits/household.json) "
            "or of its validation supplements (household-validation-extra, -extra2)"
        )
    raise ValueError(
        "mix of household-split objects and others: run them as separate commands (their "
        "views are drawn differently)"
    )


def _cmd_data_generate(args: argparse.Namespace) -> int:
    from ..data import generate, groups_for
    from ..objects.household.groups import household_evaluation_groups, household_training_groups
    from ..objects.splits import training_groups

    ids = object_ids(args.objects) if args.views != "paper" else []
    household = household_members(ids)
    if args.views == "paper":
        groups = groups_for(object_meshes(args.objects))
    elif args.views == "eval":
        make = household_evaluation_groups if household else None
        groups = _eval_groups_view_major(ids, make)
    else:
        if household:  # a partial run of the long job covers every category
            from ..objects.household.split import round_robin

            ids = round_robin(ids)
        make = household_training_groups if household else training_groups
        groups = make(ids, args.views_per_object, args.view_seed)
    if args.limit:
        groups = groups[: args.limit]
    params = {"particles": args.particles, "iterations": args.iterations, "method": args.method}
    if args.gripper:  # planned for it, and sim.evaluate labels with the hand the grasps name
        params["gripper"] = args.gripper
    if args.model:
        params["model"] = args.model
    if not args.quiet:
        print(
            f"{len(groups)} groups -> {args.out} ({args.method}; {args.executor}, "
            f"{args.workers} workers)"
        )
    result = generate(
        groups,
        args.out,
        params,
        seed=args.seed,
        workers=args.workers,
        executor=args.executor,
        progress=not args.quiet,
    )
    if not args.quiet:
        print(
            f"done {len(result['done'])}, already there {len(result['skipped'])}, "
            f"failed {len(result['failed'])} in {result['elapsed_s']:.0f} s"
        )
    for name, err in result["failed"].items():
        print(f"steingrasp: group {name} failed: {err}", file=sys.stderr)
    return 1 if result["failed"] else 0


def _eval_groups_view_major(ids: list[str], make=None) -> list:
    """The evaluation groups of ``ids`` (``make``: ``splits.evaluation_groups`` by default, or
    the household split's), the objects in the experiment's seeded order and the views major,
    so that a partial run labels one view of every object before a second."""
    import numpy as np

    from ..objects.splits import evaluation_groups

    ids = [ids[i] for i in np.random.default_rng(0).permutation(len(ids))]
    rank = {name: k for k, name in enumerate(ids)}
    return sorted((make or evaluation_groups)(ids), key=lambda g: (g.index, rank[g.object]))


def _cmd_data_summary(args: argparse.Namespace) -> int:
    import json

    from ..data.shards import load_shards, summarise_shards

    print(json.dumps(summarise_shards(load_shards(args.folder)), indent=1))
    return 0


def _cmd_data_relabel(args: argparse.Namespace) -> int:
    import json

    from ..data import label_flips, relabel
    from ..io import atomic_write

    result = relabel(
        args.source, args.out, workers=args.workers, limit=args.limit, progress=not args.quiet
    )
    flips = label_flips(args.out)
    atomic_write(args.out / "flips.json", json.dumps(flips, indent=1))
    if not args.quiet:
        print(
            f"done {len(result['done'])}, already there {len(result['skipped'])}, "
            f"failed {len(result['failed'])} in {result['elapsed_s']:.0f} s"
        )
        print(
            f"{flips['shards']} shards, {flips['grasps']} grasps: {flips['flipped']} labels "
            f"flipped ({flips['lost']} positives lost, {flips['gained']} gained; positives "
            f"{flips['positives_before']} -> {flips['positives_after']}); {args.out / 'flips.json'}"
        )
    for name, err in result["failed"].items():
        print(f"steingrasp: shard {name} failed: {err}", file=sys.stderr)
    return 1 if result["failed"] else 0


def add_data_parser(sub) -> None:
    """The ``data`` commands."""
    data = sub.add_parser("data", help="grasp datasets")
    dsub = data.add_subparsers(dest="data_command", required=True)
    gen = dsub.add_parser("generate", help="planned candidates per group, labelled in MuJoCo")
    gen.add_argument(
        "--objects", default="train", help=f"{OBJECT_SETS}, or comma-separated object ids"
    )
    gen.add_argument(
        "--views",
        choices=("random", "eval", "paper"),
        default="random",
        help="random: views drawn per group (camera distance, height, yaw, depth noise, missing "
        "pixels; steingrasp.objects.splits); eval: the frozen split's evaluation views "
        "(labelled pools of validation objects, for choosing orders offline); paper: the "
        "paper's 8 noise-free views (default: random)",
    )
    gen.add_argument("--views-per-object", type=int, default=1, help="random views per object")
    gen.add_argument("--view-seed", type=int, default=0, help="seed of the random views")
    gen.add_argument(
        "-o",
        "--output",
        "--out",
        dest="out",
        type=Path,
        default=Path("data/frozen_train"),
        help="dataset folder (default: data/frozen_train)",
    )
    gen.add_argument("--workers", type=int, default=1, help="parallel groups (local executor)")
    gen.add_argument("--executor", choices=("local", "ray"), default="local")
    core = _core.default_params()  # the one source of the planner's defaults
    gen.add_argument(
        "--particles", type=int, default=core["particles"], help="particles per preshape"
    )
    gen.add_argument("--iterations", type=int, default=core["iterations"])
    gen.add_argument(
        "--method",
        default="as-icp",
        help="planner whose grasps are labelled: as-icp (round 1) or hybrid (the 'new data' round)",
    )
    gen.add_argument("--model", default=None, help="EBM of a learned --method")
    gen.add_argument("--gripper", help="gripper name or gripper.json (default: franka_panda)")
    gen.add_argument("--seed", type=int, default=0)
    gen.add_argument("--limit", type=int, default=0, help="only the first N groups (0: all)")
    gen.add_argument("-q", "--quiet", action="store_true")
    gen.set_defaults(func=_cmd_data_generate)
    rel = dsub.add_parser(
        "relabel", help="every grasp of a dataset lift-and-shaken again under the current evaluator"
    )
    rel.add_argument("source", type=Path, help="dataset folder whose grasps are relabelled")
    rel.add_argument(
        "-o",
        "--output",
        "--out",
        dest="out",
        type=Path,
        required=True,
        help="new dataset folder (resumes: finished shards are kept)",
    )
    rel.add_argument("--workers", type=int, default=1, help="parallel shards")
    rel.add_argument("--limit", type=int, default=0, help="at most N shards now (0: all)")
    rel.add_argument("-q", "--quiet", action="store_true")
    rel.set_defaults(func=_cmd_data_relabel)
    summ = dsub.add_parser("summary", help="counts of a dataset folder (groups, grasps, reasons)")
    summ.add_argument("folder", type=Path, help="dataset folder of shards")
    summ.set_defaults(func=_cmd_data_summary)
