"""Grasp datasets: generation with AS-ICP and the MuJoCo evaluator, shards, and training pairs.

A *group* is one object seen from one view (docs/design.md): 4 yaws × 2 camera heights per object.
:func:`~steingrasp.data.generate.generate` writes one shard per group (see
:mod:`steingrasp.data.shards` for the format); :mod:`steingrasp.data.pairs` turns shards into the
positive/negative pairs the energy-based model trains on.
"""

from .generate import Group, generate, groups_for
from .shards import SHARD_FORMAT, load_shard, load_shards, merge_shards

__all__ = [
    "SHARD_FORMAT",
    "Group",
    "generate",
    "groups_for",
    "load_shard",
    "load_shards",
    "merge_shards",
]
