"""Timing of the lift-and-shake evaluator: wall time per trial on one core, trials/s with 2.

Usage: ``python benches/sim_bench.py [--trials N] [--object NAME]``. Each trial is a top-down
grasp across the bundled object's centre at several heights (outcomes vary, which is fine:
failed trials end early, so the per-trial median is quoted for successful and all trials).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import trimesh
from steingrasp import sim
from steingrasp.assets import asset_dir
from steingrasp.sim.protocol import TCP
from steingrasp.views import View


def grasps(view: View, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` top-down grasps (poses (n, 4, 4), widths (n,)) over the object's top centre."""
    mesh = trimesh.load(asset_dir().parent / view.mesh, force="mesh")
    lo, hi = mesh.bounds
    top = view.object_pose[:3, :3] @ [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, hi[2]]
    top = top + view.object_pose[:3, 3]
    rot = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    poses = []
    for i in range(n):
        yaw = np.deg2rad(15.0 * i)
        rz = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
        p = np.eye(4)
        p[:3, :3] = rz @ rot
        p[:3, 3] = top - [0.0, 0.0, 0.02 + 0.005 * (i % 3)] - p[:3, :3] @ TCP
        poses.append(p)
    return np.array(poses), np.full(n, 0.08)


def main() -> None:
    """Prints the median wall time per trial (1 core) and trials/s with 2 workers."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", type=int, default=8)
    ap.add_argument("--object", default="005_tomato_soup_can")
    args = ap.parse_args()
    view = View.load(asset_dir() / "objects" / args.object / "views" / "yaw000_h0.70")
    g = grasps(view, max(5, args.trials))

    t = time.perf_counter()
    sim.evaluate(view, (g[0][:1], g[1][:1]))
    print(f"scene build + 1 trial: {time.perf_counter() - t:.2f} s")
    outs = sim.evaluate(view, g)
    walls = np.array([o.wall_time for o in outs])
    ok = np.array([o.success for o in outs])
    print("reasons:", [o.reason for o in outs])
    print(f"median wall time per trial, 1 core: {np.median(walls) * 1e3:.1f} ms (n={len(outs)})")
    if ok.any():
        print(f"  successful trials only: {np.median(walls[ok]) * 1e3:.1f} ms (n={ok.sum()})")
    print(f"  sim time per trial (median): {np.median([o.sim_time for o in outs]):.2f} s")

    workers = 2 if (os.cpu_count() or 1) >= 2 else 1
    big = (np.concatenate([g[0]] * 4), np.concatenate([g[1]] * 4))
    t = time.perf_counter()
    sim.evaluate(view, big, workers=workers)
    dt = time.perf_counter() - t
    print(
        f"{workers} workers: {len(big[0]) / dt:.1f} trials/s ({len(big[0])} trials, "
        f"{dt:.2f} s incl. process start and scene builds)"
    )


if __name__ == "__main__":
    main()
