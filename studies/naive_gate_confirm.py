"""Rule 3 of ``reports/naive_gate/RULE.md``: the gated default against the default and the
naive grasp, online, on groups no choice has seen, per household category.

``RUN`` holds ``naive`` and the default (a checkout of the released default); ``GATED`` the
default from a checkout whose ``NAIVE_GATE`` is the chosen margin (the same groups and seeds).
The gate is adopted if its worst-category shortfall against naive is smaller than the
default's and its mean is at least the default's minus 1 point (paired, per group). Usage (from
the repository root)::

    python studies/naive_gate_confirm.py reports/naive_gate/runs_h2 \\
        reports/naive_gate/runs_h2_gated --out reports/naive_gate
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from steingrasp.experiment.categories import object_categories
from steingrasp.experiment.split_report import cluster_bootstrap, complete_rates, load_run
from steingrasp.methods import DEFAULT_METHOD

#: Rule 3: the most the gate may cost in mean, as a share.
MEAN_TOLERANCE = 0.01


def rates(run: Path) -> tuple[dict, dict]:
    """``({method: {group: rate}}, {group: object})`` over the groups every method of the run
    finished; ValueError for a folder without task shards."""
    shards, _ = load_run(run)
    if not shards:
        raise ValueError(f"{run}: no task shards")
    r, obj, _ = complete_rates(shards)
    return r, obj


def confirm(run: Path, gated_run: Path) -> dict:
    """Per category and overall: naive, default and gated means; worst shortfalls; the paired
    gated − default difference with its interval; the verdict of rule 3."""
    r, obj = rates(run)
    g, _ = rates(gated_run)
    groups = sorted(set(r["naive"]) & set(r[DEFAULT_METHOD]) & set(g[DEFAULT_METHOD]))
    cols = {"naive": r["naive"], "default": r[DEFAULT_METHOD], "gated": g[DEFAULT_METHOD]}
    cats = object_categories({obj[k] for k in groups})
    table = {}
    for c in sorted(set(cats.values())):
        gs = [k for k in groups if cats.get(obj[k]) == c]
        table[c] = {m: float(np.mean([v[k] for k in gs])) for m, v in cols.items()}
    shortfall = {m: max(t["naive"] - t[m] for t in table.values()) for m in ("default", "gated")}
    diff = {k: cols["gated"][k] - cols["default"][k] for k in groups}
    means = {m: float(np.mean([v[k] for k in groups])) for m, v in cols.items()}
    mean_diff = float(np.mean(list(diff.values())))
    adopted = shortfall["gated"] < shortfall["default"] and mean_diff >= -MEAN_TOLERANCE
    return {
        "groups": len(groups),
        "objects": len({obj[k] for k in groups}),
        "means": means,
        "categories": table,
        "worst_shortfall": shortfall,
        "gated_minus_default": [mean_diff, *cluster_bootstrap(diff, obj)],
        "adopted": bool(adopted),
    }


def render(res: dict, command: str) -> str:
    d, lo, hi = res["gated_minus_default"]
    lines = [
        "# The naive-grasp gate, confirmed online (rule 3)",
        "",
        f"Made by `python studies/naive_gate_confirm.py {command}`; {res['groups']} groups of "
        f"{res['objects']} objects, seed 0. The rule: [RULE.md](RULE.md).",
        "",
        "| category | naive | default | gated | default − naive | gated − naive |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for c, t in res["categories"].items():
        lines.append(
            f"| {c} | {t['naive']:.3f} | {t['default']:.3f} | {t['gated']:.3f} | "
            f"{t['default'] - t['naive']:+.3f} | {t['gated'] - t['naive']:+.3f} |"
        )
    m = res["means"]
    lines += [
        f"| all | {m['naive']:.3f} | {m['default']:.3f} | {m['gated']:.3f} | "
        f"{m['default'] - m['naive']:+.3f} | {m['gated'] - m['naive']:+.3f} |",
        "",
        f"Gated − default, paired per group: {d * 100:+.1f} points "
        f"({lo * 100:+.1f}..{hi * 100:+.1f}, 95 % over objects). Worst category below naive: "
        f"default {res['worst_shortfall']['default'] * 100:.1f} points, gated "
        f"{res['worst_shortfall']['gated'] * 100:.1f}.",
        "",
        f"**{'Adopted' if res['adopted'] else 'Not adopted'}** by rule 3.",
        "",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run", type=Path, help="run with naive and the released default")
    ap.add_argument("gated", type=Path, help="run of the gated default, the same groups")
    ap.add_argument("--out", type=Path, required=True, help="folder for confirm.json, CONFIRM.md")
    args = ap.parse_args(argv)
    try:
        res = confirm(args.run, args.gated)
    except (OSError, ValueError, KeyError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "confirm.json").write_text(json.dumps(res, indent=1))
    text = render(res, " ".join(argv or sys.argv[1:]))
    (args.out / "CONFIRM.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
