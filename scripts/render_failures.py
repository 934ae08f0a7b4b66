"""Contact sheets of typical failures of a method in an experiment run (MuJoCo, offscreen GL).

For each failure reason, the trial shown is the first of the method's trials with that reason in
a seeded shuffle of the run's records (not the worst or the best looking one). Each trial is run
again from its record (TCP, quaternion, width) in its group's view, so the sheet shows the
outcome the run recorded; a mismatch is printed. Frames: start (pre-grasp), the grasp pose
(the penetration check), then approach, close, lift and shake as far as the trial got, with the
object half transparent so that fingers inside it show.

Usage (``. .venv/bin/activate``)::

    MUJOCO_GL=egl python scripts/render_failures.py runs/test_v1 --method hybrid+rerank3 \\
        --out reports/test_v1/failures
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from steingrasp.data.generate import Group
from steingrasp.experiment.split_report import load_run, source_of
from steingrasp.sim import REASONS
from steingrasp.sim.protocol import TCP
from steingrasp.sim.render import render_trial


def pose_of(record: dict) -> np.ndarray:
    """The hand pose (4, 4) of a record's TCP and quaternion (w, x, y, z)."""
    import mujoco

    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, np.asarray(record["quaternion"], float))
    pose = np.eye(4)
    pose[:3, :3] = rot.reshape(3, 3)
    pose[:3, 3] = np.asarray(record["tcp"], float) - pose[:3, :3] @ TCP
    return pose


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("--method", default="hybrid+rerank3")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    shards, _ = load_run(args.run)
    trials = [(s, r) for s in shards if s["method"] == args.method for r in s["records"]]
    order = np.random.default_rng(args.seed).permutation(len(trials))
    args.out.mkdir(parents=True, exist_ok=True)
    shown = []
    for reason in [r for r in REASONS if r != "success"]:
        pick = next((trials[i] for i in order if trials[i][1]["reason"] == reason), None)
        if pick is None:
            continue
        shard, rec = pick
        group = Group(**shard["group"])
        png = args.out / f"{args.method.replace('+', '_')}__{reason}.png"
        caption = f"{args.method} on {shard['group_name']}, seed {rec['seed']}"
        o = render_trial(
            group.view(),
            pose_of(rec),
            rec["width"],
            png,
            size=(240, 320),
            distance=0.4,
            see_through=True,
            caption=caption,
        )
        note = "" if o.reason == reason else f" (re-run gave {o.reason})"
        print(f"{png}: {shard['group_name']} seed {rec['seed']}: {reason}{note}")
        shown.append(
            {
                "png": png.name,
                "group": shard["group_name"],
                "seed": rec["seed"],
                "source": source_of(shard["object"]),
                "reason": reason,
                "rerun_reason": o.reason,
                "grasp_penetration": rec.get("grasp_penetration"),
            }
        )
    name = args.method.replace("+", "_")
    (args.out / f"{name}__failures.json").write_text(json.dumps(shown, indent=1) + "\n")


if __name__ == "__main__":
    main()
