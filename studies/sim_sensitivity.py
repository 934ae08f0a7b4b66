"""Sensitivity of the evaluator: the naive top-down grasp on every bundled view, with friction,
grip force and object density each set to two values around the defaults (one at a time).

Run from the repository root: ``python studies/sim_sensitivity.py``; prints a markdown table.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from steingrasp import sim
from steingrasp.assets import asset_dir
from steingrasp.baselines import top_down
from steingrasp.views import View

#: (parameter, values) varied one at a time; defaults: friction 1.0, 70 N, 500 kg/m³.
SETTINGS = (
    ("default", None, [None]),
    ("friction", "friction", [0.5, 1.5]),
    ("grip force (N per finger)", "grip_force", [35.0, 140.0]),
    ("density (kg/m³)", "density", [250.0, 1000.0]),
)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/sim_sensitivity.json"))
    args = parser.parse_args()
    folders = sorted(p.parent for p in (asset_dir() / "objects").glob("*/views/*/view.json"))
    views = [View.load(f) for f in folders]
    grasps = [top_down(v.points, v.table_z) for v in views]
    rows = []
    print("| setting | value | success | reasons |\n|---|---:|---:|---|")
    for label, key, values in SETTINGS:
        for value in values:
            kw = {} if key is None else {key: value}
            outcomes = [sim.evaluate(v, g, **kw)[0] for v, g in zip(views, grasps, strict=True)]
            wins = sum(o.success for o in outcomes)
            reasons: dict[str, int] = {}
            for o in outcomes:
                reasons[o.reason] = reasons.get(o.reason, 0) + 1
            rows.append(
                {
                    "setting": label,
                    "value": value,
                    "success": wins,
                    "n": len(outcomes),
                    "reasons": reasons,
                }
            )
            text = ", ".join(f"{k} {n}" for k, n in sorted(reasons.items()))
            print(
                f"| {label} | {'default' if value is None else value} | "
                f"{wins}/{len(outcomes)} | {text} |",
                flush=True,
            )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    from steingrasp.provenance import stack_versions

    record = {"made_by": f"python studies/sim_sensitivity.py --out {args.out}", "rows": rows}
    args.out.write_text(json.dumps({**record, "versions": stack_versions()}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
