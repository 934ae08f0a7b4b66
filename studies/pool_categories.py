"""Per household category, how well each energy model orders labelled validation pools.

Issue 26, item 3: "report AUROC and top-1 on validation per category". For each model and
each category of the household split among the pools' objects: the AUROC of the model's
energy against the labels over every candidate of the category, the mean within-group AUROC
among the strict check's collision-free candidates (the ones the default's order ranks by
energy), and the top-1 success of the default's pooled order (collision-free first, then the
model's min-max normalised energy; AS-ICP's 224 grasps and the heuristic proposals of each
group), with a 95 % bootstrap interval over objects; and the ceiling (a pool that holds a
holding grasp at all). Usage (from ``studies/``)::

    python pool_categories.py --asicp-pool ../data/household_validation \\
        --proposal-pool ../data/household_validation_proposals \\
        --models frozen_hard_v3_s1,household_hard_v3_s1 --out ../reports/household_choice/pools
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from pool_proposals import merged
from pool_ranking import bootstrap, features, norm01, short, top1
from steingrasp.ebm.train import auroc
from steingrasp.experiment.categories import object_categories


def order_keys(model: str):
    """The default's pooled order under one model (``np.lexsort`` keys, last primary)."""
    return lambda r: (norm01(r[f"energy:{model}"]), ~r["collision_free"])


def category_rows(f: dict, model: str, cats: dict[str, str]) -> dict[str, dict]:
    """``{category: {"auroc", "within_free", "top1": (mean, lo, hi)}}`` of one model, with
    "all" over every category."""
    obj = np.array([cats.get(str(o), "") for o in f["object"]])
    e, lab, free, grp = -f[f"energy:{model}"], f["label"], f["collision_free"], f["group"]
    first = top1(f, order_keys(model))
    out = {}
    for cat in [*sorted(set(obj) - {""}), "all"]:
        rows = obj != "" if cat == "all" else obj == cat
        groups = sorted(set(grp[rows]))
        within = [auroc(e[(grp == g) & free], lab[(grp == g) & free]) for g in groups]
        out[cat] = {
            "auroc": float(auroc(e[rows], lab[rows])),
            "within_free": float(np.nanmean(within)) if within else float("nan"),
            "top1": bootstrap({g: first[g] for g in groups}),
            "groups": len(groups),
        }
    return out


def ceiling(f: dict, cats: dict[str, str]) -> dict[str, float]:
    """``{category: share of groups whose pool holds a holding grasp}`` (and "all")."""
    held: dict[str, bool] = {}
    for g, y in zip(f["group"], f["label"], strict=True):
        held[str(g)] = held.get(str(g), False) or bool(y)
    cat_of = {g: cats.get(g.split("__")[0], "") for g in held}
    out = {
        c: float(np.mean([held[g] for g in held if cat_of[g] == c]))
        for c in set(cat_of.values()) - {""}
    }
    out["all"] = float(np.mean([held[g] for g in held if cat_of[g]]))
    return out


def report(table: dict, ceil: dict, models: list[str], command: str, n_groups: int) -> list[str]:
    """The markdown report: one table per measure, categories as rows, models as columns."""
    cats = list(next(iter(table.values())))
    names = [short(m) for m in models]
    lines = [
        "# Energy models per household category, on labelled validation pools",
        "",
        f"Made by `python studies/pool_categories.py {command}`; {n_groups} groups. Top-1: the "
        "default's pooled order (AS-ICP's 224 and the proposals; collision-free first, then "
        "the model's normalised energy), 95 % interval over objects.",
        "",
    ]
    for key, title in (
        ("top1", "Top-1 success of the pooled order"),
        ("auroc", "AUROC over every candidate"),
        ("within_free", "Within-group AUROC, collision-free candidates"),
    ):
        lines += [f"## {title}", "", "| category | groups | " + " | ".join(names) + " |"]
        lines.append("|---|---:|" + "---:|" * len(names))
        if key == "top1":
            lines[-2] = lines[-2][:-2] + " | ceiling |"
            lines[-1] += "---:|"
        for c in cats:
            cells = []
            for m in models:
                v = table[m][c][key]
                cells.append(f"{v[0]:.3f} ({v[1]:.2f}–{v[2]:.2f})" if key == "top1" else f"{v:.3f}")
            extra = f" | {ceil[c]:.3f}" if key == "top1" else ""
            lines.append(
                f"| {c} | {table[models[0]][c]['groups']} | " + " | ".join(cells) + extra + " |"
            )
        lines.append("")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--asicp-pool", type=Path, required=True)
    ap.add_argument("--proposal-pool", type=Path, required=True)
    ap.add_argument("--models", required=True, help="comma-separated models (names or paths)")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    models = [m for m in args.models.split(",") if m]
    args.out.mkdir(parents=True, exist_ok=True)
    a = features(args.asicp_pool, models, args.out / "features_asicp.npz")
    p = features(args.proposal_pool, models, args.out / "features_proposals.npz")
    f = merged(a, p)
    cats = object_categories(sorted({str(o) for o in f["object"]}))
    if not cats:
        print("error: no household-split objects in these pools", file=sys.stderr)
        return 1
    table = {m: category_rows(f, m, cats) for m in models}
    ceil = ceiling(f, cats)
    lines = report(table, ceil, models, " ".join(argv or sys.argv[1:]), len(set(f["group"])))
    (args.out / "README.md").write_text("\n".join(lines))
    (args.out / "categories.json").write_text(
        json.dumps({"models": table, "ceiling": ceil}, indent=1)
    )
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
