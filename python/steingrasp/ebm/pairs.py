"""Training pairs (positive grasp, negative grasp) for the contrastive loss, from shards.

The paper's variants (its ablation), selected by name:

- ``raw``: every positive once, paired with a simulated failure of the same group.
- ``balanced``: every positive once, paired with a random pose around the object.
- ``localized``: every positive once, paired with a perturbation of itself (a small translation
  and rotation: grasp success is local, so a nearby pose mostly fails, and some collide).
- ``group`` (default): 80 positives per group (duplicated when fewer), each paired with a
  localized perturbation or, half of the time, a simulated failure of the same group.
- ``hard`` (not the paper's): every positive once, paired with a simulated failure of the same
  group that the planner's strict collision check passed (any failure where none did). Those
  are the failures a final order "collision-free first, then energy" must tell apart from the
  successes: on labelled pools, 35 % of the collision-free candidates hold and under 1 % of the
  others do.

Poses are ``(t, q)`` (7,) in the world frame; preshapes index the gripper's openings.
"""

from __future__ import annotations

import zlib

import numpy as np

from ..grasps import default_tcp, tq_from_pose
from .files import OBJECT_POINTS, object_subset

VARIANTS = ("raw", "balanced", "localized", "group", "hard")
#: Positives per group of the ``group`` variant (the paper).
POSITIVES_PER_GROUP = 80
#: Localized negatives: translation magnitude and rotation angle ranges (m, degrees).
SHIFT_RANGE = (0.01, 0.04)
ANGLE_RANGE = (10.0, 40.0)


def is_validation_group(name: str, every: int = 7) -> bool:
    """Deterministic held-out groups: about one in ``every`` (by a CRC of the group name)."""
    return zlib.crc32(name.encode()) % every == 0


def group_name(shard: dict) -> str:
    """A shard's group name, e.g. ``025_mug__yaw090_h0.70``."""
    g = shard["meta"]["group"]
    return f"{g['object']}__yaw{int(round(g['yaw_deg'])) % 360:03d}_h{g['camera_height']:.2f}"


def _random_rotations(rng, n: int) -> np.ndarray:
    """Uniform random unit quaternions (n, 4), w first."""
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products of quaternion rows ``(m, 4)`` (w, x, y, z)."""
    w1, x1, y1, z1 = a.T
    w2, x2, y2, z2 = b.T
    return np.stack(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ],
        axis=1,
    )


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotates vectors ``v`` (n, 3) by quaternions ``q`` (n, 4)."""
    w, u = q[:, :1], q[:, 1:]
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def perturb(tq: np.ndarray, rng) -> np.ndarray:
    """Localized negatives: each pose moved by a random shift of the TCP and turned about it."""
    n = len(tq)
    d = rng.normal(size=(n, 3))
    d *= rng.uniform(*SHIFT_RANGE, size=(n, 1)) / np.linalg.norm(d, axis=1, keepdims=True)
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    half = np.deg2rad(rng.uniform(*ANGLE_RANGE, size=(n, 1))) / 2
    dq = np.concatenate([np.cos(half), np.sin(half) * axis], axis=1)
    q = quat_mul(dq, tq[:, 3:])
    tcp_local = np.tile(default_tcp(), (n, 1))
    tcp = tq[:, :3] + _rotate(tq[:, 3:], tcp_local) + d
    return np.concatenate([tcp - _rotate(q, tcp_local), q], axis=1)


def random_poses(cloud: np.ndarray, n: int, rng) -> np.ndarray:
    """Random poses with the TCP in the cloud's bounding box grown by 5 cm."""
    lo, hi = cloud.min(axis=0) - 0.05, cloud.max(axis=0) + 0.05
    tcp = rng.uniform(lo, hi, size=(n, 3))
    q = _random_rotations(rng, n)
    return np.concatenate([tcp - _rotate(q, np.tile(default_tcp(), (n, 1))), q], axis=1)


def build_pairs(shards: list[dict], widths, variant: str = "group", seed: int = 0) -> dict:
    """Pairs for training from labelled shards.

    Parameters
    ----------
    shards : list of dict
        From :func:`steingrasp.data.load_shards`.
    widths : (P,) float
        The gripper's preshape openings (to index each grasp's preshape).
    variant : str
        One of :data:`VARIANTS`.
    seed : int

    Returns
    -------
    dict
        ``clouds`` (G, OBJECT_POINTS, 3) float32 world frame, ``group`` (K,) int,
        ``pos``/``neg`` (K, 7) float32, ``pos_pre``/``neg_pre`` (K,) int, ``names`` (G,) str.
    """
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r}; one of {', '.join(VARIANTS)}")
    rng = np.random.default_rng(seed)
    widths = np.asarray(widths, dtype=float)
    clouds, names, parts = [], [], []
    for shard in shards:
        labels = shard["labels"].astype(bool)
        if not labels.any():
            continue
        t, q = tq_from_pose(shard["poses"])
        tq = np.concatenate([t, q], axis=1)
        pre = np.abs(shard["widths"][:, None] - widths[None, :]).argmin(axis=1)
        pos_idx = np.flatnonzero(labels)
        neg_idx = np.flatnonzero(~labels)
        if variant in ("raw", "hard") and len(neg_idx) == 0:
            continue
        if variant == "hard":
            free_neg = np.flatnonzero(~labels & shard["collision_free"].astype(bool))
            neg_idx = free_neg if len(free_neg) else neg_idx
        if variant == "group":
            pos_idx = rng.choice(pos_idx, POSITIVES_PER_GROUP, replace=len(pos_idx) < 80)
        n = len(pos_idx)
        pos, pos_pre = tq[pos_idx], pre[pos_idx]
        if variant in ("raw", "hard"):
            k = rng.choice(neg_idx, n)
            neg, neg_pre = tq[k], pre[k]
        elif variant == "balanced":
            neg = random_poses(shard["cloud"], n, rng)
            neg_pre = rng.integers(0, len(widths), n)
        else:
            neg, neg_pre = perturb(pos, rng), pos_pre.copy()
            if variant == "group" and len(neg_idx):
                use = rng.random(n) < 0.5
                k = rng.choice(neg_idx, int(use.sum()))
                neg[use], neg_pre[use] = tq[k], pre[k]
        g = len(clouds)
        clouds.append(object_subset(shard["cloud"], OBJECT_POINTS, seed=g))
        names.append(group_name(shard))
        parts.append((np.full(n, g), pos, pos_pre, neg, neg_pre))
    if not parts:
        raise ValueError("no group has a successful grasp: nothing to train on")
    cat = [np.concatenate(x) for x in zip(*parts, strict=True)]
    return {
        "clouds": np.stack(clouds).astype(np.float32),
        "names": np.array(names),
        "group": cat[0].astype(np.int64),
        "pos": cat[1].astype(np.float32),
        "pos_pre": cat[2].astype(np.int64),
        "neg": cat[3].astype(np.float32),
        "neg_pre": cat[4].astype(np.int64),
    }
