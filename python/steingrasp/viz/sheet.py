"""The contact sheet of partial views: one small 3-D scatter per view, in the world frame
(metres, +z up), all with the same limits and camera.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from steingrasp.io import as_cloud

from .figure import (
    DEFAULT_VIEWS,
    MAX_DRAWN_POINTS,
    _add_3d_axes,
    _check_dpi,
    _check_table_z,
    _draw_cloud,
    _draw_table,
    _height_norm,
    _new_figure,
    _save,
    _style_axes,
)
from .geometry import _bounds, _eye_direction, _subsample, _table_corners

_SHEET_COLS = 4


def render_views_sheet(views, path, table_z: float | None = None, dpi: int = 100) -> Path:
    """Draw a contact sheet of partial views: one small 3-D scatter per view, 4 per row.

    All panels share the same axes limits and camera so the views can be compared.

    Parameters
    ----------
    views : list of (points, label)
        ``points`` (n, 3) array_like of float in the world frame, metres (n may be 0), and a
        short ``label`` shown above its panel.
    path : str or os.PathLike
        Output PNG file; missing parent directories are created.
    table_z : float or None
        Height of the table plane in the world frame, metres, or None for no table.
    dpi : int
        Resolution of the PNG.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    ValueError
        If ``views`` is empty, an entry is not a (points, label) pair, or a points array is
        not a finite (n, 3) array.
    """
    clouds, labels = _check_view_list(views)
    table_z = _check_table_z(table_z)
    _check_dpi(dpi)
    every = np.concatenate(clouds)
    if len(every) == 0:
        every = np.zeros((1, 3))
    table = _table_corners(every, table_z)
    lo, hi = _bounds([every, table])
    norm = _height_norm(every)
    ncols = min(_SHEET_COLS, len(clouds))
    nrows = math.ceil(len(clouds) / ncols)
    fig = _new_figure((3.2 * ncols, 3.2 * nrows + 0.5))
    eye = _eye_direction(*DEFAULT_VIEWS[0])
    limit = max(1, MAX_DRAWN_POINTS // len(clouds))
    for k, (pts, label) in enumerate(zip(clouds, labels, strict=True)):
        ax = _add_3d_axes(fig, nrows, ncols, k + 1)
        _draw_table(ax, table)
        if len(pts):
            _draw_cloud(ax, _subsample(pts, limit), norm, eye, lo, hi, slabs=1)
        else:
            ax.text2D(0.5, 0.5, "empty view", transform=ax.transAxes, ha="center")
        _style_axes(ax, lo, hi, *DEFAULT_VIEWS[0], fontsize=6)
        ax.set_title(f"{label} ({len(pts)} pts)", fontsize=8)
    fig.suptitle(f"{len(clouds)} partial views (points coloured by height)", fontsize=10)
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.03, top=0.9, wspace=0.1, hspace=0.15)
    return _save(fig, path, dpi)


def _check_view_list(views) -> tuple[list[np.ndarray], list[str]]:
    """Split a list of (points (n, 3), label) pairs into clouds and labels."""
    if not isinstance(views, (list, tuple)) or not views:
        raise ValueError("views must be a non-empty list of (points, label) pairs")
    clouds, labels = [], []
    for i, item in enumerate(views):
        if not isinstance(item, (list, tuple)) or len(item) != 2:
            raise ValueError(f"views[{i}] must be a (points, label) pair")
        clouds.append(as_cloud(item[0], name=f"views[{i}] points", min_points=0))
        labels.append(str(item[1]))
    return clouds, labels
