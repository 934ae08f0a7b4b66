"""The rule of ``reports/model_choice_v2/RULE.md``: the Franka default's model among R (the
released one), J and E, from the online runs on N and the offline scores on F.

``--run`` holds naive, R (``as-icp+proposals+ebm``) and J
(``as-icp+proposals+ebm:joint_props_hard_v3_s1``); ``--run-e`` holds E (the default's method
from a checkout whose ``PROPOSAL_POOL_MODELS`` is both models); ``--pools`` is
``studies/pool_models.py``'s ``top1.json`` on F. Usage (from the repository root)::

    python studies/model_choice_v2.py --run reports/model_choice_v2/runs_n \\
        --run-e reports/model_choice_v2/runs_n_e --pools reports/model_choice_v2/F/top1.json \\
        --out reports/model_choice_v2
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from naive_gate_confirm import rates as rates_of
from steingrasp.experiment.categories import object_categories
from steingrasp.experiment.split_report import cluster_bootstrap

R, J = "household_props_hard_v3_s1", "joint_props_hard_v3_s1"
#: Candidate: (its method in its run, its ensemble's name in the pools' table, models).
CANDIDATES = {
    "R": ("as-icp+proposals+ebm", R, 1),
    "J": (f"as-icp+proposals+ebm:{J}", J, 1),
    "E": ("as-icp+proposals+ebm", f"{R} + {J}", 2),
}
F_TOLERANCE, TIE, CATEGORY_TOLERANCE = 0.02, 0.005, 0.05


def score(run: Path, run_e: Path, pools: dict) -> dict:
    """Per candidate: N's mean, categories, paired difference from R, F, the N-and-F mean."""
    r, obj = rates_of(run)
    e, _ = rates_of(run_e)
    cols = {"naive": r["naive"], "R": r[CANDIDATES["R"][0]], "J": r[CANDIDATES["J"][0]]}
    cols["E"] = e[CANDIDATES["E"][0]]
    groups = sorted(set.intersection(*(set(v) for v in cols.values())))
    cats = object_categories({obj[g] for g in groups})
    n_f = 212
    out = {"groups": len(groups), "objects": len({obj[g] for g in groups}), "candidates": {}}
    naive_cat = {}
    for c in sorted(set(cats.values())):
        naive_cat[c] = float(np.mean([cols["naive"][g] for g in groups if cats[obj[g]] == c]))
    out["naive"] = {"mean": float(np.mean([cols["naive"][g] for g in groups])), **naive_cat}
    for name, (_, pool_name, n_models) in CANDIDATES.items():
        x = cols[name]
        diff = {g: x[g] - cols["R"][g] for g in groups}
        per_cat = {
            c: float(np.mean([x[g] for g in groups if cats[obj[g]] == c])) for c in naive_cat
        }
        f = float(pools[pool_name]["top1"][0])
        n_mean = float(np.mean([x[g] for g in groups]))
        out["candidates"][name] = {
            "n_mean": n_mean,
            "n_ci": cluster_bootstrap({g: x[g] for g in groups}, obj),
            "minus_r": [float(np.mean(list(diff.values()))), *cluster_bootstrap(diff, obj)],
            "categories": per_cat,
            "worst_shortfall": max(naive_cat[c] - per_cat[c] for c in naive_cat),
            "f": f,
            "nf_mean": (n_mean * len(groups) + f * n_f) / (len(groups) + n_f),
            "models": n_models,
        }
    return out


def choose(res: dict) -> tuple[str, list[str]]:
    """Rules 1–5 of RULE.md: ``(chosen, reasons)``."""
    cand = res["candidates"]
    f_r = cand["R"]["f"]
    lines = []
    adopted = []
    for name in ("J", "E"):
        c = cand[name]
        eligible = c["f"] >= f_r - F_TOLERANCE - 1e-12
        ok = eligible and c["minus_r"][1] > 0
        lines.append(
            f"- {name}: F {c['f']:.3f} ({'eligible' if eligible else 'not eligible'}); "
            f"− R on N {c['minus_r'][0] * 100:+.1f} ({c['minus_r'][1] * 100:+.1f}.."
            f"{c['minus_r'][2] * 100:+.1f}): {'adopted' if ok else 'not adopted'}."
        )
        if ok:
            adopted.append(name)
    if not adopted:
        return "R", [*lines, "", "**None is adopted: R stays.**"]
    meets = [a for a in adopted if cand[a]["worst_shortfall"] <= CATEGORY_TOLERANCE + 1e-12]
    pool = meets or adopted
    best = max(pool, key=lambda a: cand[a]["nf_mean"])
    close = [a for a in pool if cand[best]["nf_mean"] - cand[a]["nf_mean"] <= TIE]
    chosen = min(close, key=lambda a: (cand[a]["models"], -cand[a]["nf_mean"]))
    return chosen, [*lines, "", f"**Chosen: {chosen}.**"]


def render(res: dict, chosen_lines: list[str], command: str) -> str:
    cats = [c for c in res["naive"] if c != "mean"]
    lines = [
        "# The Franka default's model, chosen again (the rule applied)",
        "",
        f"Made by `python studies/model_choice_v2.py {command}`; N: {res['groups']} groups of "
        f"{res['objects']} objects, seed 0; F: 212 pool groups. The rule: [RULE.md](RULE.md).",
        "",
        "| candidate | N | 95 % | − R on N (paired) | F | N and F | worst category − naive | "
        + " | ".join(cats)
        + " |",
        "|---|---:|---|---|---:|---:|---:|" + "---:|" * len(cats),
    ]
    for name, c in res["candidates"].items():
        d, lo, hi = c["minus_r"]
        cells = " | ".join(f"{c['categories'][k]:.3f}" for k in cats)
        lines.append(
            f"| {name} | {c['n_mean']:.3f} | {c['n_ci'][0]:.3f}–{c['n_ci'][1]:.3f} | "
            f"{d * 100:+.1f} ({lo * 100:+.1f}..{hi * 100:+.1f}) | {c['f']:.3f} | "
            f"{c['nf_mean']:.3f} | {-c['worst_shortfall']:+.3f} | {cells} |"
        )
    n = res["naive"]
    lines.append(
        f"| naive | {n['mean']:.3f} | | | | | | " + " | ".join(f"{n[k]:.3f}" for k in cats) + " |"
    )
    return "\n".join([*lines, "", *chosen_lines, ""])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--run", type=Path, required=True)
    ap.add_argument("--run-e", type=Path, required=True)
    ap.add_argument("--pools", type=Path, required=True)
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    try:
        res = score(args.run, args.run_e, json.loads(args.pools.read_text()))
    except (OSError, ValueError, KeyError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    chosen, reasons = choose(res)
    res["chosen"] = chosen
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "choice.json").write_text(json.dumps(res, indent=1))
    text = render(res, reasons, " ".join(argv or sys.argv[1:]))
    (args.out / "CHOICE.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
