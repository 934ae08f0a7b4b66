"""Timing of the energy-based model: loading the bundled model, energy and its gradient.

Usage: ``python benches/ebm_bench.py [--model NAME_OR_PATH] [--runs N]``. Prints medians of
``--runs`` repetitions (the machine is shared, so single runs are noisy): the time to load the
model (DESIGN.md target: at most 0.2 s), the object features of a bundled cloud (once per plan)
and one batched energy + gradient over J particles (every SVGD iteration of the hybrid planner).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch
from steingrasp.assets import asset_dir
from steingrasp.ebm import DEFAULT_MODEL, load_model
from steingrasp.io import load_cloud


def median_time(fn, runs: int) -> float:
    """Median wall time of ``fn()`` over ``runs`` calls, seconds."""
    out = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return statistics.median(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default=DEFAULT_MODEL)
    parser.add_argument("--runs", type=int, default=7)
    args = parser.parse_args()
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads")
    load_model(args.model)  # warm the import and file caches
    t_load = median_time(lambda: load_model(args.model), args.runs)
    print(f"load model: {t_load * 1e3:.1f} ms median of {args.runs} (target <= 200 ms)")
    ebm = load_model(args.model)
    cloud = load_cloud(asset_dir() / "objects/006_mustard_bottle/views/yaw000_h0.70/cloud.ply")
    t_feat = median_time(lambda: ebm.object_features(cloud), args.runs)
    print(f"object features ({len(cloud)} points): {t_feat * 1e3:.1f} ms")
    feats = ebm.object_features(cloud)
    rng = np.random.default_rng(0)
    for j in (32, 64, 224):
        q = rng.normal(size=(j, 4))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        tq = np.concatenate([cloud.mean(axis=0) + rng.normal(0, 0.03, (j, 3)), q], axis=1)
        t = median_time(lambda tq=tq: ebm.energy(None, tq, grad=True, features=feats), args.runs)
        print(f"energy + gradient, J = {j}: {t * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
