"""The unseen side, a support prior: what lies under a visible surface, down to the table, is solid.

Issue 26, item 5. The default's strict check treats the space behind the visible surface as
occupied only up to the object's estimated back surface (the front mirrored about a plane
through its estimated centre, ``rust/occlusion.rs``). Beyond that plane the space is free, so
under the far half of a box's visible top a finger is "collision-free", and the evaluator ends
such grasps ``penetrating_at_grasp``. Objects stand on the table: the column under an observed
point, from the point down to the table, is almost always solid (what is not: the hole of a
handle, the space under a rim or a lid's lip).

This study measures that prior offline on labelled validation pools (AS-ICP's 224 grasps and the
heuristic proposals of each group, ``steingrasp data generate``): per grasp, the deepest probe of
the hand (its hull vertices and pad-surface points at the grasp's preshape) below the height map
of the cloud (the highest observed point in each ``--cell`` square) and above the table; the
pooled order of the default (collision-free by the strict check first, then the model's
normalised energy) is compared with the same order where a grasp deeper than ``--tolerance``
under the height map counts as a collision too. It prints the top-1 success, the share of top
grasps that end ``penetrating_at_grasp``, their paired difference, and the same per household
category.

The rule, fixed before any pool was scored: **adopt the prior (into the core's strict check) if
the paired difference of top-1 over all the validation groups given has a 95 % lower bound
above zero and no pool set loses more than one point.** Usage (from ``studies/``)::

    python support_prior.py \\
        --pools ../data/frozen_validation_v3,../data/frozen_validation_proposals_v3 \\
        --pools ../data/household_validation,../data/household_validation_proposals \\
        --model frozen_hard_v3_s1 --out ../reports/household_choice/support_prior
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from pool_proposals import merged
from pool_ranking import bootstrap, features, norm01, paired, top1
from steingrasp.data.shards import load_shard
from steingrasp.experiment.categories import object_categories
from steingrasp.grippers import DEFAULT_GRIPPER, load_gripper
from steingrasp.sim import REASONS

#: Height-map square, m, and the depth under it a probe may reach before it counts, m.
CELL = 0.005
TOLERANCE = 0.01
#: Shards store reasons as indices into ``REASONS``.
PENETRATING = REASONS.index("penetrating_at_grasp")
#: Probes this close to the table are the table's business, m.
TABLE_MARGIN = 0.003


def height_map(cloud: np.ndarray, cell: float) -> tuple[dict, float]:
    """``({(i, j): highest z of the points in that square}, cell)`` of a world cloud (n, 3)."""
    ij = np.floor(cloud[:, :2] / cell).astype(np.int64)
    top: dict = {}
    for key, z in zip(map(tuple, ij), cloud[:, 2], strict=True):
        if z > top.get(key, -np.inf):
            top[key] = float(z)
    return top, cell


def probes(gripper, preshape: int) -> np.ndarray:
    """Hand-frame points (k, 3) that stand for the hand at ``preshape``: its hull vertices and
    its pads' inner-surface points."""
    return np.vstack([gripper.hull_vertices(preshape), gripper.inner_surface(preshape)])


def depth_under(hmap: tuple[dict, float], table_z: float, points: np.ndarray) -> float:
    """The deepest of world ``points`` (k, 3) under the height map and above the table, m
    (``-inf`` when none is under an observed square)."""
    top, cell = hmap
    best = -np.inf
    ij = np.floor(points[:, :2] / cell).astype(np.int64)
    for key, z in zip(map(tuple, ij), points[:, 2], strict=True):
        h = top.get(key)
        if h is None or z <= table_z + TABLE_MARGIN:
            continue
        best = max(best, min(h - z, z - table_z))
    return best


def shard_depths(path: Path, gripper, cell: float) -> np.ndarray:
    """Per grasp of one pool shard, in its stored order: :func:`depth_under` of the hand."""
    s = load_shard(path)
    cloud = np.asarray(s["cloud"], float)
    hmap = height_map(cloud, cell)
    widths = np.asarray(gripper.widths)
    local = {k: probes(gripper, k) for k in range(len(widths))}
    out = np.empty(len(s["labels"]))
    for i, (pose, w) in enumerate(zip(np.asarray(s["poses"]), s["widths"], strict=True)):
        k = int(np.argmin(np.abs(widths - w)))
        world = local[k] @ pose[:3, :3].T + pose[:3, 3]
        out[i] = depth_under(hmap, float(s["table_z"]), world)
    return out


def pool_depths(pool: Path, cache: Path, cell: float) -> np.ndarray:
    """:func:`shard_depths` of every shard of ``pool`` in sorted order, concatenated (cached)."""
    if cache.is_file():
        return np.load(cache)["depth"]
    gripper = load_gripper(DEFAULT_GRIPPER)
    shards = sorted(pool.glob("*.npz"))
    parts = []
    for k, path in enumerate(shards):
        parts.append(shard_depths(path, gripper, cell))
        if sys.stderr.isatty() or k + 1 == len(shards):
            print(f"\r{pool.name}: {k + 1}/{len(shards)} shards", end="", file=sys.stderr)
    print(file=sys.stderr)
    depth = np.concatenate(parts)
    np.savez_compressed(cache, depth=depth)
    return depth


def pooled(asicp_pool: Path, props_pool: Path, model: str, out: Path, cell: float) -> dict:
    """The merged feature table of both pools with the model's energy and a ``depth`` column."""
    tables = []
    for pool in (asicp_pool, props_pool):
        tag = f"{pool.parent.name}_{pool.name}"
        f = features(pool, [model], out / f"features_{tag}.npz")
        f["depth"] = pool_depths(pool, out / f"depth_{tag}.npz", cell)
        tables.append(f)
    return merged(*tables)


def order_keys(model: str, tolerance: float | None):
    """Sort keys of the default's pooled order; with ``tolerance``, a grasp deeper than it
    under the height map is not collision-free."""

    def keys(r: dict) -> tuple:
        free = r["collision_free"]
        if tolerance is not None:
            free = free & ~(r["depth"] > tolerance)
        return norm01(r[f"energy:{model}"]), ~free

    return keys


def penetrating(f: dict, keys) -> dict[str, bool]:
    """``{group: whether its top grasp under keys ended penetrating_at_grasp}``."""
    out = {}
    for g in sorted(set(f["group"])):
        rows = {k: v[f["group"] == g] for k, v in f.items()}
        out[g] = bool(rows["reason"][np.lexsort(keys(rows))[0]] == PENETRATING)
    return out


def fmt(mean_lo_hi) -> str:
    m, lo, hi = mean_lo_hi
    return f"{m:+.3f} ({lo:+.3f}..{hi:+.3f})"


def rows_for(name: str, base: dict, prior: dict, pen0: dict, pen1: dict) -> str:
    """One markdown row: groups, top-1 without and with the prior, their paired difference,
    and the share of top grasps penetrating at grasp, without and with."""
    share = lambda d: np.mean(list(d.values()))  # noqa: E731
    return (
        f"| {name} | {len(base)} | {bootstrap(base)[0]:.3f} | {bootstrap(prior)[0]:.3f} | "
        f"{fmt(paired(prior, base))} | {share(pen0):.3f} | {share(pen1):.3f} |"
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pools", action="append", required=True, help="ASICP_POOL,PROPOSAL_POOL")
    ap.add_argument("--model", default="frozen_hard_v3_s1", help="model of the pooled order")
    ap.add_argument("--cell", type=float, default=CELL)
    ap.add_argument("--tolerance", type=float, default=TOLERANCE)
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    head = [
        "| set | groups | top-1 | top-1 with the prior | difference (paired) | "
        "penetrating | penetrating with the prior |",
        "|---|---:|---:|---:|---|---:|---:|",
    ]
    lines, table, everything = [], {}, ({}, {})
    for spec in args.pools:
        a, p = (Path(x) for x in spec.split(","))
        f = pooled(a, p, args.model, args.out, args.cell)
        k0, k1 = order_keys(args.model, None), order_keys(args.model, args.tolerance)
        base, prior = top1(f, k0), top1(f, k1)
        cats = object_categories(sorted({g.split("__")[0] for g in base}))
        pen0, pen1 = penetrating(f, k0), penetrating(f, k1)
        lines.append(rows_for(a.name, base, prior, pen0, pen1))
        table[a.name] = {"base": bootstrap(base), "prior": bootstrap(prior)}
        table[a.name]["difference"] = paired(prior, base)
        everything[0].update(base)
        everything[1].update(prior)
        for cat in sorted({cats.get(g.split("__")[0]) for g in base} - {None}):
            keep = lambda d, c=cat, k=cats: {  # noqa: E731
                g: v for g, v in d.items() if k.get(g.split("__")[0]) == c
            }
            lines.append(
                rows_for(f"{a.name}: {cat}", *(keep(d) for d in (base, prior, pen0, pen1)))
            )
    diff = paired(everything[1], everything[0])
    worst = min(v["difference"][0] for v in table.values())
    adopt = diff[1] > 0 and worst >= -0.01
    table["_all"] = {"difference": diff, "adopt": adopt}
    report = [
        "# The support prior on validation pools",
        "",
        f"Made by `python studies/support_prior.py {' '.join(argv or sys.argv[1:])}`. Model of the "
        f"order: `{args.model}`; height-map square {args.cell * 1000:.1f} mm; a hand probe "
        f"more than {args.tolerance * 1000:.0f} mm under it (and above the table) is a collision.",
        "",
        *head,
        *lines,
        "",
        f"All groups: {fmt(diff)}, paired over objects. **"
        + ("Adopted" if adopt else "Not adopted")
        + "** (the rule in the docstring).",
        "",
    ]
    (args.out / "README.md").write_text("\n".join(report))
    (args.out / "top1.json").write_text(json.dumps(table, indent=1, default=float))
    print("\n".join(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
