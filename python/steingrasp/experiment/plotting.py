"""What every experiment plot shares: one colour per method, the same in every figure, and a
kernel density that stays on the [0, 1] range of success rates."""

from __future__ import annotations

import numpy as np

#: Sixteen qualitative colours that no two methods share: Okabe–Ito's eight (safe for colour-blind
#: readers), then eight of matplotlib's tab20 darks that are not near any of them.
PALETTE = (
    "#0072B2",
    "#E69F00",
    "#009E73",
    "#D55E00",
    "#CC79A7",
    "#56B4E9",
    "#F0E442",
    "#000000",
    "#8c564b",
    "#7f7f7f",
    "#bcbd22",
    "#9467bd",
    "#17becf",
    "#e377c2",
    "#2ca02c",
    "#d62728",
)


def canonical_methods() -> list[str]:
    """The naive baseline, then every registered planning method, in registry order: the order
    that fixes each method's colour."""
    from ..planning import METHODS

    return ["naive", *METHODS]


def method_colors(methods) -> dict[str, str]:
    """``{method: colour}``: registered methods keep the colour of their registry position in
    every figure; others (e.g. ``hybrid:frozen_group``) take the free colours in order.

    Raises ``ValueError`` when there are more methods than distinct colours.
    """
    methods = list(dict.fromkeys(methods))
    if len(methods) > len(PALETTE):
        raise ValueError(f"{len(methods)} methods, but only {len(PALETTE)} distinct colours")
    known = canonical_methods()
    colors = {m: PALETTE[known.index(m)] for m in methods if m in known[: len(PALETTE)]}
    free = iter(c for c in PALETTE if c not in colors.values())
    return {m: colors[m] if m in colors else next(free) for m in methods}


def bounded_kde(values, grid: np.ndarray, low: float = 0.0, high: float = 1.0) -> np.ndarray:
    """Gaussian kernel density of ``values`` (each in ``[low, high]``) evaluated on ``grid``,
    with the kernels reflected at both bounds so that no mass leaks outside the range: its
    integral over ``[low, high]`` is 1. Silverman's bandwidth, at least 5 % of the range.

    Parameters
    ----------
    values : (n,) array_like
        Samples, e.g. group success rates; n >= 1.
    grid : (g,) ndarray
        Where to evaluate; points outside ``[low, high]`` get density 0.
    """
    v = np.asarray(values, float)
    if v.size == 0:
        raise ValueError("bounded_kde needs at least one value")
    span = high - low
    h = max(1.06 * v.std() * len(v) ** -0.2, 0.05 * span) if len(v) > 1 else 0.1 * span
    centres = np.concatenate([v, 2 * low - v, 2 * high - v])  # the samples and their mirrors
    d = (grid[:, None] - centres[None, :]) / h
    density = np.exp(-0.5 * d * d).sum(axis=1) / (len(v) * h * np.sqrt(2 * np.pi))
    return np.where((grid >= low) & (grid <= high), density, 0.0)


def legend_outside(ax, **kwargs) -> None:
    """A legend right of the axes, so it never covers the data (figures need constrained
    layout to make room for it)."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, **kwargs)
