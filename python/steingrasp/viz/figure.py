"""Figure helpers shared by the pictures: pyplot-free figures, orthographic 3-D axes in the
world frame (metres, +z up), the cloud coloured by height, the table, argument checks and the
atomic PNG save.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from steingrasp.io import atomic_write

from .geometry import _depth_zorder

#: Default ``(elevation, azimuth)`` camera angles of :func:`~steingrasp.viz.render_grasps`, degrees.
DEFAULT_VIEWS = ((30.0, -60.0), (15.0, 30.0), (80.0, -90.0))

#: At most this many cloud points are drawn (a fixed-seed random subset beyond that).
MAX_DRAWN_POINTS = 20000

_CLOUD_CMAP = "cividis"
_TABLE_RGBA = (0.55, 0.42, 0.3, 0.18)
_CLOUD_SLABS = 12  # depth slabs of the cloud, so grippers interleave with it


def _check_table_z(table_z) -> float | None:
    if table_z is None:
        return None
    z = float(table_z)
    if not math.isfinite(z):
        raise ValueError(f"table_z must be finite or None, got {table_z!r}")
    return z


def _check_dpi(dpi) -> None:
    if isinstance(dpi, bool) or not isinstance(dpi, (int, float, np.number)) or not dpi > 0:
        raise ValueError(f"dpi must be a positive number, got {dpi!r}")


def _new_figure(figsize):
    """A pyplot-free Figure attached to an Agg canvas."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


def _add_3d_axes(fig, nrows: int, ncols: int, index: int):
    """A 3-D subplot with an orthographic camera and draw order left to us (see
    :func:`_depth_zorder`)."""
    return fig.add_subplot(
        nrows, ncols, index, projection="3d", computed_zorder=False, proj_type="ortho"
    )


def _height_norm(pts: np.ndarray):
    from matplotlib.colors import Normalize

    z0, z1 = float(pts[:, 2].min()), float(pts[:, 2].max())
    return Normalize(z0, z1 if z1 > z0 else z0 + 1e-3)


def _draw_table(ax, corners: np.ndarray) -> None:
    if not len(corners):
        return
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    table = Poly3DCollection([corners], facecolors=[_TABLE_RGBA], edgecolors=[(0.4, 0.3, 0.2)])
    table.set_linewidth(0.6)
    table.set_zorder(1.0)
    ax.add_collection3d(table)


def _draw_cloud(ax, pts, norm, eye, lo, hi, slabs: int = _CLOUD_SLABS) -> None:
    """Scatter (n, 3) world points coloured by height, in depth slabs so meshes interleave."""
    import matplotlib

    cmap = matplotlib.colormaps[_CLOUD_CMAP]
    size = 3.0 if len(pts) < 3000 else 1.5
    depth = pts @ eye
    order = np.argsort(depth)
    for chunk in np.array_split(order, min(slabs, len(pts))):
        p = pts[chunk]
        sc = ax.scatter(*p.T, c=cmap(norm(p[:, 2])), s=size, linewidths=0, depthshade=False)
        sc.set_zorder(_depth_zorder(p, eye, lo, hi))


def _style_axes(ax, lo, hi, elev, azim, fontsize: float = 7, zoom: float = 1.0) -> None:
    """Equal-aspect limits lo..hi (3,) metres, camera angles, labels in metres."""
    from matplotlib.ticker import MaxNLocator

    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(np.asarray(hi) - lo), zoom=zoom)
    ax.view_init(elev=elev, azim=azim)
    steep = abs(elev) > 60  # the z axis is seen end-on: its ticks would pile up, so none
    for name in ("x", "y", "z") if not steep else ("x", "y"):
        getattr(ax, f"set_{name}label")(f"{name} [m]", fontsize=fontsize, labelpad=-2)
        getattr(ax, f"{name}axis").set_major_locator(MaxNLocator(nbins=4))
    if steep:
        ax.set_zticks([])
    ax.zaxis.set_rotate_label(False)
    ax.tick_params(labelsize=fontsize - 1, pad=-1)
    ax.set_title(f"elev {elev:g}°, azim {azim:g}°", fontsize=fontsize + 1, pad=0)


def _add_height_colorbar(fig, norm) -> None:
    import matplotlib
    from matplotlib.cm import ScalarMappable

    cax = fig.add_axes((0.945, 0.2, 0.012, 0.6))
    mappable = ScalarMappable(norm=norm, cmap=matplotlib.colormaps[_CLOUD_CMAP])
    bar = fig.colorbar(mappable, cax=cax)
    bar.set_label("cloud height z [m]", fontsize=7)
    bar.ax.tick_params(labelsize=6)


def _save(fig, path, dpi) -> Path:
    """Write ``fig`` as PNG to ``path`` (parents created, atomic rename), then release it."""
    p = Path(os.fspath(path))
    p.parent.mkdir(parents=True, exist_ok=True)
    try:
        atomic_write(p, lambda f: fig.savefig(f, format="png", dpi=dpi))
    finally:
        fig.clear()
    return p
