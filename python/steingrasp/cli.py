"""The ``steingrasp`` command line: ``plan`` grasps on a cloud file, render ``views`` of a mesh.

Errors are one line on stderr and a non-zero exit status; ``--debug`` shows the traceback.
Heavy imports happen inside the commands so that ``--help`` is instant.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _cmd_plan(args: argparse.Namespace) -> int:
    from .grippers import load_description
    from .planning import METHODS, plan, prepare_cloud

    if args.method not in METHODS:
        raise ValueError(f"unknown method {args.method!r}; available: {', '.join(METHODS)}")

    cloud = prepare_cloud(args.cloud, max_points=args.max_points, seed=args.seed)
    viewpoint, table_z = args.viewpoint, args.table_z
    view_file = Path(args.cloud).with_name("view.json")
    if viewpoint is None and not args.no_occlusion and view_file.is_file():
        # A cloud written by `steingrasp views` sits beside its scene description.
        from .views import View

        view = View.load(view_file.parent)
        viewpoint = view.camera_pose[:3, 3].tolist()
        table_z = view.table_z if table_z is None else table_z
        if not args.quiet:
            print(f"using the camera position and table of {view_file}")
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
        progress=not args.quiet,
    )
    grasps.meta["cloud_file"] = str(args.cloud)
    kept = grasps.top(args.top) if args.top else grasps
    kept.timing_s = grasps.timing_s
    kept.meta = grasps.meta
    kept.save(args.output)
    free = int(grasps.collision_free.sum())
    if not args.quiet:
        print(
            f"planned {len(grasps)} grasps ({free} collision-free) on {len(cloud)} points in "
            f"{grasps.timing_s['total_s']:.2f} s; wrote the best {len(kept)} to {args.output}"
        )
        for i in range(min(5, len(kept))):
            t = kept.tcp[i]
            print(
                f"  #{i + 1}: tcp ({t[0]:+.3f}, {t[1]:+.3f}, {t[2]:+.3f}) m  width "
                f"{kept.widths[i] * 1000:.1f} mm  score {kept.scores[i]:.3f}  "
                f"{'collision-free' if kept.collision_free[i] else 'IN COLLISION'}"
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
        if not args.quiet:
            print(f"wrote {path}")
    if free == 0:
        print("warning: no collision-free grasp was found", file=sys.stderr)
        return 3
    return 0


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


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``steingrasp``."""
    p = argparse.ArgumentParser(
        prog="steingrasp",
        description="Grasp planning from a single partial point cloud (Stein ICP).",
    )
    p.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = p.add_subparsers(dest="command", required=True)

    pl = sub.add_parser("plan", help="plan grasps on a point-cloud file")
    pl.add_argument("cloud", help="point cloud: .ply, .pcd, .npy, .npz, .xyz or .txt (metres)")
    pl.add_argument("-o", "--output", default="grasps.json", help="grasp file to write")
    pl.add_argument("--render", metavar="PNG", help="also draw the cloud and the best grasps")
    pl.add_argument("--method", default="as-icp", help="planner (default: as-icp)")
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
        "--max-points",
        type=int,
        default=4096,
        help="voxel-downsample larger clouds to at most this many points",
    )
    pl.add_argument("--threads", type=int, default=None, help="worker threads (default: all)")
    pl.add_argument("-q", "--quiet", action="store_true")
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
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``steingrasp`` command."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("steingrasp: interrupted", file=sys.stderr)
        return 130
    except Exception as e:  # one clear line for the user; --debug shows the rest
        if args.debug:
            raise
        kind = "error" if isinstance(e, (ValueError, OSError)) else type(e).__name__
        msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        print(f"steingrasp: {kind}: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
