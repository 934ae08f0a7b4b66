"""Pictures of typical failures: for each household category of a run, the most frequent
failure reason of one method's executed grasps, and one trial with that reason drawn.

The trials are a run folder's shard records (``steingrasp experiment run``: one executed top
grasp per seed, with its lift-and-shake ``reason``). An object's category is the household
split's (:func:`steingrasp.experiment.categories.object_categories`; objects outside that
split are left out). In each category the most frequent reason among the failures (``reason !=
"success"``; a tie goes to the first name in alphabetical order) picks the representative trial:
the first group in sorted order with a seed-0 trial of that reason, else the first group with
such a trial at any seed (its lowest such seed).

The trial's view is rebuilt from the shard's recorded group
(:meth:`steingrasp.data.generate.Group.view`, as the run rendered it; a mesh path that is not
on this machine is replaced by :func:`steingrasp.objects.splits.object_mesh`), and drawn with
the package's pictures (:mod:`steingrasp.viz`): the cloud the planner saw coloured by height,
the table, the gripper at the recorded grasp (``tcp`` is the TCP, ``quaternion`` the hand's
``(w, x, y, z)``, ``width`` the opening; ``docs/formats.md``), its TCP marked green or red by
the planner's collision flag, and the object's true mesh faintly behind them, so the unseen
side shows. ``--verify`` plans the trial's seed again on the rebuilt view and reports how far
the plan's top grasp is from the record (0: the same view and planner).

Writes ``OUT/<category>.png`` and ``OUT/README.md`` (a table of the categories and the command
that made it). Usage (from the repository root)::

    python studies/failure_gallery.py reports/household_validation \\
        --method as-icp+proposals+ebm --out reports/household_validation/failures
"""

from __future__ import annotations

import argparse
import collections
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from steingrasp.data.generate import Group
from steingrasp.experiment.categories import object_categories
from steingrasp.experiment.run import hand_of, record_difference, seed_planner
from steingrasp.experiment.split_report import load_run
from steingrasp.grasps import GraspSet, pose_from_tq
from steingrasp.grippers import DEFAULT_GRIPPER, description_tcp, load_description
from steingrasp.io import atomic_write
from steingrasp.viz import DEFAULT_VIEWS, gripper_meshes
from steingrasp.viz.figure import (
    MAX_DRAWN_POINTS,
    _add_3d_axes,
    _add_height_colorbar,
    _height_norm,
    _new_figure,
    _save,
)
from steingrasp.viz.geometry import (
    _bounds,
    _eye_direction,
    _face_shading,
    _light_direction,
    _subsample,
    _table_corners,
)
from steingrasp.viz.grasp_plot import _draw_grasp_panel

#: Colour and opacity of the object's true mesh: faint, under the cloud and the gripper.
MESH_RGB = (0.45, 0.45, 0.5)
MESH_ALPHA = 0.12
#: Draw order of the mesh: above the table (1), below every depth-sorted artist (about 9..11).
MESH_ZORDER = 5.0


@dataclass
class Trial:
    """One executed grasp of the method: its shard (group, plan parameters) and record."""

    shard: dict
    record: dict

    @property
    def group(self) -> str:
        return self.shard["group_name"]

    @property
    def seed(self) -> int:
        return int(self.record["seed"])

    @property
    def reason(self) -> str:
        return str(self.record["reason"])


def method_shards(run: Path, method: str) -> list[dict]:
    """The readable shards of ``method`` in the run folder ``run``; ValueError if the folder
    or its shards are missing, or the method has none (the error names the run's methods)."""
    if not run.is_dir():
        raise ValueError(f"{run}: no such run folder")
    if not (run / "shards").is_dir():
        raise ValueError(f"{run}: not a run folder (no shards/ in it)")
    shards, _ = load_run(run)
    if not shards:
        raise ValueError(f"{run}/shards: no readable experiment shards")
    mine = [s for s in shards if s["method"] == method]
    if not mine:
        methods = ", ".join(sorted({s["method"] for s in shards}))
        raise ValueError(f"{run}: method {method!r} is not in the run; it has {methods}")
    return sorted(mine, key=lambda s: s["group_name"])


def trials_by_category(shards: list[dict]) -> dict[str, list[Trial]]:
    """``{category: [Trial]}`` of the shards' household objects, categories sorted, trials by
    group then seed; ValueError if no shard's object is of the household split."""
    category = object_categories({s["object"] for s in shards})
    if not category:
        raise ValueError("no object of the run is of the household split: no categories")
    out = collections.defaultdict(list)
    for s in shards:
        if s["object"] in category:
            out[category[s["object"]]] += [Trial(s, r) for r in s["records"]]
    for trials in out.values():
        trials.sort(key=lambda t: (t.group, t.seed))
    return dict(sorted(out.items()))


def representative(trials: list[Trial], reason: str) -> Trial:
    """The first trial with ``reason`` of the first group that has one at seed 0, else of the
    first group with one at any seed (``trials`` sorted by group and seed)."""
    hits = [t for t in trials if t.reason == reason]
    return next((t for t in hits if t.seed == 0), hits[0])


def summarise(trials: list[Trial]) -> dict:
    """A category's row: trials, failures, the failure reasons counted, the most frequent one
    (ties: alphabetical) and its representative trial (None without failures)."""
    reasons = collections.Counter(t.reason for t in trials if t.reason != "success")
    failures = sum(reasons.values())
    row = {"trials": len(trials), "failures": failures, "reasons": dict(reasons.most_common())}
    if not failures:
        return {**row, "reason": None, "count": 0, "trial": None}
    reason = min(reasons, key=lambda r: (-reasons[r], r))
    return {
        **row,
        "reason": reason,
        "count": reasons[reason],
        "trial": representative(trials, reason),
    }


def rebuild_view(shard: dict):
    """The view the planner saw: the shard's recorded group rendered again (its mesh from
    :func:`~steingrasp.objects.splits.object_mesh` where the recorded path is not here)."""
    meta = dict(shard["group"])
    if not Path(meta["mesh"]).exists():
        from steingrasp.objects.splits import object_mesh

        meta["mesh"] = str(object_mesh(shard["object"]))
    group = Group(**meta)
    if group.name != shard["group_name"]:
        raise ValueError(f"group {shard['group_name']}: its record rebuilds as {group.name}")
    return group.view()


def hand_name(shard: dict) -> str:
    """The gripper that executed the shard's grasps (the run's rule: ``hand_of``)."""
    return str(hand_of(shard["method"], shard.get("plan_params", {})) or DEFAULT_GRIPPER)


def recorded_grasp(trial: Trial) -> GraspSet:
    """The trial's executed grasp as a one-grasp GraspSet: the record's ``tcp`` is the TCP
    (world), so the hand frame's origin is ``tcp - R @ tcp_local``."""
    r, hand = trial.record, hand_name(trial.shard)
    tcp_local = description_tcp(hand)
    pose = pose_from_tq(np.asarray(r["tcp"], float), np.asarray(r["quaternion"], float))
    pose[:3, 3] -= pose[:3, :3] @ tcp_local
    return GraspSet(
        poses=pose[None],
        widths=[float(r["width"])],
        scores=[0.0],
        matching_errors=[math.nan],
        collision_free=np.array([bool(r.get("collision_free", True))]),
        gripper=hand,
        method=trial.shard["method"],
        seed=trial.seed,
        tcp_local=tcp_local,
    )


def object_mesh_world(view) -> tuple[np.ndarray, np.ndarray] | None:
    """The view's object mesh ``(vertices (v, 3) world, faces (f, 3))``, or None where its
    mesh file cannot be read here."""
    from steingrasp.views import load_mesh

    try:
        verts, faces, _, _ = load_mesh(view.mesh)
    except ValueError:
        return None
    pose = np.asarray(view.object_pose)
    return verts @ pose[:3, :3].T + pose[:3, 3], faces


def camera_angles(view) -> tuple[float, float]:
    """(elev, azim) degrees of matplotlib's camera looking as the view's camera does (its
    direction from the cloud's centre)."""
    d = np.asarray(view.camera_pose)[:3, 3] - np.asarray(view.points).mean(axis=0)
    elev = math.degrees(math.atan2(d[2], math.hypot(d[0], d[1])))
    return round(elev, 1), round(math.degrees(math.atan2(d[1], d[0])), 1)


def _draw_mesh(ax, mesh, eye) -> None:
    """The object's true mesh, faint and shaded, under the cloud and the gripper."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    verts, faces = mesh
    shade = _face_shading(verts, faces, _light_direction(eye))[:, None]
    colours = np.concatenate(
        [np.asarray(MESH_RGB) * shade, np.full((len(faces), 1), MESH_ALPHA)], axis=1
    )
    coll = Poly3DCollection(verts[faces], facecolors=colours, edgecolor="none")
    coll.set_zorder(MESH_ZORDER)
    ax.add_collection3d(coll)


def _legend(fig, with_mesh: bool) -> None:
    """Markers of the picture: the TCP's planner flag, the gripper, the true mesh."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    def dot(colour, label):
        return Line2D([], [], ls="", marker="o", mfc=colour, mec="black", label=label)

    handles = [
        dot("#2ca02c", "TCP: collision-free (planner flag)"),
        dot("#d62728", "TCP: in collision (planner flag)"),
        Patch(facecolor="white", edgecolor="0.3", label="executed grasp (gripper)"),
    ]
    if with_mesh:
        handles.append(Patch(facecolor=(*MESH_RGB, 0.35), label="true mesh (unseen by planner)"))
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8, frameon=False)


def draw_failure(view, grasp: GraspSet, mesh, title: str, path: Path, dpi: int = 110) -> Path:
    """One picture of a trial: the view's cloud, its table, the gripper at the executed grasp
    and the faint true mesh (``mesh`` from :func:`object_mesh_world`, or None), from the
    view's camera and the three of :data:`~steingrasp.viz.DEFAULT_VIEWS` (two panels a row);
    written to ``path``."""
    pts = _subsample(np.asarray(view.points, float), MAX_DRAWN_POINTS)
    parts = gripper_meshes(load_description(grasp.gripper), grasp.poses[0], grasp.widths[0])
    table = _table_corners(pts, view.table_z)
    extra = [mesh[0]] if mesh is not None else []
    lo, hi = _bounds([pts, table, *extra] + [p[0] for p in parts])
    views = [camera_angles(view), *DEFAULT_VIEWS]
    rows = math.ceil(len(views) / 2)
    fig = _new_figure((11.0, 5.0 * rows))
    norm = _height_norm(pts)
    for k, (elev, azim) in enumerate(views):
        ax = _add_3d_axes(fig, rows, 2, k + 1)
        _draw_grasp_panel(ax, (elev, azim), pts, norm, table, [parts], grasp, lo, hi)
        if mesh is not None:
            _draw_mesh(ax, mesh, _eye_direction(elev, azim))
        if k == 0:
            ax.set_title(f"as the camera saw it\nelev {elev:g}°, azim {azim:g}°", fontsize=8)
    fig.suptitle(title, fontsize=10)
    _legend(fig, mesh is not None)
    _add_height_colorbar(fig, norm)
    fig.subplots_adjust(left=0.02, right=0.92, bottom=0.05, top=0.9, wspace=0.08, hspace=0.12)
    return _save(fig, path, dpi)


def picture_title(category: str, row: dict, trial: Trial) -> str:
    """Two lines: category, object, group, seed and reason; then the grasp's numbers."""
    r = trial.record
    flag = "collision-free" if r.get("collision_free", True) else "in collision"
    pen = r.get("grasp_penetration")
    pen = f", penetration {1000 * pen:.1f} mm" if pen else ""
    return (
        f"{category}: {trial.shard['object']}, group {trial.group}, seed {trial.seed}: "
        f"{trial.reason} ({row['count']} of {row['failures']} failures)\n"
        f"{trial.shard['method']}: width {1000 * float(r['width']):.1f} mm, planner flag "
        f"{flag}{pen}"
    )


def verify(trial: Trial, view) -> float:
    """How far a new plan of the trial's seed on the rebuilt view is from the record (0.0:
    the same grasp bit for bit)."""
    plan_seed = seed_planner(trial.shard["method"], view, trial.shard.get("plan_params", {}))
    return record_difference(plan_seed(trial.seed).top(1), trial.record)


def table_lines(rows: dict) -> list[str]:
    """The markdown table of the categories' rows (a picture link where there is one)."""
    lines = [
        "| category | trials | failure share | most frequent reason | example | picture |",
        "|---|---:|---:|---|---|---|",
    ]
    for cat, row in rows.items():
        share = f"{row['failures'] / row['trials']:.0%} ({row['failures']}/{row['trials']})"
        if row["trial"] is None:
            lines.append(f"| {cat} | {row['trials']} | {share} | no failures | | |")
            continue
        t = row["trial"]
        reason = f"{row['reason']} ({row['count'] / row['failures']:.0%} of failures)"
        example = f"{t.group}, seed {t.seed}"
        lines.append(
            f"| {cat} | {row['trials']} | {share} | {reason} | {example} | [{cat}.png]({cat}.png) |"
        )
    return lines


def _counts(reasons: dict) -> str:
    """``missed 20, slipped_on_lift 5`` (or ``none``) of ``{reason: trials}``."""
    return ", ".join(f"{r} {n}" for r, n in reasons.items()) or "none"


def readme(run: Path, method: str, rows: dict, argv: list[str], checks: dict) -> str:
    """``README.md`` of the gallery: what it shows, the table, the reasons and the command."""
    lines = [
        f"# Typical failures of `{method}` by household category",
        "",
        f"Made by `python studies/failure_gallery.py {' '.join(argv)}` from the run "
        f"`{run}`. Per category: the share of the method's executed grasps that failed, the "
        "most frequent failure reason (its share of the category's failures) and one trial "
        "with it (the first group in sorted order, seed 0 preferred), drawn on the view the "
        "planner saw (the cloud by height, the table, the gripper at the executed grasp, the "
        "object's true mesh faintly; the first panel looks as the camera did).",
        "",
        *table_lines(rows),
        "",
        "Failure reasons per category (trials): "
        + "; ".join(f"{c}: {_counts(r['reasons'])}" for c, r in rows.items())
        + ".",
    ]
    if checks:
        diffs = ", ".join(f"{c} {d:.1e}" for c, d in checks.items())
        lines += ["", f"Replanned at the trial's seed on the rebuilt view (`--verify`): {diffs}."]
    return "\n".join(lines) + "\n"


def gallery(run: Path, method: str, out: Path, check: bool = False) -> tuple[dict, dict]:
    """Draws one picture per category with failures into ``out``; returns the rows and the
    ``--verify`` differences. ValueError where the run has no failures of the method."""
    rows = {c: summarise(ts) for c, ts in trials_by_category(method_shards(run, method)).items()}
    if not any(r["failures"] for r in rows.values()):
        raise ValueError(f"{run}: {method!r} has no failures in any household category")
    checks = {}
    for cat, row in rows.items():
        trial = row["trial"]
        if trial is None:
            continue
        view = rebuild_view(trial.shard)
        mesh = object_mesh_world(view)
        title = picture_title(cat, row, trial)
        path = draw_failure(view, recorded_grasp(trial), mesh, title, out / f"{cat}.png")
        if check:
            checks[cat] = verify(trial, view)
        note = "" if mesh is not None else " (no mesh here)"
        print(f"{cat}: {trial.group} seed {trial.seed} {trial.reason} -> {path}{note}")
    return rows, checks


def main(argv=None) -> int:
    """The command line (module docstring); 1 with a message on a bad run or method."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run", type=Path, help="run folder (shards/*.json)")
    ap.add_argument("--method", required=True, help="method as the shards name it")
    ap.add_argument("--out", type=Path, required=True, help="folder for the PNGs and README.md")
    ap.add_argument(
        "--verify", action="store_true", help="plan each pictured trial again and compare"
    )
    args = ap.parse_args(argv)
    try:
        rows, checks = gallery(args.run, args.method, args.out, args.verify)
    except ValueError as e:
        print(f"failure_gallery: {e}", file=sys.stderr)
        return 1
    args.out.mkdir(parents=True, exist_ok=True)
    text = readme(args.run, args.method, rows, argv, checks)
    atomic_write(args.out / "README.md", text)
    print("\n".join(table_lines(rows)))
    for cat, d in checks.items():
        print(f"{cat}: replanned top grasp differs from the record by {d:.2e}")
    print(f"wrote {args.out / 'README.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
