"""Timing of the energy-based model: loading the bundled model, energy and its gradient, torch
against the Rust core (``steingrasp.ebm.inference.CoreEBM``) in the same run.

Usage: ``python benches/ebm_bench.py [--model NAME_OR_PATH] [--runs N] [--threads T]``. Prints
medians of ``--runs`` repetitions, torch and the core timed alternately (the machine is shared,
so single runs are noisy): the time to load the model (docs/design.md target: at most 0.2 s), the
object features of a bundled cloud (once per plan) and one batched energy + gradient over J
particles (every SVGD iteration of the hybrid planner), with the ratio torch / core and the
multiply-add rate each reaches (the model's layer sizes times J; a bound on what any faster
implementation of the same model can gain). Both use ``--threads`` threads (default 1, as in the
experiment's workers).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch
from steingrasp.assets import asset_dir
from steingrasp.ebm import DEFAULT_MODEL, load_model
from steingrasp.ebm.inference import CoreEBM
from steingrasp.io import load_cloud


def median_time(fn, runs: int) -> float:
    """Median wall time of ``fn()`` over ``runs`` calls, seconds."""
    out = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return statistics.median(out)


def pose_macs(ebm) -> int:
    """Multiply-adds of one pose's energy (object features given): the gripper encoder's
    kernel-1 convolutions on each gripper point, its head and the energy MLP. The gradient with
    respect to the pose costs about as many again (input gradients only, no weight gradients)."""
    enc, points = ebm.model.gripper_encoder, ebm.gripper_points.shape[1]
    per_point = sum(m.in_channels * m.out_channels for m in enc.conv if hasattr(m, "in_channels"))
    linears = [m for m in (*enc.head, *ebm.model.mlp) if isinstance(m, torch.nn.Linear)]
    return points * per_point + sum(m.in_features * m.out_features for m in linears)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default=DEFAULT_MODEL)
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads; core {args.threads}")
    load_model(args.model)  # warm the import and file caches
    CoreEBM(args.model)
    t_load = median_time(lambda: load_model(args.model), args.runs)
    c_load = median_time(lambda: CoreEBM(args.model), args.runs)
    print(
        f"load model: torch {t_load * 1e3:.1f} ms, core {c_load * 1e3:.1f} ms "
        f"(median of {args.runs}; target <= 200 ms)"
    )
    ebm, core = load_model(args.model), CoreEBM(args.model)
    cloud = load_cloud(asset_dir() / "objects/006_mustard_bottle/views/yaw000_h0.70/cloud.ply")
    t_feat = median_time(lambda: ebm.object_features(cloud), args.runs)
    c_feat = median_time(lambda: core.object_features(cloud), args.runs)
    print(
        f"object features ({len(cloud)} points): torch {t_feat * 1e3:.1f} ms, "
        f"core {c_feat * 1e3:.1f} ms"
    )
    feats, cfeats = ebm.object_features(cloud), core.object_features(cloud)
    rng = np.random.default_rng(0)
    macs = 2 * pose_macs(ebm)  # energy and gradient
    print(f"{macs / 1e6:.2f} M multiply-adds per pose for energy and gradient")
    print(
        "| J | torch energy + gradient | core | torch / core | torch GMAC/s | core GMAC/s |\n"
        "|---:|---:|---:|---:|---:|---:|"
    )
    for j in (32, 64, 224):
        q = rng.normal(size=(j, 4))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        tq = np.concatenate([cloud.mean(axis=0) + rng.normal(0, 0.03, (j, 3)), q], axis=1)
        times = {"torch": [], "core": []}
        for _ in range(args.runs):  # alternate, so that load changes hit both alike
            times["torch"].append(
                median_time(lambda tq=tq: ebm.energy(None, tq, grad=True, features=feats), 1)
            )
            times["core"].append(
                median_time(
                    lambda tq=tq: core.energy(
                        None, tq, grad=True, features=cfeats, threads=args.threads
                    ),
                    1,
                )
            )
        t, c = statistics.median(times["torch"]), statistics.median(times["core"])
        rate = j * macs / 1e9
        print(
            f"| {j} | {t * 1e3:.2f} ms | {c * 1e3:.2f} ms | {t / c:.2f} | "
            f"{rate / t:.1f} | {rate / c:.1f} |"
        )


if __name__ == "__main__":
    main()
