"""Offline probe of a grasp-near-the-middle term on the default's pooled order
(``reports/validation_extra2/RULE.md``, "What was looked at before").

On labelled pools (AS-ICP's 224 grasps and the heuristic proposals of each group, every grasp
labelled), the default's order (collision-free first, then the mean normalised energy of the
released three models; the naive gate not in it) against the same order plus a weighted term:
the TCP's horizontal distance from the cloud's centroid (``d_xy``), or its offset along the
cloud's long side over the half length (``d_axis_n``), on every cloud or only on clouds longer
than a threshold. Prints top-1 and the paired difference from the default. Usage (from the
repository root; the feature caches of ``pool_ranking.features`` are written to ``--cache``)::

    python studies/middle_prior_probe.py --cache /tmp/middle_probe
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from pool_proposals import merged  # noqa: E402
from pool_ranking import features, norm01, paired, top1  # noqa: E402
from steingrasp.data.shards import load_shard  # noqa: E402
from steingrasp.grasps import default_tcp  # noqa: E402
from steingrasp.methods.middle_prior import long_axis  # noqa: E402
from steingrasp.methods.rerank import PROPOSAL_POOL_MODELS  # noqa: E402

MODELS = [m.removesuffix("_franka") for m, _ in PROPOSAL_POOL_MODELS]
POOLS = {
    "household": ("data/household_validation", "data/household_validation_proposals"),
    "F": ("data/frozen_validation_v3", "data/frozen_validation_proposals_v3"),
}


def geometry(pool: Path) -> dict:
    """Per grasp of every shard (sorted, in shard order): ``d_xy``, ``d_axis_n``, ``elong``."""
    cols: dict[str, list] = {"d_xy": [], "d_axis_n": [], "elong": []}
    tcp_local = default_tcp()
    for path in sorted(pool.glob("*.npz")):
        s = load_shard(path)
        centroid, axis, half_length, half_width = long_axis(s["cloud"])
        tcp = s["poses"][:, :3, :3] @ tcp_local + s["poses"][:, :3, 3]
        d = tcp[:, :2] - centroid
        cols["d_xy"].append(np.linalg.norm(d, axis=1))
        cols["d_axis_n"].append(np.clip(np.abs(d @ axis) / half_length, 0, 1))
        cols["elong"].append(np.full(len(d), half_length / half_width))
    return {k: np.concatenate(v) for k, v in cols.items()}


def pooled(asicp: Path, proposals: Path, cache: Path) -> dict:
    """Both pools' features and geometry, merged per group (``pool_proposals.merged``)."""
    cache.mkdir(parents=True, exist_ok=True)
    tables = []
    for pool in (asicp, proposals):
        f = features(pool, MODELS, cache / f"features_{pool.name}.npz")
        tables.append(f | geometry(pool))
    return merged(*tables)


def orders() -> dict:
    """Sort-key functions (``np.lexsort``, last key primary) by name."""

    def score(r):
        return sum(norm01(r[f"energy:{m}"]) for m in MODELS) / len(MODELS)

    out = {"D": lambda r: (score(r), ~r["collision_free"])}
    for lam in (0.1, 0.2, 0.3, 0.5):
        out[f"+{lam} d_xy"] = lambda r, w=lam: (
            score(r) + w * norm01(r["d_xy"]),
            ~r["collision_free"],
        )
        out[f"+{lam} d_axis_n"] = lambda r, w=lam: (
            score(r) + w * r["d_axis_n"],
            ~r["collision_free"],
        )
    for th in (1.5, 2.0, 3.0):
        for lam in (0.1, 0.2, 0.3, 0.5):
            out[f"+{lam} d_axis_n if longer than {th}:1"] = lambda r, w=lam, t=th: (
                score(r) + w * r["d_axis_n"] * (r["elong"] > t),
                ~r["collision_free"],
            )
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cache", type=Path, required=True)
    args = parser.parse_args(argv)
    for name, (asicp, proposals) in POOLS.items():
        f = pooled(Path(asicp), Path(proposals), args.cache / name)
        results = {k: top1(f, keys) for k, keys in orders().items()}
        print(f"== {name}: {len(results['D'])} groups")
        for k, v in results.items():
            mean, lo, hi = paired(v, results["D"])
            print(f"{k:36s} {np.mean(list(v.values())):.3f}  {mean:+.3f} ({lo:+.3f}..{hi:+.3f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
