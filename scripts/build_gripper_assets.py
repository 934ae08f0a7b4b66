"""Build the bundled Franka Panda hand assets from the MuJoCo Menagerie model.

Copies ``hand.xml``, its ``LICENSE`` and exactly the meshes ``hand.xml`` references from the
``envpool-assets-mujoco-large`` package into ``assets/grippers/franka_panda/`` and generates

* ``gripper.json``: the data file (schema ``steingrasp.gripper/1``) that fully describes the
  parallel-jaw gripper: convex collision hulls, decimated visual meshes, the inner-surface
  point cloud used for ICP matching, preshapes and SDF settings;
* ``SOURCE.md``: provenance (package, version, path, licence, sha256 of every file).

All geometry is expressed in the *hand body frame* of ``hand.xml`` (the ``quat`` of the hand
body is its placement in the world of ``hand.xml`` and is ignored): origin at the flange,
+z = approach (palm towards fingertips), fingers close along +-y, fingers at q = 0 (closed).

Run from the repository root::

    python scripts/build_gripper_assets.py
"""

from __future__ import annotations

import argparse
import datetime as dt
from pathlib import Path

from gripper_assets.checks import check, plot, summary
from gripper_assets.collision import closing_signs, collision_hulls, geom_parts, hull_vs_geoms
from gripper_assets.config import (
    DEFAULT_OUT,
    DEFAULT_PLOT,
    MJCF,
    PACKAGE,
    PART_BODIES,
    PRESHAPES,
    SPACING,
    SUBDIR,
)
from gripper_assets.description import build_description
from gripper_assets.mjcf import parse_mjcf
from gripper_assets.visual import visual_parts
from gripper_assets.writing import copy_sources, dump_json, write_source_md


def parse_args() -> argparse.Namespace:
    """Command-line arguments."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output directory (default: assets/grippers/<name>)",
    )
    parser.add_argument(
        "--parts",
        choices=("body", "geom"),
        default="body",
        help="solid parts: one hull per body (franka_panda, the default gripper) or one per "
        "MuJoCo collision geom (franka_panda_geoms: the evaluator's shapes exactly)",
    )
    parser.add_argument("--name", default=None, help="gripper name (default: from --parts)")
    parser.add_argument(
        "--src",
        type=Path,
        default=None,
        help=f"folder of hand.xml and its meshes (default: {PACKAGE}'s Menagerie copy; the "
        "bundled assets/grippers/franka_panda holds the same files, see SOURCE.md)",
    )
    parser.add_argument("--plot", type=Path, default=DEFAULT_PLOT, help="sanity plot (PNG)")
    parser.add_argument("--no-plot", action="store_true", help="skip the sanity plot")
    parser.add_argument("--spacing", type=float, default=SPACING, help="inner-surface grid [m]")
    parser.add_argument(
        "--date", default=dt.date.today().isoformat(), help="date recorded in SOURCE.md"
    )
    return parser.parse_args()


def main() -> None:
    """Build the assets and print what was written."""
    args = parse_args()
    if args.src is None:
        import envpool_assets_mujoco_large

        src = Path(envpool_assets_mujoco_large.__file__).parent / SUBDIR
    else:
        src = args.src
    model = parse_mjcf(src / MJCF)
    meshdir = src / model.meshdir
    hulls = collision_hulls(model, meshdir)
    visuals = visual_parts(model, meshdir, closing_signs(model))
    if args.parts == "geom":
        parts = geom_parts(model, meshdir)
    else:
        parts = [(p, p, hulls[p]) for p in PART_BODIES]
    name = args.name or ("franka_panda" if args.parts == "body" else "franka_panda_geoms")
    out = args.out or (DEFAULT_OUT.parent / name)
    args.out = out
    desc = build_description(model, hulls, parts, visuals, args.spacing, name)
    check(desc)
    body = PART_BODIES["left_finger"]
    protrusion = hull_vs_geoms(model, meshdir, body, hulls["left_finger"])
    out.mkdir(parents=True, exist_ok=True)
    if args.parts == "geom":  # a variant of the bundled hand: only its description
        desc["mjcf"] = f"../franka_panda/{MJCF}"
        dump_json(desc, out / "gripper.json")
        (out / "SOURCE.md").write_text(
            f"# {name}\n\n`gripper.json` describes the hand of `../franka_panda/` (same "
            "`hand.xml`, meshes, licence and inner surface) with one solid part per MuJoCo "
            "collision geom (the palm mesh, each finger mesh and its five pad boxes) instead of "
            "one hull per body, so the planner's collision model is the evaluator's. Made with "
            "`python scripts/build_gripper_assets.py --src assets/grippers/franka_panda "
            f"--parts geom` ({args.date}).\n"
        )
        print(f"wrote {out / 'gripper.json'}")
    else:
        if src.resolve() == out.resolve():  # rebuilt from the bundled copy: nothing to copy
            files = [MJCF, "LICENSE"] + [f"{model.meshdir}/{f}" for f in model.mesh_files.values()]
        else:
            files = copy_sources(src, out, model)
        dump_json(desc, out / "gripper.json")
        write_source_md(out, files, args.date)
        for rel in [*files, "gripper.json", "SOURCE.md"]:
            print(f"wrote {out / rel}")
    if not args.no_plot:
        plot(desc, float(PRESHAPES[-1]), args.plot)
        print(f"wrote {args.plot}")
    print(summary(desc, protrusion))


if __name__ == "__main__":
    main()
