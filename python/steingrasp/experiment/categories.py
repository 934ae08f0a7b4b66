"""Per-category figures of a run on the household split (``docs/splits.md``, "The household
split"): each method's mean group success per object category with its interval, and each
method's paired difference from the naive grasp there.

Issue 26 asks that the default never lose to the naive grasp by more than 5 points on a
held-out category; this is the table that shows it. Intervals are the report's cluster
bootstrap over objects (:func:`~steingrasp.experiment.split_report.cluster_bootstrap`).
"""

from __future__ import annotations

import collections


def object_categories(objects) -> dict[str, str]:
    """``{object: category}`` of the household-split objects among ``objects`` (others left
    out; an empty dict without any)."""
    objects = [o for o in objects if o.startswith(("hh_", "rs_"))]
    if not objects:
        return {}
    from ..objects.household.extra import household_records

    members = household_records()
    return {o: members[o]["category"] for o in objects if o in members}


def summarise_categories(rates: dict, obj: dict, methods: list[str], bootstrap) -> dict:
    """``{category: {"groups", "objects", "methods": {m: {"mean", "ci"}}, "minus_naive":
    {m: {"mean", "ci"}}}}`` over the groups of ``rates`` (``{method: {group: rate}}``) whose
    object (``obj``) is of the household split; ``bootstrap(values, obj)`` gives an interval."""
    groups = sorted(next(iter(rates.values()), {}))
    category = object_categories({obj[g] for g in groups})
    by_cat = collections.defaultdict(list)
    for g in groups:
        if obj[g] in category:
            by_cat[category[obj[g]]].append(g)
    out = {}
    for cat, gs in sorted(by_cat.items()):
        row = {"groups": len(gs), "objects": len({obj[g] for g in gs}), "methods": {}}
        for m in methods:
            sub = {g: rates[m][g] for g in gs}
            row["methods"][m] = {"mean": sum(sub.values()) / len(sub), "ci": bootstrap(sub, obj)}
        if "naive" in rates:
            row["minus_naive"] = {}
            for m in methods:
                if m == "naive":
                    continue
                d = {g: rates[m][g] - rates["naive"][g] for g in gs}
                row["minus_naive"][m] = {"mean": sum(d.values()) / len(d), "ci": bootstrap(d, obj)}
        out[cat] = row
    return out


def categories_table(categories: dict, methods: list[str], fmt, ci) -> list[str]:
    """The markdown table of :func:`summarise_categories` (no lines without categories)."""
    if not categories:
        return []
    others = [m for m in methods if m != "naive"]
    with_naive = all("minus_naive" in row for row in categories.values())
    head = "| category | groups | objects | " + " | ".join(methods)
    rule = "|---|---:|---:|" + "---:|" * len(methods)
    if with_naive:
        head += " | " + " | ".join(f"{m} − naive | 95 %" for m in others)
        rule += "---:|---:|" * len(others)
    lines = ["", "## By household category", "", head + " |", rule]
    for cat, row in categories.items():
        cells = " | ".join(fmt(row["methods"][m]["mean"]) for m in methods)
        if with_naive:
            diffs = [row["minus_naive"][m] for m in others]
            cells += " | " + " | ".join(f"{d['mean']:+.3f} | {ci(d['ci'])}" for d in diffs)
        lines.append(f"| {cat} | {row['groups']} | {row['objects']} | {cells} |")
    return lines
