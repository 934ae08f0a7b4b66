"""Geometric gates and terms on top of the default's order, on the labelled validation pools.

Issue 14 lists a closing-region test (object points between both pads along the closing line)
among its levers. The pools of ``pool_ranking.py`` already hold, for each of AS-ICP's 224
candidates, the points on the closing line, the points in the closing box, the clearance to the
cloud, the depth into the unseen space, the TCP depth and the matching error. This study puts
each in front of the default's order (collision-free first, then the mean of two min-max
normalised energies) as a gate (candidates that pass it first; the order unchanged where none
does) or adds it as a weighted, normalised term, and reports top-1 success with intervals.

Usage (from ``studies/``)::

    python pool_gates.py --features ../reports/validation_v2/features.npz \\
        --out ../reports/validation_v2/gates
"""

from __future__ import annotations

import sys

import numpy as np
from pool_ranking import against_reference, features_study_args, norm01, top1, write_report

PAIR = ("frozen_hard", "ycb_round2")


def energy(r: dict) -> np.ndarray:
    """The default's score: the mean of the pair's min-max normalised energies (lower first)."""
    return sum(norm01(r[f"energy:{m}"]) for m in PAIR) / len(PAIR)


def gated(gate) -> callable:
    """Collision-free and ``gate(rows)`` first, then collision-free, then the rest; each by the
    default's score. Sort keys for ``np.lexsort`` (last key primary)."""

    def keys(r):
        free = r["collision_free"]
        g = gate(r) & free
        tier = np.where(g, 0, np.where(free, 1, 2)) if g.any() else np.where(free, 0, 1)
        return energy(r), tier

    return keys


def finite(x: np.ndarray) -> np.ndarray:
    """``x`` with infinities clipped to its finite range (the depth into the unseen space is
    infinite for 2.5 % of the candidates of these pools)."""
    x = x.astype(float)
    ok = np.isfinite(x)
    return np.clip(x, x[ok].min(), x[ok].max()) if ok.any() else np.zeros_like(x)


def with_term(term, weight: float) -> callable:
    """The default's order with ``weight · norm01(term(rows))`` added to its score."""
    return lambda r: (energy(r) + weight * norm01(finite(term(r))), ~r["collision_free"])


def orders() -> dict:
    """Every order measured, by name."""
    out = {
        "default (collision-free, then hard + round2)": gated(lambda r: np.zeros_like(r["holds"]))
    }
    for k in (1, 3, 5, 10, 20):
        out[f"gate: >= {k} points on the closing line"] = gated(
            lambda r, k=k: r["points_on_line"] >= k
        )
    for k in (10, 20, 40):
        out[f"gate: >= {k} points in the closing box"] = gated(
            lambda r, k=k: r["points_in_grasp"] >= k
        )
    for c in (0.002, 0.004):
        out[f"gate: clearance >= {c * 1000:.0f} mm"] = gated(
            lambda r, c=c: r["object_clearance"] >= c
        )
    out["gate: holds (AS-ICP's own test)"] = gated(lambda r: r["holds"])
    for w in (0.1, 0.2, 0.5):
        out[f"term: + {w} matching error"] = with_term(lambda r: r["matching_error"], w)
        out[f"term: - {w} points on the line"] = with_term(lambda r: -r["points_on_line"], w)
        out[f"term: + {w} depth into the unseen"] = with_term(lambda r: r["occluded_depth"], w)
    return out


def main(argv=None) -> int:
    args, f = features_study_args(__doc__, argv)
    results = {name: top1(f, keys) for name, keys in orders().items()}
    ref = results["default (collision-free, then hard + round2)"]
    lines = [
        "# Geometric gates and terms on the default's order, on the validation pools",
        "",
        f"Made by `python studies/pool_gates.py {' '.join(argv or sys.argv[1:])}`; "
        f"{len(ref)} groups of `data/frozen_validation`, 224 labelled AS-ICP candidates each.",
        "",
    ]
    rows, table = against_reference(results, ref)
    lines += rows
    lines += [
        "",
        "## Decision: none adopted",
        "",
        "No gate and no added term beats the default's order; most lose clearly. The energies",
        "already carry what these checks measure, and a hard geometric gate throws away the",
        "candidates the models rank best. The default is unchanged and the test split is not run.",
    ]
    write_report(args.out, lines, table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
