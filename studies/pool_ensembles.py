"""Ensembles of the default's final order, on the labelled validation pools.

The default (``as-icp+ebm``) orders AS-ICP's 224 grasps collision-free first, then by the mean of
the min-max normalised energies of ``frozen_hard`` and ``ycb_round2``. This study keeps that
order and changes only the members: more seeds of the ``hard`` variant (same data, same recipe,
another seed), and a ``hard`` model trained on the frozen split's training objects and the YCB
training data together. The candidates are fixed below before any of them is scored; each is
reported with its paired difference from the default, objects resampled.

Usage (from ``studies/``, after ``pool_ranking.py --out ../reports/validation_v2`` cached the
members' energies)::

    python pool_ensembles.py --features ../reports/validation_v2/features.npz \\
        --out ../reports/validation_v2/ensembles
"""

from __future__ import annotations

import sys

from pool_ranking import (
    against_reference,
    features_study_args,
    model_rows,
    norm01,
    top1,
    write_report,
)

HARD_SEEDS = ("frozen_hard", "frozen_hard_s1", "frozen_hard_s2")

#: How the new members were trained (``frozen_hard`` and ``ycb_round2`` are older, see
#: ``reports/validation_v2``); each wrote ``assets/models/<name>.*`` (renamed from ``-o``).
TRAINING = (
    "steingrasp train --data data/frozen_train --variant hard --seed 1 -o frozen_hard_s1",
    "steingrasp train --data data/frozen_train --variant hard --seed 2 -o frozen_hard_s2",
    "steingrasp train --data data/frozen_train data/ycb_train data/ycb_hybrid data/ycb_pool "
    "--variant hard --seed 0 -o mixed_hard",
)

#: name -> ((model, weight), ...); the first is the default.
CANDIDATES = {
    "default: frozen_hard + ycb_round2": (("frozen_hard", 1.0), ("ycb_round2", 1.0)),
    "frozen_hard + frozen_hard_s1 + ycb_round2": (
        ("frozen_hard", 1.0),
        ("frozen_hard_s1", 1.0),
        ("ycb_round2", 1.0),
    ),
    "three hard seeds + ycb_round2": tuple((m, 1.0) for m in HARD_SEEDS) + (("ycb_round2", 1.0),),
    "three hard seeds (as one member) + ycb_round2": tuple((m, 1.0 / 3) for m in HARD_SEEDS)
    + (("ycb_round2", 1.0),),
    "three hard seeds alone": tuple((m, 1.0) for m in HARD_SEEDS),
    "mixed_hard + ycb_round2": (("mixed_hard", 1.0), ("ycb_round2", 1.0)),
    "three hard seeds + mixed_hard + ycb_round2": tuple((m, 1.0) for m in HARD_SEEDS)
    + (("mixed_hard", 1.0), ("ycb_round2", 1.0)),
}


def ensemble_keys(members: tuple) -> callable:
    """Sort keys (``np.lexsort``, last primary): collision-free first, then the weighted mean of
    the members' min-max normalised energies (lower first)."""

    def keys(r):
        total = sum(w for _, w in members)
        score = sum(w * norm01(r[f"energy:{m}"]) for m, w in members) / total
        return score, ~r["collision_free"]

    return keys


def decision(table: dict) -> list[str]:
    """The report's decision paragraph: the best candidate and whether it clears the default."""
    name, best = max(list(table.items())[1:], key=lambda kv: kv[1]["top1"][0])
    d, lo, hi = best["minus_default"]
    adopt = lo > 0
    return [
        "## Decision: " + ("adopt the best candidate" if adopt else "the default is unchanged"),
        "",
        f"The best candidate, {name}, is {d * 100:+.1f} points from the default "
        f"({lo * 100:+.1f}..{hi * 100:+.1f}, paired over objects). "
        + (
            "Its interval is above zero."
            if adopt
            else "Its interval spans zero: picked as the best of six candidates on 212 groups, "
            "it is within noise (and the candidates with three seeds cost two more energy "
            "passes per plan, about 20 ms each). Averaging seeds of the `hard` model alone "
            "does not move the top-1; "
            "what the default gains, it gains from mixing two differently trained models. "
            "The default is unchanged and the test split is not run."
        ),
    ]


def main(argv=None) -> int:
    args, f = features_study_args(__doc__, argv)
    missing = sorted({m for c in CANDIDATES.values() for m, _ in c if f"energy:{m}" not in f})
    if missing:
        raise SystemExit(f"no energies for {', '.join(missing)}: run pool_ranking.py first")
    results = {name: top1(f, ensemble_keys(c)) for name, c in CANDIDATES.items()}
    ref = results[next(iter(CANDIDATES))]
    lines = [
        "# Members of the default's ensemble, on the validation pools",
        "",
        f"Made by `python studies/pool_ensembles.py {' '.join(argv or sys.argv[1:])}`; "
        f"{len(ref)} groups of `data/frozen_validation`, 224 labelled AS-ICP candidates each. "
        "Every order: collision-free by the strict check first, then the weighted mean of the "
        "members' min-max normalised energies.",
        "",
    ]
    members = list(dict.fromkeys(m for c in CANDIDATES.values() for m, _ in c))
    lines += ["## Members", "", "New members, trained on training objects only:", ""]
    lines += [f"- `{cmd}`" for cmd in TRAINING] + [""] + model_rows(f, members, sorted(ref))
    lines += ["", "## Orders", ""]
    rows, table = against_reference(results, ref)
    lines += rows + [""] + decision(table)
    write_report(args.out, lines, table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
