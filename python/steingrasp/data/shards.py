"""One ``.npz`` shard per group: the cloud, every AS-ICP candidate grasp and its label.

Arrays of a shard (``n`` points, ``m`` grasps):

========================  ===============  =====================================================
``cloud``                 (n, 3) float32   observed points, world frame (+z up), metres, as
                                           prepared for planning (voxel-downsampled)
``object_pose``           (4, 4) float64   mesh frame to world
``camera_pose``           (4, 4) float64   camera to world (OpenCV frame)
``table_z``               () float64       table height, metres
``poses``                 (m, 4, 4) f64    hand-frame grasp poses, world frame (+z approach)
``widths``                (m,) float64     opening of the preshape each grasp was ranked at, m
``matching_errors``       (m,) float64     AS-ICP matching error (dimensionless)
``collision_free``        (m,) bool        the planner's collision flag
``labels``                (m,) bool        lift-and-shake success
``reasons``               (m,) int8        index into ``REASONS`` (steingrasp.sim.REASONS)
``grasp_penetration``     (m,) float32     optional (shards of the current evaluator): deepest
                                           palm or finger penetration at the grasp pose, m
                                           (NaN where the trial ended before the check)
``seed``                  () int64         planner seed
``meta``                  () str           JSON: object, view, versions, timing, parameters
========================  ===============  =====================================================

No pickles: shards load with ``allow_pickle=False``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..io import atomic_write

#: Format tag stored in every shard's ``meta``.
SHARD_FORMAT = "steingrasp.shard/1"
_ARRAYS = (
    "cloud",
    "object_pose",
    "camera_pose",
    "table_z",
    "poses",
    "widths",
    "matching_errors",
    "collision_free",
    "labels",
    "reasons",
    "seed",
    "meta",
)


def write_shard(path: Path, arrays: dict, meta: dict) -> Path:
    """Writes a shard atomically (a temporary file renamed into place), so an interrupted run
    never leaves a half-written shard that looks finished."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    header = np.array(json.dumps({"format": SHARD_FORMAT, **meta}))
    return atomic_write(path, lambda f: np.savez_compressed(f, meta=header, **arrays))


def load_shard(path) -> dict:
    """A shard's arrays as a dict, ``meta`` parsed; ValueError if it is not a readable shard."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            d = {k: z[k] for k in z.files}
        missing = [k for k in _ARRAYS if k not in d]
        if missing:
            raise ValueError(f"missing arrays {missing}")
        d["meta"] = json.loads(str(d["meta"]))
        if d["meta"].get("format") != SHARD_FORMAT:
            raise ValueError(f"format {d['meta'].get('format')!r}, expected {SHARD_FORMAT!r}")
        m = len(d["poses"])
        for k in ("widths", "matching_errors", "collision_free", "labels", "reasons"):
            if d[k].shape != (m,):
                raise ValueError(f"{k} has shape {d[k].shape}, expected ({m},)")
    except (OSError, ValueError, KeyError, EOFError) as e:
        raise ValueError(f"{path}: not a readable steingrasp shard ({e})") from e
    except Exception as e:  # zipfile.BadZipFile and friends from a corrupted file
        kind = type(e).__name__
        raise ValueError(f"{path}: not a readable steingrasp shard ({kind}: {e})") from e
    return d


def load_shards(folder) -> list[dict]:
    """Every shard (``*.npz``) of a dataset folder, sorted by file name."""
    paths = sorted(Path(folder).glob("*.npz"))
    if not paths:
        raise ValueError(f"{folder}: no shards (*.npz) found")
    return [load_shard(p) for p in paths]


def summarise_shards(shards: list[dict]) -> dict:
    """Counts of a dataset: groups, objects, grasps, positives and the outcome reasons (each
    shard's own reason list decodes its indices, so shards of older evaluators count right)."""
    reasons: dict[str, int] = {}
    for s in shards:
        names = s["meta"]["reasons"]
        for i, n in zip(*np.unique(s["reasons"], return_counts=True), strict=True):
            reasons[names[int(i)]] = reasons.get(names[int(i)], 0) + int(n)
    return {
        "groups": len(shards),
        "objects": len({s["meta"]["group"]["object"] for s in shards}),
        "grasps": int(sum(len(s["labels"]) for s in shards)),
        "positives": int(sum(int(s["labels"].sum()) for s in shards)),
        "groups_with_a_positive": int(sum(bool(s["labels"].any()) for s in shards)),
        "reasons": dict(sorted(reasons.items(), key=lambda kv: -kv[1])),
    }


#: Per-grasp arrays, concatenated when shards of one group are merged.
GRASP_ARRAYS = ("poses", "widths", "matching_errors", "collision_free", "labels", "reasons")


def shard_gripper(shard: dict) -> str:
    """The gripper a shard's grasps were planned for and labelled with (its ``plan_params``'
    ``gripper``: a name or a ``gripper.json`` path); the Franka hand when it names none."""
    from ..grippers import DEFAULT_GRIPPER

    return str((shard["meta"].get("plan_params") or {}).get("gripper") or DEFAULT_GRIPPER)


def merge_shards(shards: list[dict]) -> list[dict]:
    """Shards of the same group (object and view) merged into one, in first-seen order.

    The data loop labels a second planner's grasps on the same views; merging puts both rounds'
    grasps into one group, so its positives are contrasted with the negatives of both. The first
    shard's cloud and poses of object and camera are kept (the clouds of one view are the same);
    ``meta["merged"]`` counts the shards. Shards of another gripper (:func:`shard_gripper`) are
    another group: their grasps mean something else. ValueError if two shards of one group
    disagree on the object pose.
    """
    merged: dict[tuple, dict] = {}
    for shard in shards:
        g = shard["meta"]["group"]
        key = (
            g["object"],
            round(float(g["yaw_deg"]), 3),
            round(float(g["camera_height"]), 3),
            g.get("label", ""),
            shard_gripper(shard),
        )
        if key not in merged:
            merged[key] = {**shard, "meta": {**shard["meta"], "merged": 1}}
            continue
        into = merged[key]
        if not np.allclose(into["object_pose"], shard["object_pose"], atol=1e-9):
            raise ValueError(f"shards of group {key} disagree on the object pose")
        for k in GRASP_ARRAYS:
            into[k] = np.concatenate([into[k], shard[k]])
        into["meta"]["merged"] += 1
    return list(merged.values())
