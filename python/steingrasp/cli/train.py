"""``steingrasp train`` and ``steingrasp ebm``: train the energy model, picture its landscape."""

from __future__ import annotations

import argparse
from pathlib import Path

from .datasets import OBJECT_SETS, object_ids


def _cmd_train(args: argparse.Namespace) -> int:
    import json

    from ..data import load_shards, merge_shards
    from ..ebm import save_model
    from ..ebm.checkpoint import check_weights_path
    from ..ebm.train import TrainConfig, train
    from ..grippers import load_gripper

    check_weights_path(args.out)  # before minutes of training, not after them
    # A folder may hold validation or test objects too (data/ycb_pool does): only the frozen
    # split's training objects train unless --objects names others.
    keep = set(object_ids(args.objects or "train"))

    def wanted(shard: dict) -> bool:
        return shard["meta"]["group"]["object"] in keep

    loaded = [s for folder in args.data for s in load_shards(folder)]
    shards = merge_shards([s for s in loaded if wanted(s)])
    folders = ", ".join(map(str, args.data))
    chosen = args.objects or "the frozen split's training objects"
    if not shards:
        raise ValueError(f"no shard of the objects ({chosen}) in {folders}")
    gripper = load_gripper(args.gripper)
    cfg = TrainConfig(
        variant=args.variant,
        epochs=args.epochs,
        batch=args.batch,
        lr=args.lr,
        weight_decay=args.weight_decay,
        seed=args.seed,
    )
    if not args.quiet:
        print(
            f"{len(shards)} groups ({chosen}) from {folders}; "
            f"variant {cfg.variant}, {cfg.epochs} epochs"
        )
    result = train(shards, gripper, cfg, progress=not args.quiet)
    config = {
        "gripper": gripper.name,
        "data": [str(d) for d in args.data],
        "objects": chosen,
        **result.summary,
    }
    path = save_model(
        args.out, result.ebm.model, result.ebm.gripper_points.numpy(), result.ebm.widths, config
    )
    history = Path(args.out).with_suffix(".history.json")
    history.write_text(json.dumps(result.history, indent=1) + "\n")
    final = result.summary["final"]
    print(
        f"wrote {path} ({result.summary['train_time_s']:.0f} s); validation AUROC "
        f"{final.get('val_auroc', float('nan')):.3f}, ranking accuracy "
        f"{final.get('val_ranking_accuracy', float('nan')):.3f}"
    )
    return 0


def _cmd_retarget(args: argparse.Namespace) -> int:
    from ..ebm.retarget import retarget_model
    from ..grippers import load_gripper

    path = retarget_model(args.model, load_gripper(args.gripper), args.output)
    print(f"wrote {path} ({args.model}'s weights, {args.gripper}'s point sets)")
    return 0


def _cmd_landscape(args: argparse.Namespace) -> int:
    from ..ebm import DEFAULT_MODEL, load_model
    from ..ebm.landscape import render_landscape
    from ..io import load_cloud

    ebm = load_model(args.model or DEFAULT_MODEL)
    cloud = load_cloud(args.cloud)
    path = render_landscape(ebm, cloud, args.output, resolution=args.resolution)
    print(f"wrote {path}")
    return 0


def add_train_parser(sub) -> None:
    """The ``train`` command."""
    from ..ebm.pairs import VARIANTS

    tr = sub.add_parser("train", help="train the energy-based model on a dataset")
    tr.add_argument(
        "--data",
        type=Path,
        nargs="+",
        default=[Path("data/ycb_train")],
        help="dataset folders (several: the shards of one group are merged)",
    )
    tr.add_argument(
        "--objects",
        default=None,
        help=f"train only on these objects' shards: {OBJECT_SETS} or object ids "
        "(default: train, the frozen split's training objects)",
    )
    tr.add_argument(
        "-o",
        "--output",
        "--out",
        dest="out",
        type=Path,
        default=Path("out/model.safetensors"),
        help="weights to write, .safetensors (default: out/model.safetensors)",
    )
    tr.add_argument(
        "--variant",
        choices=VARIANTS,
        default="group",
        help="training pairs (steingrasp.ebm.pairs; default: group)",
    )
    tr.add_argument("--epochs", type=int, default=25)
    tr.add_argument("--batch", type=int, default=64)
    tr.add_argument("--lr", type=float, default=1e-3)
    tr.add_argument("--weight-decay", type=float, default=1e-5)
    tr.add_argument("--seed", type=int, default=0)
    tr.add_argument(
        "--gripper",
        default="franka_panda",
        help="the hand whose point sets the model carries (each shard's grasps are seen with "
        "the points of the hand they were planned for) (default: franka_panda)",
    )
    tr.add_argument("-q", "--quiet", action="store_true")
    tr.set_defaults(func=_cmd_train)


def add_ebm_parser(sub) -> None:
    """The ``ebm`` commands."""
    ebm = sub.add_parser("ebm", help="energy-based model tools")
    esub = ebm.add_subparsers(dest="ebm_command", required=True)
    ls = esub.add_parser("landscape", help="PNG of the energy over top-down grasp positions")
    ls.add_argument("cloud", help="object cloud file")
    ls.add_argument("-o", "--output", default="out/landscape.png")
    ls.add_argument("--model", default=None, help="bundled model name or .safetensors")
    ls.add_argument("--resolution", type=int, default=41)
    ls.set_defaults(func=_cmd_landscape)
    rt = esub.add_parser(
        "retarget", help="a copy of a model that scores another gripper's grasps (its points)"
    )
    rt.add_argument("model", help="bundled model name or .safetensors")
    rt.add_argument("--gripper", required=True, help="gripper name or gripper.json")
    rt.add_argument("-o", "--output", required=True, help="the copy, .safetensors")
    rt.set_defaults(func=_cmd_retarget)
