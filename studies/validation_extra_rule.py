"""The rule of ``reports/validation_extra/RULE.md``: order candidates and a retrained model against
the default on new validation objects (``household-validation-extra``), picked on X1 and confirmed
on X2.

``--run`` holds naive and D (``as-icp+proposals+ebm`` from the released checkout);
``--candidate NAME=RUN`` each candidate's run (the same method name, from its trial checkout).
X1 is the supplement's objects 0–34 of each category, X2 its objects 35–49 (the object's
index minus the split's 50 per category). Usage (from the repository root)::

    python studies/validation_extra_rule.py --run reports/validation_extra/runs \\
        --candidate C1=reports/validation_extra/runs_c1_jx2 \\
        --candidate C2=reports/validation_extra/runs_c2_three \\
        --candidate C3=reports/validation_extra/runs_c3_enclosing \\
        --candidate M1=reports/validation_extra/runs_m1_view1 \\
        --candidate M2=reports/validation_extra/runs_m2_view1 \\
        --f-top1 reports/validation_extra/F/top1.json --out reports/validation_extra

``--f-top1`` applies the addendum's F clause to M1 and M2. ``--supplement validation-extra2``
applies the same rule to the second supplement (``reports/validation_extra2/RULE.md``: Y1 its
objects 0–34, Y2 its objects 35–49)::

    python studies/validation_extra_rule.py --supplement validation-extra2 \\
        --run reports/validation_extra2/runs \\
        --candidate E1=reports/validation_extra2/runs_e1_middle02 \\
        --candidate E2=reports/validation_extra2/runs_e2_middle03 --out reports/validation_extra2
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from steingrasp.experiment.categories import object_categories
from steingrasp.experiment.split_report import cluster_bootstrap, load_run
from steingrasp.objects.household.categories import parse
from steingrasp.objects.household.extra import EXTRA_PARTS, EXTRA_PER_CATEGORY
from steingrasp.objects.household.split import PER_CATEGORY

METHOD = "as-icp+proposals+ebm"
#: Supplement indices (object index minus PER_CATEGORY) of X1; X2 is the rest.
X1_LAST = 34
PICK_MARGIN, CATEGORY_SLACK = 0.01, 0.02
#: The addendum's candidates need F (``studies/pool_models.py``'s ``top1.json`` on the frozen
#: validation pools) at most this far below D's: their pooled orders' names there.
F_TOLERANCE = 0.02
R, J, V1 = "household_props_hard_v3_s1", "joint_props_hard_v3_s1", "joint_view1_props_hard_v3_s1"
F_ORDERS = {"D": f"{R} + {J}", "M1": f"{R} + {V1}", "M2": f"{R} + {J} + {V1}"}


def rates_of(run: Path) -> tuple[dict, dict]:
    """``({method: {group: rate}}, {group: object})``: each group's success averaged over all
    the seeds its shard holds (X1's groups one, X2's two); ValueError without task shards."""
    shards, _ = load_run(run)
    if not shards:
        raise ValueError(f"{run}: no task shards")
    rates: dict = {}
    obj = {}
    for s in shards:
        if s["records"]:
            rates.setdefault(s["method"], {})[s["group_name"]] = float(
                np.mean([r["success"] for r in s["records"]])
            )
            obj[s["group_name"]] = s["object"]
    return rates, obj


#: The two sets' names, by supplement (the first part, the second part).
SET_NAMES = {"validation-extra": ("X1", "X2"), "validation-extra2": ("Y1", "Y2")}


def part_of(obj: str, supplement: str) -> str:
    """``"X1"`` or ``"X2"``, the first or second set of ``supplement`` (shown as the second
    supplement's ``Y1``/``Y2`` where that is the one)."""
    start = PER_CATEGORY + EXTRA_PARTS[supplement] * EXTRA_PER_CATEGORY
    return "X1" if parse(obj)[1] - start <= X1_LAST else "X2"


def summary(col: dict, ref: dict, naive: dict, groups: list, obj: dict) -> dict:
    """Mean, interval, paired difference from ``ref``, per category and worst shortfall."""
    cats = object_categories({obj[g] for g in groups})
    per_cat = {}
    for c in sorted(set(cats.values())):
        gs = [g for g in groups if cats[obj[g]] == c]
        per_cat[c] = {
            "mean": float(np.mean([col[g] for g in gs])),
            "naive": float(np.mean([naive[g] for g in gs])),
        }
    diff = {g: col[g] - ref[g] for g in groups}
    return {
        "groups": len(groups),
        "mean": float(np.mean([col[g] for g in groups])),
        "ci": cluster_bootstrap({g: col[g] for g in groups}, obj),
        "minus_d": [float(np.mean(list(diff.values()))), *cluster_bootstrap(diff, obj)],
        "categories": per_cat,
        "worst_shortfall": max(v["naive"] - v["mean"] for v in per_cat.values()),
    }


def score(run: Path, candidates: dict[str, Path], supplement: str) -> dict:
    r, obj = rates_of(run)
    cols = {"naive": r["naive"], "D": r[METHOD]}
    for name, path in candidates.items():
        cols[name] = rates_of(path)[0][METHOD]
    out: dict = {"X1": {}, "X2": {}, "all": {}}
    for part in ("X1", "X2"):
        for name, col in cols.items():
            groups = sorted(
                g
                for g in set(col) & set(cols["D"]) & set(cols["naive"])
                if part_of(obj[g], supplement) == part
            )
            if groups:
                out[part][name] = summary(col, cols["D"], cols["naive"], groups, obj)
    for name, col in cols.items():
        groups = sorted(set(col) & set(cols["D"]) & set(cols["naive"]))
        parts = {part_of(obj[g], supplement) for g in groups}
        if parts == {"X1", "X2"}:
            out["all"][name] = summary(col, cols["D"], cols["naive"], groups, obj)
    return out


def f_eligible(f_table: dict, names: list[str]) -> tuple[list[str], list[str]]:
    """The addendum's F clause: ``(eligible names, report lines)``; names without an F order
    (C1-C3, whose rule has no F clause) pass."""
    d = f_table[F_ORDERS["D"]]["top1"][0]
    keep, lines = [], []
    for n in names:
        if n not in F_ORDERS:
            keep.append(n)
            continue
        f = f_table[F_ORDERS[n]]["top1"][0]
        ok = f >= d - F_TOLERANCE - 1e-12
        lines.append(
            f"- {n}: F {f:.3f} against D's {d:.3f}: {'eligible' if ok else 'not eligible'}."
        )
        if ok:
            keep.append(n)
    return keep, lines


def pick(res: dict, names: list[str]) -> tuple[str | None, list[str]]:
    """Rule 1 on X1."""
    if not names:
        return None, ["**None picked** (no eligible candidate): D stays."]
    x1 = res["X1"]
    d = x1["D"]
    best = max(names, key=lambda n: x1[n]["mean"])
    c = x1[best]
    ok_mean = c["mean"] - d["mean"] >= PICK_MARGIN - 1e-12
    ok_cat = c["worst_shortfall"] <= d["worst_shortfall"] + CATEGORY_SLACK + 1e-12
    line = (
        f"Best on X1: **{best}**, {c['mean']:.3f} against D's {d['mean']:.3f} "
        f"({c['minus_d'][0] * 100:+.1f}, "
        f"{c['minus_d'][1] * 100:+.1f}..{c['minus_d'][2] * 100:+.1f}); "
        f"worst category − naive {-c['worst_shortfall']:+.3f} (D {-d['worst_shortfall']:+.3f})."
    )
    if ok_mean and ok_cat:
        return best, [line, "", f"**Picked: {best}** (rule 1)."]
    why = "gains less than 1 point" if not ok_mean else "its worst category is too low"
    return None, [line, "", f"**None picked** ({best} {why}): D stays."]


def confirm(res: dict, name: str) -> tuple[bool, list[str]]:
    """Rule 2 on X2 and X1 with X2."""
    x2, both = res["X2"].get(name), res["all"].get(name)
    if x2 is None or both is None:
        return False, [f"{name} has no X2 trials yet: not confirmed."]
    ok = (
        x2["minus_d"][0] > 0
        and both["minus_d"][1] > 0
        and x2["worst_shortfall"] <= res["X2"]["D"]["worst_shortfall"] + CATEGORY_SLACK + 1e-12
    )
    return ok, [
        f"On X2, {name} − D {x2['minus_d'][0] * 100:+.1f} ({x2['minus_d'][1] * 100:+.1f}.."
        f"{x2['minus_d'][2] * 100:+.1f}); over X1 and X2 {both['minus_d'][0] * 100:+.1f} "
        f"({both['minus_d'][1] * 100:+.1f}..{both['minus_d'][2] * 100:+.1f}); worst X2 category "
        f"− naive {-x2['worst_shortfall']:+.3f} (D {-res['X2']['D']['worst_shortfall']:+.3f}).",
        "",
        f"**{name} is {'adopted' if ok else 'not adopted'}** (rule 2).",
    ]


def table(part: dict, title: str) -> list[str]:
    cats = sorted(next(iter(part.values()))["categories"])
    lines = [
        f"## {title}",
        "",
        "| order | groups | mean | 95 % | − D (paired) | worst category − naive | "
        + " | ".join(cats)
        + " |",
        "|---|---:|---:|---|---|---:|" + "---:|" * len(cats),
    ]
    for name, s in part.items():
        d, lo, hi = s["minus_d"]
        cells = " | ".join(f"{s['categories'][c]['mean']:.3f}" for c in cats)
        lines.append(
            f"| {name} | {s['groups']} | {s['mean']:.3f} | {s['ci'][0]:.3f}–{s['ci'][1]:.3f} | "
            f"{d * 100:+.1f} ({lo * 100:+.1f}..{hi * 100:+.1f}) | "
            f"{-s['worst_shortfall']:+.3f} | {cells} |"
        )
    return [*lines, ""]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--run", type=Path, required=True)
    ap.add_argument("--candidate", action="append", default=[], help="NAME=RUN")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--f-top1", type=Path, help="pool_models.py's top1.json on F (addendum)")
    ap.add_argument("--supplement", choices=sorted(SET_NAMES), default="validation-extra")
    args = ap.parse_args(argv)
    try:
        cands = dict(c.split("=", 1) for c in args.candidate)
        res = score(args.run, {k: Path(v) for k, v in cands.items()}, args.supplement)
    except (OSError, ValueError, KeyError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    names, f_lines = list(cands), []
    if args.f_top1:
        names, f_lines = f_eligible(json.loads(args.f_top1.read_text()), names)
    picked, lines = pick(res, names)
    res["picked"] = picked
    text = [
        "# Order candidates on new validation objects (the rule applied)",
        "",
        f"Made by `python studies/validation_extra_rule.py {' '.join(argv or sys.argv[1:])}`. "
        "The rule: [RULE.md](RULE.md). Success of the top grasp per group (X2: the mean of seeds 0 "
        "and 1); intervals 95 % bootstrap over objects.",
        "",
        *table(res["X1"], "X1: supplement objects 0–34 per category, seed 0"),
        "### Rule 1",
        "",
        *f_lines,
        *([""] if f_lines else []),
        *lines,
        "",
    ]
    if picked and res["X2"]:
        res["adopted"], conf = confirm(res, picked)
        text += [
            *table(res["X2"], "X2: supplement objects 35–49, seeds 0 and 1"),
            "### Rule 2",
            "",
            *conf,
            "",
        ]
    first, second = SET_NAMES[args.supplement]
    res["sets"] = {"X1": first, "X2": second, "supplement": f"household-{args.supplement}"}
    shown = "\n".join(text).replace("X1", first).replace("X2", second)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "choice.json").write_text(json.dumps(res, indent=1))
    (args.out / "CHOICE.md").write_text(shown)
    print(shown)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
