"""The rule of ``reports/naive_gate/RULE.md``: a margin for the naive-grasp gate, chosen from
the rows of two ``naive_gate.py`` studies, **H** (household validation categories) and **V**
(the frozen validation split).

1. Eligible: margins whose mean on V is at most 1 point below the ungated default's (δ = −∞).
2. Among them, those keeping every household category of H at least naive − 0.05; the highest
   mean over H and V wins. If none keeps every category, the smallest worst-category shortfall
   on H (ties: the higher mean over H and V).

Usage (from ``studies/``)::

    python naive_gate_rule.py --household ../reports/naive_gate/H \\
        --frozen ../reports/naive_gate/V --out ../reports/naive_gate
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from naive_gate import DELTAS, gated, score

#: Rule 1: the most the gate may cost on V, as a share.
V_TOLERANCE = 0.01
#: Rule 2: the most a household category may lie below the naive grasp, as a share.
CATEGORY_TOLERANCE = 0.05


def choose(h_rows: list[dict], v_rows: list[dict]) -> tuple[str, dict]:
    """``(chosen margin, per-margin table)`` under the rule of the module docstring."""
    h_table = score(h_rows)
    v_base = float(np.mean(list(gated(v_rows, -np.inf).values())))
    table = {}
    for d in DELTAS:
        v_mean = float(np.mean(list(gated(v_rows, d).values())))
        both = list(gated(h_rows, d).values()) + list(gated(v_rows, d).values())
        table[str(d)] = {
            "h_mean": h_table[str(d)]["mean"],
            "v_mean": v_mean,
            "both_mean": float(np.mean(both)),
            "worst_shortfall": h_table[str(d)]["worst_shortfall"],
            "categories": h_table[str(d)]["categories"],
            "naive_picked_h": h_table[str(d)]["naive_picked"],
            "eligible": v_mean >= v_base - V_TOLERANCE - 1e-12,
        }
    eligible = [d for d, r in table.items() if r["eligible"]]
    keep = [d for d in eligible if table[d]["worst_shortfall"] <= CATEGORY_TOLERANCE + 1e-12]
    if keep:
        chosen = max(keep, key=lambda d: (table[d]["both_mean"], -DELTAS.index(float(d))))
    else:
        chosen = min(eligible, key=lambda d: (table[d]["worst_shortfall"], -table[d]["both_mean"]))
    return chosen, table


def render(chosen: str, table: dict, command: str, counts: dict) -> str:
    cats = sorted(next(iter(table.values()))["categories"])
    lines = [
        "# The naive-grasp gate under the released default's model: the rule applied",
        "",
        f"Made by `python studies/naive_gate_rule.py {command}` ({counts}); the rule: "
        "[RULE.md](RULE.md). Success of the seed-0 top grasp; H's categories against naive.",
        "",
        "| δ | eligible (V) | V | H | H and V | worst H category − naive | naive picked (H) | "
        + " | ".join(cats)
        + " |",
        "|---|---|---:|---:|---:|---:|---:|" + "---:|" * len(cats),
    ]
    for d, r in table.items():
        cells = " | ".join(f"{r['categories'][c]['gate']:.3f}" for c in cats)
        lines.append(
            f"| {d} | {'yes' if r['eligible'] else 'no'} | {r['v_mean']:.3f} | {r['h_mean']:.3f} "
            f"| {r['both_mean']:.3f} | {-r['worst_shortfall']:+.3f} | {r['naive_picked_h']:.0%} "
            f"| {cells} |"
        )
    naive = next(iter(table.values()))["categories"]
    lines += [
        "| naive | | | | | | | " + " | ".join(f"{naive[c]['naive']:.3f}" for c in cats) + " |",
        "",
        f"**Chosen by the rule: δ = {chosen}.**",
        "",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--household", type=Path, required=True, help="naive_gate.py's H folder")
    ap.add_argument("--frozen", type=Path, required=True, help="naive_gate.py's V folder")
    ap.add_argument("--out", type=Path, required=True, help="folder for choice.json, CHOICE.md")
    args = ap.parse_args(argv)
    try:
        h_rows = json.loads((args.household / "rows.json").read_text())
        v_rows = json.loads((args.frozen / "rows.json").read_text())
    except (OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    chosen, table = choose(h_rows, v_rows)
    counts = {"H": len(h_rows), "V": len(v_rows)}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "choice.json").write_text(json.dumps({"chosen": chosen, "table": table}, indent=1))
    text = render(chosen, table, " ".join(argv or sys.argv[1:]), counts)
    (args.out / "CHOICE.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
