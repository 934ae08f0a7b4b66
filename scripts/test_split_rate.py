"""Print the default method's success rate on the frozen test split, from a split report
(``steingrasp experiment report``), so that one demo view is never taken for the whole story.

    python scripts/test_split_rate.py reports/test_v8/split_report.json
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from steingrasp.planning import DEFAULT_METHOD


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    path = Path(argv[0])
    try:
        report = json.loads(path.read_text())
        result = report["methods"][DEFAULT_METHOD]
        naive = report["methods"].get("naive")
    except (OSError, ValueError, KeyError) as e:
        print(f"{path}: no test-split result for {DEFAULT_METHOD} ({e})", file=sys.stderr)
        return 1
    lo, hi = result["ci"]
    seeds = f"{report['seeds']} seed" + ("s" if report["seeds"] != 1 else "")
    line = (
        f"One view says little. On the frozen test split ({report['objects']} objects nobody "
        f"tuned on, {report['groups']} views, {seeds}) the default's top grasp "
        f"held in {result['mean']:.1%} of trials (95 % CI {lo:.1%}–{hi:.1%})"
    )
    if naive:
        line += f"; the naive top-down grasp in {naive['mean']:.1%}"
    print(line + f" ({path}).")
    prob = (report.get("probability") or {}).get("methods", {}).get(DEFAULT_METHOD)
    if prob:
        lo, hi = prob["ci"]
        print(
            f"Its success probability over 5 perturbed worlds per grasp: {prob['mean']:.1%} "
            f"(95 % CI {lo:.1%}–{hi:.1%})."
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
