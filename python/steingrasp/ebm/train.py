"""Training the energy model on shards: contrastive pairs, Adam, validation on held-out groups.

Loss softplus(E⁺ − E⁻) on (positive, negative) pairs (docs/design.md): it lowers the energy of
grasps that held in simulation below that of grasps that did not. Validation uses every labelled
grasp of the held-out groups (about one in seven,
:func:`~steingrasp.ebm.pairs.is_validation_group`): the AUROC of −energy against the simulated
label, and the pairwise ranking accuracy (the share of (success, failure) pairs of a group whose
success has the lower energy).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import torch
import torch.nn.functional as F

from ..data.shards import shard_gripper
from ..grasps import tq_from_pose
from .files import gripper_local_points
from .model import EnergyModel, GraspEBM, object_subset, quat_to_matrix
from .pairs import build_pairs, group_name, is_validation_group


@dataclass
class TrainConfig:
    """Training settings (docs/design.md defaults)."""

    variant: str = "group"
    epochs: int = 25
    batch: int = 64
    lr: float = 1e-3
    weight_decay: float = 1e-5
    seed: int = 0


@dataclass
class TrainResult:
    """What training produced: the model and its per-epoch history."""

    ebm: GraspEBM
    history: list[dict] = field(default_factory=list)
    summary: dict = field(default_factory=dict)


def _gripper_clouds(gripper_points: torch.Tensor, tq: torch.Tensor, pre: torch.Tensor):
    """World-frame gripper clouds ``(B, G, 3)`` of poses ``(B, 7)`` at preshapes ``(B,)``."""
    rot = quat_to_matrix(tq[:, 3:])
    return gripper_points[pre] @ rot.transpose(1, 2) + tq[:, None, :3]


#: Pairs of one group per block; a batch mixes ``batch / GROUP_BLOCK`` groups, so the object
#: encoder runs on a few clouds per batch instead of one per pair.
GROUP_BLOCK = 8


def group_batches(groups: np.ndarray, batch: int, rng) -> list[np.ndarray]:
    """Pair indices in batches of about ``batch``, each made of blocks of ``GROUP_BLOCK`` pairs
    of one group; blocks and pairs shuffled every call."""
    blocks = []
    for g in np.unique(groups):
        idx = rng.permutation(np.flatnonzero(groups == g))
        blocks += [idx[i : i + GROUP_BLOCK] for i in range(0, len(idx), GROUP_BLOCK)]
    order = rng.permutation(len(blocks))
    per = max(1, batch // GROUP_BLOCK)
    starts = range(0, len(order), per)
    return [np.concatenate([blocks[j] for j in order[i : i + per]]) for i in starts]


@dataclass
class _PairData:
    """Training pairs as tensors, and the energies of a batch of them."""

    grip: torch.Tensor  # (P, G, 3) hand-frame gripper points per preshape
    centred: torch.Tensor  # (groups, N, 3) object clouds minus their centroids
    centroids: torch.Tensor  # (groups, 3)
    arrays: dict  # group, pos, pos_pre, neg, neg_pre tensors (K, ...)
    groups: np.ndarray  # (K,) group of each pair

    def energies(self, net: EnergyModel, idx_np: np.ndarray):
        """``(E⁺, E⁻)`` of the pairs ``idx_np``, or None when the batch is too uniform for batch
        norm (fewer than two pairs or groups). The object encoder runs once per group."""
        unique, inverse = np.unique(self.groups[idx_np], return_inverse=True)
        if len(idx_np) < 2 or len(unique) < 2:
            return None
        idx, a = torch.as_tensor(idx_np), self.arrays
        feat = net.object_encoder(self.centred[torch.as_tensor(unique)])
        feat = feat[torch.as_tensor(inverse)]
        c = self.centroids[a["group"][idx]][:, None, :]
        gp = _gripper_clouds(self.grip, a["pos"][idx], a["pos_pre"][idx]) - c
        gn = _gripper_clouds(self.grip, a["neg"][idx], a["neg_pre"][idx]) - c
        e = net.energy_from_features(torch.cat([feat, feat]), torch.cat([gp, gn]))
        return e[: len(idx)], e[len(idx) :]


def _recalibrate_batchnorm(net: EnergyModel, data: _PairData, batch: int, rng) -> None:
    """Recomputes every batch-norm layer's statistics as the plain average over one pass of the
    training batches, weights fixed (forward only)."""
    bns = [m for m in net.modules() if isinstance(m, torch.nn.BatchNorm1d)]
    for m in bns:
        m.reset_running_stats()
        m.momentum = None  # cumulative average
    net.train()
    with torch.no_grad():
        for idx_np in group_batches(data.groups, batch, rng):
            data.energies(net, idx_np)
    for m in bns:
        m.momentum = 0.1
    net.eval()


def auroc(scores: np.ndarray, labels: np.ndarray) -> float:
    """Area under the ROC curve of ``scores`` (higher = positive) for bool ``labels``; NaN if
    one class is missing (Mann–Whitney U with average ranks for ties)."""
    labels = np.asarray(labels, bool)
    n_pos, n_neg = labels.sum(), (~labels).sum()
    if n_pos == 0 or n_neg == 0:
        return float("nan")
    order = np.argsort(scores, kind="mergesort")
    ranks = np.empty(len(scores))
    s = np.asarray(scores)[order]
    i = 0
    while i < len(s):  # average ranks over ties
        j = i
        while j + 1 < len(s) and s[j + 1] == s[i]:
            j += 1
        ranks[order[i : j + 1]] = (i + j) / 2 + 1
        i = j + 1
    return float((ranks[labels].sum() - n_pos * (n_pos + 1) / 2) / (n_pos * n_neg))


def evaluate_groups(ebm, shards: list[dict]) -> dict:
    """AUROC and pairwise ranking accuracy of the energy on the shards' labelled grasps.

    ``ebm``: a :class:`GraspEBM`, or ``{gripper name: GraspEBM}`` to score each shard with the
    point sets of the hand it was planned for (:func:`~steingrasp.data.shards.shard_gripper`)."""
    energies, labels, correct, pairs = [], [], 0.0, 0
    for shard in shards:
        t, q = tq_from_pose(shard["poses"])
        model = ebm[shard_gripper(shard)] if isinstance(ebm, dict) else ebm
        e = model.energy(shard["cloud"], np.concatenate([t, q], axis=1), shard["widths"])
        y = shard["labels"].astype(bool)
        energies.append(e)
        labels.append(y)
        if y.any() and (~y).any():
            a = auroc(-e, y)  # within a group, AUROC = share of correctly ordered pairs
            n = int(y.sum() * (~y).sum())
            correct += a * n
            pairs += n
    e, y = np.concatenate(energies), np.concatenate(labels)
    return {
        "auroc": auroc(-e, y),
        "ranking_accuracy": correct / pairs if pairs else float("nan"),
        "grasps": int(len(y)),
        "positives": int(y.sum()),
        "groups": len(shards),
    }


def train(shards: list[dict], gripper, config: TrainConfig | None = None, progress=True):
    """Fits an :class:`EnergyModel` to labelled shards.

    Parameters
    ----------
    shards : list of dict
        Labelled groups (:func:`steingrasp.data.load_shards`); about one in seven is held out.
    gripper : steingrasp._core.Gripper
        The hand whose point sets the model carries (what it scores once saved). Each shard's
        grasps are seen with the points of the hand they were planned for
        (:func:`~steingrasp.data.shards.shard_gripper`), so shards of several hands train one
        model conditioned on the gripper through its points.
    config : TrainConfig, optional
    progress : bool

    Returns
    -------
    TrainResult
    """
    cfg = config or TrainConfig()
    torch.manual_seed(cfg.seed)
    hands = _hands(shards, gripper)
    train_shards, val_shards = _split_shards(shards)
    pairs, grip = _hand_pairs(train_shards, hands, cfg)
    data = _pair_data(pairs, grip)
    net = EnergyModel()
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    points = {name: gripper_local_points(g) for name, g in hands.items()}
    models = {name: GraspEBM(net, p, hands[name].widths, {}) for name, p in points.items()}
    ebm = GraspEBM(net, points[gripper.name], gripper.widths, {"variant": cfg.variant})
    models[gripper.name] = ebm
    history, t0 = [], time.perf_counter()
    bar = _progress_bar(data.groups, cfg) if progress else None
    rng = np.random.default_rng(cfg.seed)
    for epoch in range(cfg.epochs):
        row = {"epoch": epoch + 1, **_train_epoch(net, opt, data, cfg.batch, rng, bar)}
        ebm.model = net.eval()
        if val_shards:
            row.update({f"val_{k}": v for k, v in evaluate_groups(models, val_shards).items()})
        row["elapsed_s"] = time.perf_counter() - t0
        history.append(row)
        if bar is not None:
            bar.write(_epoch_line(row, bool(val_shards)))
    if bar is not None:
        bar.close()
    # Batch-norm statistics of the final weights over the whole training set (the running
    # averages lag the last updates and can even invert the ranking in evaluation mode).
    _recalibrate_batchnorm(net, data, cfg.batch, rng)
    ebm.model = net.eval()
    if val_shards and history:
        final = evaluate_groups(models, val_shards)
        history[-1].update({f"val_{k}": v for k, v in final.items()})
    summary = _summary(cfg, pairs, val_shards, time.perf_counter() - t0, history)
    summary["train_grippers"] = sorted({shard_gripper(s) for s in train_shards})
    ebm.config.update(summary)
    return TrainResult(ebm, history, summary)


def _split_shards(shards: list[dict]) -> tuple[list[dict], list[dict]]:
    """``(training, validation)`` shards (:func:`~steingrasp.ebm.pairs.is_validation_group`);
    ValueError when every group is held out."""
    train_shards = [s for s in shards if not is_validation_group(group_name(s))]
    val_shards = [s for s in shards if is_validation_group(group_name(s))]
    if not train_shards:
        raise ValueError("no training groups (all were held out)")
    return train_shards, val_shards


def _hands(shards: list[dict], gripper) -> dict:
    """``{name: Gripper}`` of the hands the shards were planned for, ``gripper`` among them."""
    from ..grippers import load_gripper

    names = sorted({shard_gripper(s) for s in shards} - {gripper.name})
    return {gripper.name: gripper, **{n: load_gripper(n) for n in names}}


def _hand_pairs(shards: list[dict], hands: dict, cfg: TrainConfig) -> tuple[dict, np.ndarray]:
    """The training pairs of every hand's shards in one set, and the point sets ``(P, G, 3)``
    of every hand's preshapes stacked: a grasp's preshape index points into its own hand's
    sets. ValueError when no hand has a group with a successful grasp."""
    parts, grips, offset = [], [], 0
    for name, hand in hands.items():
        own = [s for s in shards if shard_gripper(s) == name]
        if own:
            try:
                pairs = build_pairs(own, np.asarray(hand.widths), cfg.variant, cfg.seed)
            except ValueError:  # this hand's groups have no success; another's may
                pairs = None
            if pairs is not None:
                pairs["pos_pre"] += offset
                pairs["neg_pre"] += offset
                parts.append(pairs)
        grips.append(gripper_local_points(hand))
        offset += len(hand.widths)
    if not parts:
        raise ValueError("no group has a successful grasp: nothing to train on")
    return _concat_pairs(parts), np.concatenate(grips)


def _concat_pairs(parts: list[dict]) -> dict:
    """Pair sets of :func:`~steingrasp.ebm.pairs.build_pairs` as one (group indices shifted)."""
    out = dict(parts[0])
    for more in parts[1:]:
        shift = len(out["clouds"])
        for k in ("clouds", "names", "pos", "pos_pre", "neg", "neg_pre"):
            out[k] = np.concatenate([out[k], more[k]])
        out["group"] = np.concatenate([out["group"], more["group"] + shift])
    return out


def _pair_data(pairs: dict, grip_points: np.ndarray) -> _PairData:
    """The pairs of :func:`_hand_pairs` as tensors, clouds centred; ``grip_points`` ``(P, G, 3)``
    the hand-frame point sets their preshape indices point into."""
    grip = torch.as_tensor(grip_points, dtype=torch.float32)
    clouds = torch.as_tensor(pairs["clouds"])
    centroids = clouds.mean(dim=1)
    centred = clouds - centroids[:, None, :]
    arrays = {k: torch.as_tensor(pairs[k]) for k in ("group", "pos", "pos_pre", "neg", "neg_pre")}
    return _PairData(grip, centred, centroids, arrays, pairs["group"])


def _progress_bar(groups: np.ndarray, cfg: TrainConfig):
    """A tqdm bar over every batch of every epoch."""
    from tqdm import tqdm

    per_epoch = len(group_batches(groups, cfg.batch, np.random.default_rng(0)))
    return tqdm(total=cfg.epochs * per_epoch, desc="train", unit="batch")


def _train_epoch(net: EnergyModel, opt, data: _PairData, batch: int, rng, bar) -> dict:
    """One pass of Adam over the training batches: ``{"loss", "pair_accuracy"}`` (pair-weighted
    means over the batches that ran)."""
    net.train()
    total, correct, seen = 0.0, 0, 0
    for idx_np in group_batches(data.groups, batch, rng):
        pair = data.energies(net, idx_np)
        if pair is None:
            continue
        e_pos, e_neg = pair
        loss = F.softplus(e_pos - e_neg).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        total += float(loss.detach()) * len(idx_np)
        correct += int((e_pos < e_neg).sum())
        seen += len(idx_np)
        if bar is not None:
            bar.update()
            bar.set_postfix(loss=f"{total / seen:.3f}")
    return {"loss": total / seen, "pair_accuracy": correct / seen}


def _epoch_line(row: dict, validated: bool) -> str:
    """The progress line of one epoch's history row."""
    return f"epoch {row['epoch']}: loss {row['loss']:.4f}, pairs {row['pair_accuracy']:.3f}" + (
        f", val AUROC {row['val_auroc']:.3f}, ranking {row['val_ranking_accuracy']:.3f}"
        if validated
        else ""
    )


def _summary(
    cfg: TrainConfig, pairs: dict, val_shards: list[dict], train_time_s: float, history: list
) -> dict:
    """The training's settings, data and outcome (stored in the model's config)."""
    return {
        "variant": cfg.variant,
        "epochs": cfg.epochs,
        "batch": cfg.batch,
        "lr": cfg.lr,
        "weight_decay": cfg.weight_decay,
        "seed": cfg.seed,
        "train_groups": len(pairs["names"]),
        "train_pairs": len(pairs["group"]),
        "validation_groups": [group_name(s) for s in val_shards],
        "train_time_s": train_time_s,
        "batchnorm_recalibrated": True,
        "final": history[-1] if history else {},
    }


__all__ = ["TrainConfig", "TrainResult", "auroc", "evaluate_groups", "object_subset", "train"]
