"""The ``steingrasp`` command line: ``plan`` grasps on a cloud file, render ``views`` of a mesh.

Errors are one line on stderr and a non-zero exit status; ``--debug`` shows the traceback.
Heavy imports happen inside the commands so that ``--help`` is instant.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

#: Exit codes of every command (also in ``steingrasp --help`` and the README).
EXIT_OK = 0
#: Bad input (a malformed cloud, a missing file, a bad argument value) or a failed run.
EXIT_ERROR = 1
#: A usage error: an unknown option or a missing argument (argparse's own code).
EXIT_USAGE = 2
#: ``plan``: no grasp passed the strict collision check (with ``--strict`` nothing is written).
EXIT_NO_FREE_GRASP = 3
#: Interrupted (Ctrl-C).
EXIT_INTERRUPTED = 130
EXIT_CODES = f"""exit codes:
  {EXIT_OK}    success
  {EXIT_ERROR}    bad input (malformed or missing file, bad value) or a failed run
  {EXIT_USAGE}    usage error (unknown option, missing argument)
  {EXIT_NO_FREE_GRASP}    plan: no grasp passed the strict collision check
  {EXIT_INTERRUPTED}  interrupted"""


def _camera_input(args: argparse.Namespace):
    """``(world cloud (n, 3), viewpoint or None)`` from a cloud file or a depth image, moved
    from the camera frame by ``--camera-pose`` when given (steingrasp.camera_input)."""
    from .camera_input import (
        DEFAULT_DEPTH_SCALE,
        camera_to_world,
        cloud_from_depth,
        load_depth,
        load_mask,
        read_pose,
    )
    from .io import load_cloud

    if (args.cloud is None) == (args.depth is None):
        raise ValueError("give either a cloud file or --depth (a depth image), not both")
    if args.depth is not None:
        if args.intrinsics is None or args.camera_pose is None:
            raise ValueError("--depth needs --intrinsics fx fy cx cy and --camera-pose")
        scale = args.depth_scale or DEFAULT_DEPTH_SCALE.get(Path(args.depth).suffix, 1.0)
        mask = load_mask(args.mask) if args.mask else None
        cloud = cloud_from_depth(load_depth(args.depth), args.intrinsics, scale, mask)
        if len(cloud) == 0:
            raise ValueError(f"{args.depth}: no valid depth inside the mask")
    else:
        cloud = load_cloud(args.cloud)
    if args.camera_pose is None:
        return cloud, None
    spec = args.camera_pose
    if "," in spec and not Path(spec).is_file():
        spec = [float(v) for v in spec.split(",")]
    pose = read_pose(spec)
    return camera_to_world(cloud, pose), pose[:3, 3].tolist()


def _cmd_plan(args: argparse.Namespace) -> int:
    from .planning import DEFAULT_METHOD, METHODS

    args.method = args.method or DEFAULT_METHOD
    if args.method not in METHODS:
        raise ValueError(f"unknown method {args.method!r}; available: {', '.join(METHODS)}")
    clouds = _cloud_files(args.cloud)
    if len(clouds) <= 1:
        args.cloud = clouds[0] if clouds else None
        return _plan_one(args, args.output)
    return _plan_batch(args, clouds)


def _cloud_files(specs) -> list[str]:
    """The cloud files named by ``specs`` (files, and folders' supported cloud files, sorted)."""
    from .io import SUPPORTED_CLOUD_EXTENSIONS

    out = []
    for spec in specs or []:
        p = Path(spec)
        if p.is_dir():
            found = sorted(str(f) for f in p.iterdir() if f.suffix in SUPPORTED_CLOUD_EXTENSIONS)
            if not found:
                raise ValueError(f"{p}: no cloud files ({', '.join(SUPPORTED_CLOUD_EXTENSIONS)})")
            out += found
        else:
            out.append(str(p))
    return out


def _plan_batch(args: argparse.Namespace, clouds: list[str]) -> int:
    """Plans every cloud into ``<output>/<stem>.<ext>``; the models load once (per process)."""
    from tqdm import tqdm

    if args.depth or args.camera_pose or args.render or args.json:
        raise ValueError("several clouds take neither --depth, --camera-pose, --render nor --json")
    out = Path("grasps" if args.output == "grasps.json" else args.output)
    if out.suffix:
        raise ValueError(f"with several clouds, -o names a folder, got {out}")
    out.mkdir(parents=True, exist_ok=True)
    ext = "npy" if args.format in ("graspnet", "poses") else "json"
    quiet, codes = args.quiet, {}
    args.quiet = True
    bar = tqdm(clouds, desc="plan", unit="cloud", disable=quiet)
    for cloud, name in zip(bar, _output_names(clouds), strict=True):
        args.cloud = cloud
        codes[cloud] = _plan_one(args, out / f"{name}.{ext}")
    bar.close()
    failed = [c for c, code in codes.items() if code != EXIT_OK]
    if not quiet:
        names = ", ".join(Path(c).name for c in failed)
        print(f"planned {len(clouds)} clouds into {out}/; {len(failed)} without a "
              f"collision-free grasp" + (f": {names}" if failed else ""))  # fmt: skip
    return EXIT_NO_FREE_GRASP if failed else EXIT_OK


def _output_names(clouds: list[str]) -> list[str]:
    """One output name per cloud: its stem, or ``<folder>__<stem>`` where stems repeat (the
    bundled views are all ``cloud.ply``), numbered if that still repeats."""
    stems = [Path(c).stem for c in clouds]
    names = [
        s if stems.count(s) == 1 else f"{Path(c).parent.name}__{s}"
        for c, s in zip(clouds, stems, strict=True)
    ]
    return [n if names.count(n) == 1 else f"{n}__{i}" for i, n in enumerate(names)]


def _plan_one(args: argparse.Namespace, output) -> int:
    """Plans one cloud (or depth image) into ``output``; prints unless quiet."""
    import numpy as np

    from .grippers import load_description
    from .planning import plan

    cloud, viewpoint = _camera_input(args)
    viewpoint = args.viewpoint if args.viewpoint is not None else viewpoint
    table_z = args.table_z
    view_file = Path(args.cloud).with_name("view.json") if args.cloud else Path("")
    if args.camera_pose is None and view_file.is_file():
        # A cloud written by `steingrasp views` sits beside its scene description.
        scene = _read_scene(view_file)
        if table_z is None:
            table_z = scene["table_z"]
        if viewpoint is None and not args.no_occlusion:
            viewpoint = scene["camera"]
        if not (args.quiet or args.json):
            print(f"using the table height and camera position of {view_file}")
    if args.no_occlusion:
        viewpoint = None
    grasps = plan(
        cloud,
        method=args.method,
        gripper=args.gripper,
        particles=args.particles,
        iterations=args.iterations,
        seed=args.seed,
        table_z=table_z,
        max_points=args.max_points,
        viewpoint=viewpoint,
        threads=args.threads,
        progress=not (args.quiet or args.json),
        **({"model": args.model} if args.method != "as-icp" and args.model else {}),
    )
    grasps.meta["cloud_file"] = str(args.cloud or args.depth)
    free = int(grasps.collision_free.sum())
    if args.strict:
        if free == 0:
            print("steingrasp: no grasp passed the strict collision check; nothing written "
                  "(drop --strict to get the best flagged grasps)", file=sys.stderr)  # fmt: skip
            return EXIT_NO_FREE_GRASP
        grasps = grasps[np.flatnonzero(grasps.collision_free)]
    kept = grasps.top(args.top) if args.top else grasps
    from .formats import save_grasps

    save_grasps(kept, output, args.format, args.frame)
    if args.json:  # the result for scripts, on stdout; nothing else is printed there
        import json

        print(json.dumps({**kept.to_dict(), "output": str(output)}))
    if not (args.quiet or args.json):
        print(
            f"planned {len(grasps)} grasps ({free} collision-free) on "
            f"{grasps.meta['points_used']} points in "
            f"{grasps.timing_s['total_s']:.2f} s; wrote the best {len(kept)} to {output}"
        )
        parts = ", ".join(
            f"{k[:-2]} {v:.2f} s" for k, v in grasps.timing_s.items() if k != "total_s"
        )
        print(f"  timing: {parts}")
        for i in range(min(5, len(kept))):
            t = kept.tcp[i]
            print(
                f"  #{i + 1}: tcp ({t[0]:+.3f}, {t[1]:+.3f}, {t[2]:+.3f}) m  width "
                f"{kept.widths[i] * 1000:.1f} mm  score {kept.scores[i]:.3f}  "
                f"{'collision-free' if kept.collision_free[i] else 'flagged by the strict check'}"
            )
    if args.render:
        from .viz import render_grasps

        table = grasps.meta["table_z"]
        path = render_grasps(
            cloud,
            kept,
            load_description(args.gripper),
            args.render,
            top=min(5, len(kept)),
            table_z=table,
        )
        if not (args.quiet or args.json):
            print(f"wrote {path}")
    if free == 0:
        print(f"warning: no collision-free grasp was found ({args.cloud or args.depth})",
              file=sys.stderr)  # fmt: skip
        return EXIT_NO_FREE_GRASP
    return EXIT_OK


def _read_scene(path: Path) -> dict:
    """Table height and camera position from a ``view.json`` (format steingrasp.view/1)."""
    import json

    try:
        d = json.loads(path.read_text())
        return {
            "table_z": float(d["table"]["z"]),
            "camera": [float(v) for v in [row[3] for row in d["camera_pose"][:3]]],
        }
    except (OSError, ValueError, KeyError, TypeError, IndexError) as e:
        raise ValueError(f"{path}: not a readable view description ({e})") from e


def _cmd_views(args: argparse.Namespace) -> int:
    from .views import Camera, render_views
    from .viz import render_views_sheet

    camera = Camera(
        width=args.width, height=args.height, noise_std=args.noise, distance=args.distance
    )
    views = render_views(args.mesh, table_z=args.table_z, camera=camera, seed=args.seed)
    out = Path(args.output)
    for v in views:
        v.save(out / v.name)
        print(f"{out / v.name}: {len(v.points)} points")
    sheet = render_views_sheet(
        [(v.points, v.name) for v in views], out / "views.png", table_z=args.table_z
    )
    print(f"wrote {sheet}")
    return 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    import json

    from . import sim
    from .grasps import GraspSet

    grasps = GraspSet.load(args.grasps)
    if args.top:
        grasps = grasps.top(args.top)
    outcomes = sim.evaluate(args.scene, grasps, workers=args.workers, progress=not args.quiet)

    from .io import atomic_write

    def mm(x: float) -> str:
        return f"{x * 1000:.1f} mm" if x == x else "–"  # NaN: the trial ended before

    say = (lambda *a: None) if args.quiet or args.json else print
    say(f"{'#':>3s}  {'width':>8s}  {'reason':20s}  {'inside at grasp':>24s}  "
        f"{'finger gap':>10s}  {'lift':>8s}")  # fmt: skip
    for i, o in enumerate(outcomes):
        inside = mm(o.grasp_penetration) + (f" ({o.penetrated})" if o.penetrated else "")
        say(
            f"{i + 1:3d}  {mm(grasps.widths[i]):>8s}  {o.reason:20s}  {inside:>24s}  "
            f"{mm(o.finger_gap):>10s}  {mm(o.lift_height):>8s}"
        )
    wins = sum(o.success for o in outcomes)
    say(f"{wins} of {len(outcomes)} grasps held the object")
    result = {
        "grasps": str(args.grasps),
        "scene": str(args.scene),
        "outcomes": [o.to_dict() for o in outcomes],
    }
    if args.output:
        atomic_write(args.output, json.dumps(result, indent=2) + "\n")
        say(f"wrote {args.output}")
    if args.render:
        from .sim.render import render_trial

        outcome = render_trial(args.scene, grasps.poses[0], float(grasps.widths[0]), args.render)
        say(f"wrote {args.render} (grasp 1: {outcome.reason})")
    if args.json:
        print(json.dumps(result))
    return EXIT_OK


#: Names ``--objects`` accepts besides object ids (see :func:`_object_ids`).
OBJECT_SETS = "train, validation, test, all (the frozen split), ycb-train, ycb-unseen, ycb"


def _object_ids(spec: str) -> list[str]:
    """Object ids of a comma-separated list of ids and set names, in the order given, each
    object once: ``train``, ``validation``, ``test`` and ``all`` name the frozen split
    (``assets/splits/frozen.json``); ``ycb-train``, ``ycb-unseen`` (also ``unseen``) and ``ycb``
    the YCB split it started from (``assets/splits/ycb.json``)."""
    from .objects import load_split
    from .splits import load_frozen_split

    ycb, frozen = load_split(), load_frozen_split()
    named = {k: frozen[k] for k in ("train", "validation", "test")}
    named["all"] = frozen["train"] + frozen["validation"] + frozen["test"]
    named["ycb-train"] = ycb["train"]
    named["ycb-unseen"] = named["unseen"] = ycb["unseen"]
    named["ycb"] = sorted(ycb["train"] + ycb["unseen"])
    ids = [
        i for tok in spec.split(",") if tok.strip() for i in named.get(tok.strip(), [tok.strip()])
    ]
    return list(dict.fromkeys(ids))


def _object_meshes(spec: str) -> dict[str, Path]:
    """``{id: mesh}`` of :func:`_object_ids` (YCB ids and procedural ``pb_NNN``)."""
    from .splits import object_mesh

    return {i: object_mesh(i) for i in _object_ids(spec)}


def _cmd_data_generate(args: argparse.Namespace) -> int:
    from .data import generate, groups_for
    from .splits import training_groups

    if args.views == "paper":
        groups = groups_for(_object_meshes(args.objects))
    elif args.views == "eval":
        groups = _eval_groups_view_major(_object_ids(args.objects))
    else:
        groups = training_groups(_object_ids(args.objects), args.views_per_object, args.view_seed)
    if args.limit:
        groups = groups[: args.limit]
    params = {"particles": args.particles, "iterations": args.iterations, "method": args.method}
    if args.model:
        params["model"] = args.model
    if not args.quiet:
        print(f"{len(groups)} groups -> {args.out} ({args.method}; {args.executor}, "
              f"{args.workers} workers)")  # fmt: skip
    result = generate(
        groups, args.out, params, seed=args.seed, workers=args.workers,
        executor=args.executor, progress=not args.quiet,
    )  # fmt: skip
    if not args.quiet:
        print(
            f"done {len(result['done'])}, already there {len(result['skipped'])}, "
            f"failed {len(result['failed'])} in {result['elapsed_s']:.0f} s"
        )
    for name, err in result["failed"].items():
        print(f"steingrasp: group {name} failed: {err}", file=sys.stderr)
    return 1 if result["failed"] else 0


def _eval_groups_view_major(ids: list[str]) -> list:
    """The frozen split's evaluation groups of ``ids`` (``splits.evaluation_groups``), the
    objects in the experiment's seeded order and the views major, so that a partial run labels
    one view of every object before a second."""
    import numpy as np

    from .splits import evaluation_groups

    ids = [ids[i] for i in np.random.default_rng(0).permutation(len(ids))]
    rank = {name: k for k, name in enumerate(ids)}
    return sorted(evaluation_groups(ids), key=lambda g: (g.index, rank[g.object]))


def _cmd_data_summary(args: argparse.Namespace) -> int:
    import json

    from .data.shards import load_shards, summarise_shards

    print(json.dumps(summarise_shards(load_shards(args.folder)), indent=1))
    return 0


def _cmd_train(args: argparse.Namespace) -> int:
    import json

    from .data import load_shards, merge_shards
    from .ebm import save_model
    from .ebm.checkpoint import check_weights_path
    from .ebm.train import TrainConfig, train
    from .grippers import load_gripper

    check_weights_path(args.out)  # before minutes of training, not after them
    # A folder may hold validation or test objects too (data/ycb_pool does): only the frozen
    # split's training objects train unless --objects names others.
    keep = set(_object_ids(args.objects or "train"))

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
        variant=args.variant, epochs=args.epochs, batch=args.batch, lr=args.lr,
        weight_decay=args.weight_decay, seed=args.seed,
    )  # fmt: skip
    if not args.quiet:
        print(f"{len(shards)} groups ({chosen}) from {folders}; "
              f"variant {cfg.variant}, {cfg.epochs} epochs")  # fmt: skip
    result = train(shards, gripper, cfg, progress=not args.quiet)
    config = {"gripper": gripper.name, "data": [str(d) for d in args.data],
              "objects": chosen, **result.summary}  # fmt: skip
    path = save_model(args.out, result.ebm.model, result.ebm.gripper_points.numpy(),
                      result.ebm.widths, config)  # fmt: skip
    history = Path(args.out).with_suffix(".history.json")
    history.write_text(json.dumps(result.history, indent=1) + "\n")
    final = result.summary["final"]
    print(
        f"wrote {path} ({result.summary['train_time_s']:.0f} s); validation AUROC "
        f"{final.get('val_auroc', float('nan')):.3f}, ranking accuracy "
        f"{final.get('val_ranking_accuracy', float('nan')):.3f}"
    )
    return 0


def _cmd_landscape(args: argparse.Namespace) -> int:
    from .ebm import DEFAULT_MODEL, load_model
    from .ebm.landscape import render_landscape
    from .io import load_cloud

    ebm = load_model(args.model or DEFAULT_MODEL)
    cloud = load_cloud(args.cloud)
    path = render_landscape(ebm, cloud, args.output, resolution=args.resolution)
    print(f"wrote {path}")
    return 0


def _bundled_groups():
    """Groups of the bundled views (their folders stand in for the meshes)."""
    from .assets import asset_dir
    from .data.generate import Group
    from .views import View

    out = []
    for obj in sorted((asset_dir() / "objects").iterdir()):
        for i, folder in enumerate(sorted(obj.glob("views/*/"))):
            v = View.load(folder)
            out.append(Group(obj.name, str(folder), v.yaw_deg, v.camera_height, i))
    return out


#: The methods of the committed experiment: both rounds of the data loop, every variant.
EXPERIMENT_METHODS = (
    "naive", "as-icp", "ebm:ycb_group", "hybrid-metrics:ycb_group", "hybrid:ycb_group",
    "hybrid+cost:ycb_group", "hybrid:ycb_round2", "hybrid+cost:ycb_round2",
    "hybrid+fallback:ycb_round2", "hybrid+cost+fallback:ycb_round2", "hybrid+rerank:ycb_round2",
    "hybrid+rerank3:ycb_round2",
)  # fmt: skip

#: ``--quick``: a run small enough for CI (two bundled groups, two seeds, short plans).
QUICK = {"groups": 2, "seeds": 2, "iterations": 30, "particles": 8}


def _cmd_experiment_run(args: argparse.Namespace) -> int:
    import numpy as np

    from .data import groups_for
    from .experiment import build_report, run_experiment, tasks_for
    from .splits import evaluation_groups
    from .splits import split_of as frozen_split_of

    split_of = frozen_split_of()
    if args.quick or args.objects == "bundled":
        groups = _bundled_groups()
    elif args.views == "paper":
        groups = groups_for(_object_meshes(args.objects))
    else:
        # Objects in a seeded order, so that a partial run covers both sources of a split.
        ids = _object_ids(args.objects)
        ids = [ids[i] for i in np.random.default_rng(0).permutation(len(ids))]
        groups = evaluation_groups(ids)
    seeds, params = args.seeds, {"iterations": args.iterations, "particles": args.particles}
    if args.quick:
        groups = groups[:: max(1, len(groups) // QUICK["groups"])][: QUICK["groups"]]
        seeds = QUICK["seeds"]
        params = {"iterations": QUICK["iterations"], "particles": QUICK["particles"]}
    if args.limit:
        groups = groups[: args.limit]
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    tasks = tasks_for(methods, groups, split_of)
    from .experiment.run import record_invocation

    record_invocation(args.out, sys.argv[1:])
    if not args.quiet:
        print(f"{len(tasks)} tasks ({len(methods)} methods x {len(groups)} groups, {seeds} seeds)")
    result = run_experiment(
        tasks, args.out, seeds, params, args.workers, not args.quiet, executor=args.executor
    )
    for name, err in result["failed"].items():
        print(f"steingrasp: task {name} failed: {err}", file=sys.stderr)
    from .experiment.split_report import build_split_report, is_split_run

    if is_split_run(args.out):
        summary = build_split_report(args.out, title=f"Experiment on {args.objects}")
        if not args.quiet:
            print(f"done {len(result['done'])}, already there {len(result['skipped'])} in "
                  f"{result['elapsed_s']:.0f} s; wrote {Path(args.out) / 'README.md'}")  # fmt: skip
            for m, s in summary["methods"].items():
                print(f"  {m:15s} mean {s['mean']:.3f} over {summary['groups']} groups")
        return 1 if result["failed"] else 0
    report = build_report(args.out)
    if not args.quiet:
        print(f"done {len(result['done'])}, already there {len(result['skipped'])} in "
              f"{result['elapsed_s']:.0f} s; wrote {Path(args.out) / 'report.md'}")  # fmt: skip
        for m, s in report["methods"].items():
            print(f"  {m:15s} mean {s['mean']:.3f} over {s['groups']} groups")
    return 1 if result["failed"] else 0


def _cmd_experiment_report(args: argparse.Namespace) -> int:
    from .experiment import build_report
    from .experiment.split_report import build_split_report, is_split_run

    if is_split_run(args.run):
        methods = args.methods.split(",") if args.methods else None
        build_split_report(args.run, args.output, args.title, args.seeds, methods)
        print(f"wrote {Path(args.output or args.run) / 'README.md'}")
        return 0
    build_report(args.run, args.output)
    print(f"wrote {Path(args.output or args.run) / 'report.md'}")
    return 0


def _version() -> str:
    """The installed package's version (the core's when the metadata is missing)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("steingrasp")
    except PackageNotFoundError:
        from . import _core

        return _core.__version__


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``steingrasp``."""
    from .ebm.pairs import VARIANTS

    p = argparse.ArgumentParser(
        prog="steingrasp",
        description="Grasp planning from a single partial point cloud (Stein ICP).",
        epilog=EXIT_CODES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    p.add_argument("--version", action="version", version=f"steingrasp {_version()}")
    sub = p.add_subparsers(dest="command", required=True)

    pl = sub.add_parser("plan", help="plan grasps on a point-cloud file")
    pl.add_argument(
        "cloud", nargs="*", default=None,
        help="point cloud: .ply, .pcd, .npy, .npz, .xyz or .txt (metres); in the world frame "
        "(+z up), or in the camera frame with --camera-pose. Several clouds or a folder plan "
        "one after another into the folder -o (default grasps/), one file per cloud",
    )  # fmt: skip
    pl.add_argument(
        "--camera-pose", metavar="POSE", default=None,
        help="the camera's 4x4 pose in the world (camera to world, OpenCV axes): a file (.npy, "
        ".json, or text with 16 numbers) or 16 comma-separated numbers, row-major; the cloud "
        "is then in the camera frame, and the camera is the viewpoint",
    )  # fmt: skip
    pl.add_argument("--depth", default=None, help="a depth image (.png in mm, .npy in m) instead "
                    "of a cloud; needs --intrinsics and --camera-pose")  # fmt: skip
    pl.add_argument("--intrinsics", nargs=4, type=float, metavar=("FX", "FY", "CX", "CY"),
                    default=None, help="pinhole intrinsics of --depth, pixels")  # fmt: skip
    pl.add_argument("--depth-scale", type=float, default=None,
                    help="metres per depth unit (default: 0.001 for .png, 1 for .npy)")  # fmt: skip
    pl.add_argument(
        "--mask",
        default=None,
        help="segmentation mask of --depth (.png or .npy, non-zero = the object)",
    )
    pl.add_argument("-o", "--output", default="grasps.json", help="grasp file to write")
    pl.add_argument(
        "--format", choices=("json", "graspnet", "posearray", "poses"), default="json",
        help="json: the steingrasp grasp file; graspnet: a .npy GraspGroup array (n x 17, "
        "approach along x); posearray: ROS PoseArray-style JSON (xyzw quaternions); poses: a .npy "
        "of (n, 4, 4) poses (default: json)",
    )  # fmt: skip
    pl.add_argument(
        "--frame", choices=("hand", "tcp"), default="hand",
        help="frame of the posearray and poses formats: the hand frame (flange) or the TCP frame "
        "(same axes, origin between the pads) (default: hand)",
    )  # fmt: skip
    pl.add_argument("--render", metavar="PNG", help="also draw the cloud and the best grasps")
    pl.add_argument(
        "--method",
        default=None,
        help="as-icp+ebm (default: AS-ICP's grasps ordered by two energy models), hybrid (the "
        "paper's), hybrid+rerank3, hybrid+rerank, hybrid+fallback, hybrid+cost+fallback, "
        "hybrid+cost, hybrid-metrics, ebm, as-icp, proposals or as-icp+proposals (the last three "
        "without a model)",
    )
    pl.add_argument(
        "--model",
        default=None,
        help="EBM of the learned methods: bundled name or .safetensors (default model if unset)",
    )
    pl.add_argument("--gripper", default="franka_panda", help="gripper name or gripper.json")
    pl.add_argument("--particles", type=int, default=32, help="particles per preshape")
    pl.add_argument("--iterations", type=int, default=100, help="SVGD iterations")
    pl.add_argument("--seed", type=int, default=0)
    pl.add_argument("--top", type=int, default=10, help="grasps to write (0: all)")
    pl.add_argument(
        "--table-z",
        type=float,
        default=None,
        help="table height in the cloud's frame (default: its lowest point)",
    )
    pl.add_argument(
        "--viewpoint",
        type=float,
        nargs=3,
        metavar=("X", "Y", "Z"),
        help="camera position in the cloud's frame: the unseen space behind the "
        "surface becomes an obstacle (default: from a view.json beside the cloud)",
    )
    pl.add_argument(
        "--no-occlusion",
        action="store_true",
        help="ignore the viewpoint: only the observed points are obstacles",
    )
    pl.add_argument(
        "--strict",
        action="store_true",
        help="keep only grasps that pass the strict collision check (hull clear of the observed "
        "points, the table and the unseen space); exit 3 and write nothing if none does",
    )
    pl.add_argument(
        "--max-points",
        type=int,
        default=4096,
        help="voxel-downsample larger clouds to at most this many points",
    )
    pl.add_argument("--threads", type=int, default=None, help="worker threads (default: all)")
    pl.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    pl.add_argument(
        "--json", action="store_true",
        help="print the written grasps as one JSON object on stdout (for scripts)",
    )  # fmt: skip
    pl.set_defaults(func=_cmd_plan)

    vw = sub.add_parser("views", help="render the 8 partial views of a mesh on a table")
    vw.add_argument("mesh", help="object mesh (.stl, .obj, .ply), metres")
    vw.add_argument("-o", "--output", required=True, help="folder for the views")
    vw.add_argument("--table-z", type=float, default=0.0)
    vw.add_argument("--width", type=int, default=320, help="image width, pixels")
    vw.add_argument("--height", type=int, default=240, help="image height, pixels")
    vw.add_argument(
        "--distance", type=float, default=0.5, help="horizontal camera distance, metres"
    )
    vw.add_argument("--noise", type=float, default=0.0, help="depth noise std, metres")
    vw.add_argument("--seed", type=int, default=0)
    vw.set_defaults(func=_cmd_views)
    ev = sub.add_parser("evaluate", help="lift-and-shake grasps in MuJoCo")
    ev.add_argument("--grasps", required=True, help="grasp file (steingrasp.grasps/1)")
    ev.add_argument("--scene", required=True, help="view folder (with view.json) or mesh file")
    ev.add_argument("--top", type=int, default=0, help="evaluate only the best N (0: all)")
    ev.add_argument("--workers", type=int, default=1, help="parallel processes")
    ev.add_argument("-o", "--output", help="write the outcomes as JSON")
    ev.add_argument("--render", metavar="PNG", help="contact sheet of the first grasp's trial")
    ev.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    ev.add_argument("--json", action="store_true", help="print the outcomes as JSON on stdout")
    ev.set_defaults(func=_cmd_evaluate)

    data = sub.add_parser("data", help="grasp datasets")
    dsub = data.add_subparsers(dest="data_command", required=True)
    gen = dsub.add_parser("generate", help="planned candidates per group, labelled in MuJoCo")
    gen.add_argument(
        "--objects", default="train", help=f"{OBJECT_SETS}, or comma-separated object ids"
    )
    gen.add_argument(
        "--views", choices=("random", "eval", "paper"), default="random",
        help="random: views drawn per group (camera distance, height, yaw, depth noise, missing "
        "pixels; steingrasp.splits); eval: the frozen split's evaluation views (labelled pools "
        "of validation objects, for choosing orders offline); paper: the paper's 8 noise-free "
        "views (default: random)",
    )  # fmt: skip
    gen.add_argument("--views-per-object", type=int, default=1, help="random views per object")
    gen.add_argument("--view-seed", type=int, default=0, help="seed of the random views")
    gen.add_argument(
        "-o", "--output", "--out", dest="out", type=Path, default=Path("data/frozen_train"),
        help="dataset folder (default: data/frozen_train)",
    )  # fmt: skip
    gen.add_argument("--workers", type=int, default=1, help="parallel groups (local executor)")
    gen.add_argument("--executor", choices=("local", "ray"), default="local")
    gen.add_argument("--particles", type=int, default=32, help="particles per preshape")
    gen.add_argument("--iterations", type=int, default=100)
    gen.add_argument(
        "--method", default="as-icp",
        help="planner whose grasps are labelled: as-icp (round 1) or hybrid (the 'new data' round)",
    )  # fmt: skip
    gen.add_argument("--model", default=None, help="EBM of a learned --method")
    gen.add_argument("--seed", type=int, default=0)
    gen.add_argument("--limit", type=int, default=0, help="only the first N groups (0: all)")
    gen.add_argument("-q", "--quiet", action="store_true")
    gen.set_defaults(func=_cmd_data_generate)
    summ = dsub.add_parser("summary", help="counts of a dataset folder (groups, grasps, reasons)")
    summ.add_argument("folder", type=Path, help="dataset folder of shards")
    summ.set_defaults(func=_cmd_data_summary)

    tr = sub.add_parser("train", help="train the energy-based model on a dataset")
    tr.add_argument(
        "--data", type=Path, nargs="+", default=[Path("data/ycb_train")],
        help="dataset folders (several: the shards of one group are merged)",
    )  # fmt: skip
    tr.add_argument(
        "--objects", default=None,
        help=f"train only on these objects' shards: {OBJECT_SETS} or object ids "
        "(default: train, the frozen split's training objects)",
    )  # fmt: skip
    tr.add_argument(
        "-o", "--output", "--out", dest="out", type=Path, default=Path("out/model.safetensors"),
        help="weights to write, .safetensors (default: out/model.safetensors)",
    )  # fmt: skip
    tr.add_argument(
        "--variant", choices=VARIANTS, default="group",
        help="training pairs (steingrasp.ebm.pairs; default: group)",
    )  # fmt: skip
    tr.add_argument("--epochs", type=int, default=25)
    tr.add_argument("--batch", type=int, default=64)
    tr.add_argument("--lr", type=float, default=1e-3)
    tr.add_argument("--weight-decay", type=float, default=1e-5)
    tr.add_argument("--seed", type=int, default=0)
    tr.add_argument("--gripper", default="franka_panda")
    tr.add_argument("-q", "--quiet", action="store_true")
    tr.set_defaults(func=_cmd_train)

    ebm = sub.add_parser("ebm", help="energy-based model tools")
    esub = ebm.add_subparsers(dest="ebm_command", required=True)
    ls = esub.add_parser("landscape", help="PNG of the energy over top-down grasp positions")
    ls.add_argument("cloud", help="object cloud file")
    ls.add_argument("-o", "--output", default="out/landscape.png")
    ls.add_argument("--model", default=None, help="bundled model name or .safetensors")
    ls.add_argument("--resolution", type=int, default=41)
    ls.set_defaults(func=_cmd_landscape)

    ex = sub.add_parser("experiment", help="every method on every group; the paper's tables")
    xsub = ex.add_subparsers(dest="experiment_command", required=True)
    xr = xsub.add_parser("run", help="run (or resume) an experiment and write its report")
    xr.add_argument(
        "--methods", default=",".join(EXPERIMENT_METHODS),
        help="comma-separated; METHOD:MODEL runs a learned method with another model",
    )  # fmt: skip
    xr.add_argument(
        "--objects", default="validation", help=f"bundled, {OBJECT_SETS}, or object ids"
    )
    xr.add_argument(
        "--views", choices=("eval", "paper"), default="eval",
        help="eval: the frozen split's evaluation views (the paper's camera protocol with depth "
        "noise and missing pixels; steingrasp.splits); paper: the 8 noise-free views",
    )  # fmt: skip
    xr.add_argument("--seeds", type=int, default=10)
    xr.add_argument("--iterations", type=int, default=100)
    xr.add_argument("--particles", type=int, default=32)
    xr.add_argument("--workers", type=int, default=1, help="parallel tasks (local executor)")
    xr.add_argument("--executor", choices=("local", "ray"), default="local")
    xr.add_argument("--limit", type=int, default=0, help="only the first N groups (0: all)")
    xr.add_argument("--quick", action="store_true", help="a small run for CI")
    xr.add_argument(
        "-o", "--output", "--out", dest="out", type=Path, default=Path("runs/experiment"),
        help="run folder (resumable; default: runs/experiment)",
    )  # fmt: skip
    xr.add_argument("-q", "--quiet", action="store_true")
    xr.set_defaults(func=_cmd_experiment_run)
    xp = xsub.add_parser("report", help="rebuild the report of a run folder")
    xp.add_argument("run", type=Path)
    xp.add_argument("-o", "--output", type=Path, default=None)
    xp.add_argument("--title", default="Test split report", help="title of a split run's report")
    xp.add_argument(
        "--seeds", type=int, default=None,
        help="a split run's report over the first N seeds of every group (default: all the run "
        "asked for; a run being extended reports its complete seeds this way)",
    )  # fmt: skip
    xp.add_argument("--methods", default=None, help="a split run's report of these methods only")
    xp.set_defaults(func=_cmd_experiment_report)
    _complete_help(p)
    return p


#: Help of the options that are self-explanatory by name but still deserve a line.
_HELP = {
    "--seed": "seed of every random draw",
    "--table-z": "height of the table plane, m",
    "--executor": "where the tasks run: a local process pool or Ray",
    "--iterations": "SVGD iterations",
    "--particles": "particles per preshape",
    "--quiet": "print nothing but errors",
    "--epochs": "training epochs",
    "--batch": "pairs per batch",
    "--lr": "Adam learning rate",
    "--weight-decay": "Adam weight decay",
    "--gripper": "gripper name or gripper.json",
    "--resolution": "grid points per axis",
    "--seeds": "plans per group (the naive grasp runs once)",
    "--output": "file or folder to write",
    "run": "an experiment run folder",
}


def _complete_help(parser: argparse.ArgumentParser) -> None:
    """Every option gets a help line, and its default is shown where the help does not say it."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                _complete_help(sub)
            continue
        if isinstance(action, (argparse._HelpAction, argparse._VersionAction)):
            continue
        names = [*action.option_strings, action.dest]
        if not action.help:
            action.help = next((_HELP[n] for n in names if n in _HELP), None)
        # `is`, not `in`: a default of 0 equals False but is worth showing.
        hidden = any(action.default is v for v in (None, False, argparse.SUPPRESS))
        shown = not hidden and action.option_strings
        if action.help and shown and "default" not in action.help:
            action.help += " (default: %(default)s)"


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``steingrasp`` command."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("steingrasp: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as e:  # one clear line for the user; --debug shows the rest
        if args.debug:
            raise
        from .extras import install_hint, missing_extra

        if missing_extra(e):
            print(f"steingrasp: {install_hint(e)}", file=sys.stderr)
            return EXIT_ERROR
        kind = "error" if isinstance(e, (ValueError, OSError)) else type(e).__name__
        msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        print(f"steingrasp: {kind}: {msg}", file=sys.stderr)
        return EXIT_ERROR


if __name__ == "__main__":
    sys.exit(main())
