"""Final orders of AS-ICP's candidate pool, measured offline on fully labelled pools.

A pool shard (``steingrasp data generate --views eval``) holds every one of the 224 AS-ICP
candidates of a group (planner seed 0), each lift-and-shaken. Any order of that pool can then be
scored without simulating again: its top grasp's label is the group's outcome at seed 0, exactly
what ``steingrasp experiment run`` would record for a method that plans AS-ICP with seed 0 and
re-orders its grasps. Only validation pools may choose anything (docs/splits.md).

Per candidate the script recomputes the core's checks (``SteinIcp.rank`` on the stored poses:
clearances, unseen-space depth, points in the closing region) and each model's energy, caches
them in ``features.npz`` beside the report, and prints the top-1 success of each order with a
95 % bootstrap interval over objects.

    python studies/pool_ranking.py --pool data/frozen_validation \
        --models runs/models/frozen_group.safetensors,ycb_round2 --out reports/pool_ranking
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from steingrasp import _core
from steingrasp.data.shards import load_shard
from steingrasp.grasps import tq_from_pose
from steingrasp.grippers import DEFAULT_GRIPPER, load_gripper
from steingrasp.planning import VIEW_CENTROID_WEIGHT, estimate_center

CHECKS = (
    "object_clearance",
    "table_clearance",
    "occluded_depth",
    "points_in_grasp",
    "points_on_line",
    "collision_free",
    "holds",
    "tcp_depth",
)


def pool_checks(shard: dict, gripper) -> dict:
    """The core's checks of the shard's stored poses, in the shard's order: ``{name: (m,)}``."""
    cloud = np.asarray(shard["cloud"], float)
    cam = np.asarray(shard["camera_pose"])[:3, 3]
    centre = estimate_center(cloud, cam).tolist()
    params = {"particles": 1, "iterations": 1, "seed": 0, "centroid_weight": VIEW_CENTROID_WEIGHT}
    preshapes = list(range(len(gripper.widths)))
    table = float(shard["table_z"])
    run = _core.SteinIcp(cloud, gripper, preshapes, table, centre, params, 1, cam.tolist(), 0.01)
    t, q = tq_from_pose(shard["poses"])
    states = np.hstack([t, q])
    ranked = run.rank(states)
    # rank() re-orders; map its rows back to the stored order by the (unchanged) poses.
    back = np.asarray(ranked["poses"], float)
    idx = np.array([int(np.argmin(np.abs(back - s).sum(axis=1))) for s in states])
    return {k: np.asarray(ranked[k])[idx] for k in CHECKS}


def features(pool: Path, models: list[str], cache: Path) -> dict:
    """Per-candidate table over all pool shards (cached; models missing from the cache are
    added): ``group``, ``object``, ``order`` (rank in AS-ICP's plan), label, reason, matching
    error, the checks and ``energy:<model>``."""
    from steingrasp.methods.models import get_core_model

    old = dict(np.load(cache, allow_pickle=False)) if cache.is_file() else {}
    shards = sorted(pool.glob("*.npz"))
    names = [p.stem for p in shards]
    if old and list(old["group"][np.r_[True, old["group"][1:] != old["group"][:-1]]]) != names:
        old = {}  # the pool grew: recompute
    gripper = load_gripper(DEFAULT_GRIPPER)
    table: dict[str, list] = {}
    need = [m for m in models if f"energy:{m}" not in old]
    if not old or need:
        # The pools are the Franka hand's: a model made for (or with) another hand scores them
        # with the Franka's point sets, as the planner does.
        ebms = {m: get_core_model(m, gripper)[0] for m in (models if not old else need)}
        for k, path in enumerate(shards):
            s = load_shard(path)
            m = len(s["labels"])
            t, q = tq_from_pose(s["poses"])
            tq = np.hstack([t, q])
            rows = {
                f"energy:{name}": e.energy(s["cloud"], tq, s["widths"]) for name, e in ebms.items()
            }
            if not old:
                rows.update(pool_checks(s, gripper))
                rows.update(
                    {
                        "group": np.full(m, path.stem),
                        "object": np.full(m, path.stem.split("__")[0]),
                        "order": np.arange(m),
                        "label": s["labels"].astype(bool),
                        "reason": s["reasons"],
                        "matching_error": s["matching_errors"],
                        "width": s["widths"],
                    }
                )
            for key, v in rows.items():
                table.setdefault(key, []).append(np.asarray(v))
            print(f"\r{k + 1}/{len(shards)} pools", end="", file=sys.stderr)
        print(file=sys.stderr)
    out = {**old, **{k: np.concatenate(v) for k, v in table.items()}}
    np.savez_compressed(cache, **out)
    return out


def norm01(x: np.ndarray) -> np.ndarray:
    span = x.max() - x.min()
    return (x - x.min()) / span if span > 0 else np.zeros_like(x)


def top1(f: dict, key_fn) -> dict[str, bool]:
    """``{group: label of the first grasp}`` under ``key_fn(rows) -> sort keys`` (lexsort, the
    last key primary)."""
    out = {}
    groups = f["group"]
    starts = np.r_[0, np.flatnonzero(groups[1:] != groups[:-1]) + 1, len(groups)]
    for a, b in zip(starts[:-1], starts[1:], strict=True):
        rows = {k: v[a:b] for k, v in f.items()}
        order = np.lexsort(key_fn(rows))
        out[str(groups[a])] = bool(rows["label"][order[0]])
    return out


def bootstrap(per_group: dict[str, bool], draws: int = 2000, seed: int = 0) -> tuple:
    """Mean and 95 % interval, objects resampled."""
    objs = sorted({g.split("__")[0] for g in per_group})
    of = {g: g.split("__")[0] for g in per_group}
    sums = np.array(
        [
            [sum(v for g, v in per_group.items() if of[g] == o), sum(of[g] == o for g in of)]
            for o in objs
        ],
        float,
    )
    idx = np.random.default_rng(seed).integers(0, len(objs), (draws, len(objs)))
    means = sums[idx, 0].sum(1) / sums[idx, 1].sum(1)
    return float(sums[:, 0].sum() / sums[:, 1].sum()), *np.percentile(means, [2.5, 97.5]).tolist()


def gate(r: dict, obj_tol: float, occ_tol: float, table: float = 0.003) -> np.ndarray:
    return (
        (r["table_clearance"] > table)
        & (r["object_clearance"] > -obj_tol)
        & ~(r["occluded_depth"] > occ_tol)
    )


def orders(models: list[str], ensembles: list[list[str]]) -> dict:
    """Named orders: sort-key functions over one group's rows (lexsort keys, last primary)."""
    out = {
        "as-icp (plan order)": lambda r: (r["order"],),
        "strict free, then matching error": lambda r: (r["matching_error"], ~r["collision_free"]),
    }
    for m in models:
        e = f"energy:{m}"
        out[f"{short(m)}: energy only"] = lambda r, e=e: (r[e],)
        out[f"{short(m)}: strict free, then energy"] = lambda r, e=e: (r[e], ~r["collision_free"])
        out[f"{short(m)}: strict free, then norm E + norm err (hybrid-metrics)"] = lambda r, e=e: (
            norm01(r[e]) + norm01(r["matching_error"]),
            ~r["collision_free"],
        )
    for obj_tol, occ_tol in ((0.002, 0.01), (0.005, 0.03)):
        e = f"energy:{models[0]}"
        out[
            f"{short(models[0])}: gate {obj_tol * 1e3:.0f} mm / {occ_tol * 1e3:.0f} mm, then energy"
        ] = lambda r, e=e, a=obj_tol, b=occ_tol: (r[e], ~gate(r, a, b))
    for ens in ensembles:

        def mean_norm(r, ens=ens):
            return sum(norm01(r[f"energy:{m}"]) for m in ens)

        name = " + ".join(short(m) for m in ens)
        out[f"mean of {name}: strict free, then"] = lambda r, f=mean_norm: (
            f(r),
            ~r["collision_free"],
        )
    return out


def short(model: str) -> str:
    return Path(model).stem


def naive_outcomes(run: Path, groups) -> dict[str, bool]:
    """``{group: success}`` of the naive grasp from an experiment run's shards."""
    out = {}
    for g in groups:
        p = run / "shards" / f"naive__{g}.json"
        if p.is_file():
            out[g] = bool(json.loads(p.read_text())["records"][0]["success"])
    return out


def paired(a: dict, b: dict, draws: int = 2000, seed: int = 0) -> tuple:
    """Mean of a − b over their common groups and a 95 % interval, objects resampled."""
    common = sorted(set(a) & set(b))
    objs = sorted({g.split("__")[0] for g in common})
    per = {o: [float(a[g]) - float(b[g]) for g in common if g.split("__")[0] == o] for o in objs}
    sums = np.array([[sum(v), len(v)] for v in per.values()])
    idx = np.random.default_rng(seed).integers(0, len(objs), (draws, len(objs)))
    means = sums[idx, 0].sum(1) / sums[idx, 1].sum(1)
    return float(sums[:, 0].sum() / sums[:, 1].sum()), *np.percentile(means, [2.5, 97.5]).tolist()


def against_reference(results: dict, ref: dict) -> tuple[list[str], dict]:
    """Markdown rows (header included) and a JSON-ready table of each order's top-1 with its
    interval and its paired difference from the reference order ``ref``."""
    lines = [
        "| order | top-1 | 95 % CI (objects) | − default (paired) |",
        "|---|---:|---|---|",
    ]
    table = {}
    for name, res in results.items():
        m, lo, hi = bootstrap(res)
        d = paired(res, ref)
        table[name] = {"top1": [m, lo, hi], "minus_default": list(d)}
        lines.append(
            f"| {name} | {m:.3f} | {lo:.3f}–{hi:.3f} | {d[0]:+.3f} ({d[1]:+.3f}..{d[2]:+.3f}) |"
        )
    return lines, table


def features_study_args(doc: str, argv=None) -> tuple[argparse.Namespace, dict]:
    """A study on cached pool features: ``--features`` (this script's ``features.npz``) and
    ``--out`` (created); returns the arguments and the loaded features."""
    ap = argparse.ArgumentParser(description=doc.split("\n")[0])
    ap.add_argument("--features", type=Path, required=True, help="pool_ranking.py's features")
    ap.add_argument("--out", type=Path, required=True, help="folder for the report")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    return args, dict(np.load(args.features, allow_pickle=False))


def write_report(out: Path, lines: list[str], table: dict) -> None:
    """A study's ``README.md`` (the markdown ``lines``) and ``top1.json`` (``table``) in ``out``,
    and the markdown on stdout."""
    (out / "README.md").write_text("\n".join(lines) + "\n")
    (out / "top1.json").write_text(json.dumps(table, indent=1))
    print("\n".join(lines))


def model_rows(f: dict, models: list[str], groups) -> list[str]:
    """The models table: held-out AUROC from training, AUROC on the pool, within-group AUROC
    (all candidates, and the strict check's collision-free ones)."""
    from steingrasp.ebm.files import read_config
    from steingrasp.ebm.train import auroc

    free, lab, g = f["collision_free"], f["label"], f["group"]
    lines = [
        "| model | variant | trained on | held-out AUROC (training) | pool AUROC | "
        "within-group | within-group, collision-free |",
        "|---|---|---|---:|---:|---:|---:|",
    ]
    for m in models:
        cfg = read_config(m)[1]
        e = -f[f"energy:{m}"]
        within = np.nanmean([auroc(e[g == x], lab[g == x]) for x in groups])
        within_free = np.nanmean([auroc(e[(g == x) & free], lab[(g == x) & free]) for x in groups])
        data = cfg.get("data", [])
        data = ", ".join(Path(d).name for d in ([data] if isinstance(data, str) else data))
        lines.append(
            f"| {short(m)} | {cfg.get('variant', '?')} | {data} | "
            f"{cfg.get('final', {}).get('val_auroc', float('nan')):.3f} | {auroc(e, lab):.3f} | "
            f"{within:.3f} | {within_free:.3f} |"
        )
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pool", type=Path, required=True, help="folder of labelled pool shards")
    ap.add_argument("--models", default="", help="comma-separated models (names or paths)")
    ap.add_argument("--ensembles", default="", help="ensembles of model indices, e.g. 0+2,0+1+2")
    ap.add_argument("--naive", type=Path, default=None, help="experiment run with naive shards")
    ap.add_argument("--out", type=Path, required=True, help="folder for features and report")
    args = ap.parse_args(argv)
    models = [m for m in args.models.split(",") if m]
    ensembles = [[models[int(i)] for i in e.split("+")] for e in args.ensembles.split(",") if e]
    args.out.mkdir(parents=True, exist_ok=True)
    f = features(args.pool, models, args.out / "features.npz")
    labels_by_group: dict[str, bool] = {}
    for g, y in zip(f["group"], f["label"], strict=True):
        labels_by_group[str(g)] = labels_by_group.get(str(g), False) or bool(y)
    per_order = {"pool holds a holding grasp (ceiling)": labels_by_group}
    per_order.update({name: top1(f, fn) for name, fn in orders(models, ensembles).items()})
    if args.naive:
        naive = naive_outcomes(args.naive, labels_by_group)
        if len(naive) == len(labels_by_group):
            per_order["naive top-down grasp (experiment)"] = naive
    groups = len(labels_by_group)
    objs = len({g.split("__")[0] for g in labels_by_group})
    lines = [
        "# Final orders of AS-ICP's pool, measured on labelled pools",
        "",
        f"`{args.pool}`: {groups} groups of {objs} objects, every one of the 224 AS-ICP "
        "candidates (planner seed 0) lift-and-shaken. Made by `python "
        "studies/pool_ranking.py " + " ".join(argv or sys.argv[1:]) + "`.",
        "",
        "## Models",
        "",
    ] + model_rows(f, models, list(labels_by_group))
    lines += [
        "",
        "## Top-1 success of each order",
        "",
        "| order | top-1 | 95 % CI (objects) | − as-icp | − naive |",
        "|---|---:|---|---|---|",
    ]
    ref = per_order["as-icp (plan order)"]
    naive = per_order.get("naive top-down grasp (experiment)")
    table = {}
    for name, res in per_order.items():
        m, lo, hi = bootstrap(res)
        d = paired(res, ref)
        dn = paired(res, naive) if naive else None
        table[name] = {
            "top1": [m, lo, hi],
            "minus_as_icp": list(d),
            "minus_naive": list(dn) if dn else None,
        }
        fmt_d = f"{d[0]:+.3f} ({d[1]:+.3f}..{d[2]:+.3f})"
        fmt_n = f"{dn[0]:+.3f} ({dn[1]:+.3f}..{dn[2]:+.3f})" if dn else "–"
        lines.append(f"| {name} | {m:.3f} | {lo:.3f}–{hi:.3f} | {fmt_d} | {fmt_n} |")
    (args.out / "README.md").write_text("\n".join(lines) + "\n")
    (args.out / "top1.json").write_text(json.dumps(table, indent=1))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
