"""Test-time averaging of the energy on the validation pools: does averaging each candidate's
energy over perturbed poses, or over other seeded subsets of the object cloud, order AS-ICP's
pool better than the default's single evaluation?

For every pool shard of ``--pool`` (``steingrasp data generate --views eval``) and each model:

- ``pose``: the mean energy over ``--draws`` perturbed poses per candidate (translation
  N(0, 4 mm) per axis, rotation N(0, 4°) about a random axis);
- ``cloud``: the mean energy over ``--draws`` other seeded subsets of the object cloud (the model
  sees ``object_points`` of them; the default uses seed 0).

Then the top-1 success of each order (strict collision-free first, then the mean of min–max
normalised energies, as ``as-icp+ebm``), with 95 % bootstrap intervals over objects and the
paired difference to the default order, on the features of ``studies/pool_ranking.py``
(``--features``). Validation pools only (docs/splits.md).

    python studies/pool_tta.py --pool data/frozen_validation \\
        --features reports/validation_v2/features.npz --out reports/validation_v2/tta
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from pool_ranking import against_reference, norm01, top1
from steingrasp.data.shards import load_shard
from steingrasp.ebm.files import OBJECT_POINTS, object_subset
from steingrasp.ebm.pairs import quat_mul
from steingrasp.grasps import tq_from_pose
from steingrasp.methods.models import get_core_model

MODELS = ("frozen_hard", "ycb_round2", "frozen_group")


def averaged_energies(pool: Path, draws: int, seed: int = 123) -> dict[str, np.ndarray]:
    """``{"pose:<model>" | "cloud:<model>": (candidates,)}`` over all shards, in their order."""
    ebms = {m: get_core_model(m)[0] for m in MODELS}
    rng = np.random.default_rng(seed)
    out: dict[str, list] = {f"{k}:{m}": [] for m in MODELS for k in ("pose", "cloud")}
    shards = sorted(pool.glob("*.npz"))
    for i, path in enumerate(shards):
        s = load_shard(path)
        t, q = tq_from_pose(s["poses"])
        cloud = s["cloud"].astype(float)
        widths = s["widths"]
        for name, ebm in ebms.items():
            feats = ebm.object_features(cloud)
            acc = np.zeros(len(t))
            for _ in range(draws):
                dt = rng.normal(0.0, 0.004, t.shape)
                axis = rng.normal(size=(len(t), 3))
                axis /= np.linalg.norm(axis, axis=1, keepdims=True)
                angle = np.radians(rng.normal(0.0, 4.0, len(t)))
                dq = np.column_stack([np.cos(angle / 2), axis * np.sin(angle / 2)[:, None]])
                acc += ebm.energy(
                    None, np.hstack([t + dt, quat_mul(q, dq)]), widths, features=feats
                )
            out[f"pose:{name}"].append(acc / draws)
            acc = np.zeros(len(t))
            count = ebm.config.get("object_points", OBJECT_POINTS)
            centroid = cloud.mean(axis=0)
            for k in range(draws):
                sub = object_subset(cloud, count, seed=k + 1).astype(np.float64)
                feature = ebm.core.object_features(sub, centroid.tolist())
                acc += ebm.energy(None, np.hstack([t, q]), widths, features=(feature, centroid))
            out[f"cloud:{name}"].append(acc / draws)
        print(f"\r{i + 1}/{len(shards)} pools", end="", file=sys.stderr)
    print(file=sys.stderr)
    return {k: np.concatenate(v) for k, v in out.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pool", type=Path, required=True, help="folder of labelled pool shards")
    ap.add_argument("--features", type=Path, required=True, help="pool_ranking.py's features")
    ap.add_argument("--draws", type=int, default=8, help="perturbations / subsets per candidate")
    ap.add_argument("--out", type=Path, required=True, help="folder for the cache and report")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    cache = args.out / "averaged.npz"
    f = dict(np.load(args.features, allow_pickle=False))
    if cache.is_file():
        averaged = dict(np.load(cache, allow_pickle=False))
    else:
        averaged = averaged_energies(args.pool, args.draws)
        np.savez_compressed(cache, **averaged)
    f.update(averaged)

    def ensemble(keys):
        return lambda r: (sum(norm01(r[k]) for k in keys), ~r["collision_free"])

    pair = ("frozen_hard", "ycb_round2")
    orders = {
        "default (one evaluation, hard + round2)": [f"energy:{m}" for m in pair],
        "pose-averaged": [f"pose:{m}" for m in pair],
        "cloud-averaged": [f"cloud:{m}" for m in pair],
        "one evaluation + cloud-averaged": [f"{k}:{m}" for k in ("energy", "cloud") for m in pair],
    }
    for m in MODELS:
        for kind in ("energy", "pose", "cloud"):
            orders[f"{m} alone, {kind}"] = [f"{kind}:{m}"]
    results = {name: top1(f, ensemble(keys)) for name, keys in orders.items()}
    ref = results["default (one evaluation, hard + round2)"]
    lines = [
        "# Test-time averaging of the energy, on the validation pools",
        "",
        f"Made by `python studies/pool_tta.py {' '.join(argv or sys.argv[1:])}`; "
        f"{len(ref)} groups, {args.draws} draws per candidate.",
        "",
    ]
    rows, table = against_reference(results, ref)
    lines += rows
    (args.out / "README.md").write_text("\n".join(lines) + "\n")
    (args.out / "top1.json").write_text(json.dumps(table, indent=1))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
