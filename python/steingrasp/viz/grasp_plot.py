"""Grasp pictures: a cloud and its best grasps, drawn with the real gripper meshes, from
several viewpoints (world frame: metres, +z up; grasp poses place the hand frame in it).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from steingrasp.grasps import GraspSet
from steingrasp.io import as_cloud

from .figure import (
    DEFAULT_VIEWS,
    MAX_DRAWN_POINTS,
    _add_3d_axes,
    _add_height_colorbar,
    _check_dpi,
    _check_table_z,
    _draw_cloud,
    _draw_table,
    _height_norm,
    _new_figure,
    _save,
    _style_axes,
)
from .geometry import (
    _bounds,
    _depth_zorder,
    _eye_direction,
    _face_shading,
    _facing,
    _light_direction,
    _subsample,
    _table_corners,
)
from .meshes import gripper_meshes

_FREE_COLOUR = "#2ca02c"  # green: collision-free by the planner's flag
_HIT_COLOUR = "#d62728"  # red: in collision by the planner's flag
_OTHER_RGB = (0.35, 0.45, 0.85)  # translucent grippers of grasps ranked 2..top
_OTHER_ALPHA = 0.2
_EDGE_RGBA = (0.1, 0.1, 0.12, 0.25)  # thin dark edge of the best gripper
_TOP_ZORDER = 1000.0


def render_grasps(
    cloud,
    grasps: GraspSet,
    description: dict,
    path,
    top: int = 5,
    table_z: float | None = None,
    title: str | None = None,
    views=DEFAULT_VIEWS,
    dpi: int = 120,
) -> Path:
    """Draw a cloud and its best grasps, with the real gripper, from several viewpoints.

    Each panel shows the cloud (points coloured by height), the first ``top`` grasps of
    ``grasps`` (taken to be ordered best first) as gripper meshes, a marker with the rank
    number at each grasp's TCP (green: collision-free by the planner's flag, red: not), and the
    table as a translucent rectangle when ``table_z`` is given. The best grasp is opaque in its
    material colours, the others translucent blue. An empty GraspSet draws the cloud alone,
    noted "no grasps".

    Parameters
    ----------
    cloud : (n, 3) array_like of float
        Points in the world frame, metres; at most 20000 of them (a fixed random subset) are
        drawn.
    grasps : GraspSet
        Grasps in the cloud's frame, best first; ``grasps.tcp`` gives the marker positions.
    description : dict
        Parsed ``steingrasp.gripper/1`` description of the gripper (``gripper.json``).
    path : str or os.PathLike
        Output PNG file; missing parent directories are created.
    top : int
        Number of grasps to draw, >= 0.
    table_z : float or None
        Height of the table plane in the world frame, metres, or None for no table.
    title : str or None
        Optional first title line; a second line always gives the method, the number of grasps
        and the best grasp's width and score.
    views : sequence of (elev, azim)
        Camera angles in degrees, one panel each.
    dpi : int
        Resolution of the PNG.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    ValueError
        If ``cloud`` is not a finite (n, 3) array with n >= 1, ``grasps`` is not a GraspSet, or
        ``top``, ``views``, ``table_z`` or the gripper description are invalid.
    """
    pts = _subsample(as_cloud(cloud, name="cloud"), MAX_DRAWN_POINTS)
    _check_grasps_and_top(grasps, top)
    views = _check_views(views)
    table_z = _check_table_z(table_z)
    _check_dpi(dpi)
    shown = grasps[: int(top)]
    meshes = [
        gripper_meshes(description, shown.poses[i], shown.widths[i]) for i in range(len(shown))
    ]
    table = _table_corners(pts, table_z)
    lo, hi = _bounds([pts, table] + [m[0] for g in meshes for m in g])

    fig = _new_figure((4.8 * len(views), 5.2))
    norm = _height_norm(pts)
    for k, view in enumerate(views):
        ax = _add_3d_axes(fig, 1, len(views), k + 1)
        _draw_grasp_panel(ax, view, pts, norm, table, meshes, shown, lo, hi)
        if len(grasps) == 0:
            ax.text2D(0.5, 0.92, "no grasps", transform=ax.transAxes, ha="center", fontsize=11)
    _finish_grasp_figure(fig, norm, _grasp_title(grasps, len(shown), title))
    return _save(fig, path, dpi)


def _check_grasps_and_top(grasps, top) -> None:
    """Raise ValueError unless ``grasps`` is a GraspSet and ``top`` a non-negative int."""
    if not isinstance(grasps, GraspSet):
        raise ValueError(f"grasps must be a GraspSet, got {type(grasps).__name__}")
    if isinstance(top, bool) or not isinstance(top, (int, np.integer)) or top < 0:
        raise ValueError(f"top must be a non-negative int, got {top!r}")


def _finish_grasp_figure(fig, norm, suptitle: str) -> None:
    """Add the title, the marker legend and the cloud-height colour bar (``norm``: heights in
    metres, world z) to a figure of :func:`render_grasps`, and lay out its panels."""
    fig.suptitle(suptitle, fontsize=10)
    _add_grasp_legend(fig)
    _add_height_colorbar(fig, norm)
    fig.subplots_adjust(left=0.01, right=0.93, bottom=0.1, top=0.88, wspace=0.15)


def _check_views(views) -> list[tuple[float, float]]:
    """Return views as a list of (elev, azim) float pairs, degrees; at least one."""
    try:
        out = [(float(e), float(a)) for e, a in views]
    except (TypeError, ValueError):
        raise ValueError(f"views must be a sequence of (elev, azim) pairs, got {views!r}") from None
    if not out or not np.isfinite(out).all():
        raise ValueError(f"views must hold at least one finite (elev, azim) pair, got {views!r}")
    return out


def _draw_grasp_panel(ax, view, pts, norm, table, meshes, shown: GraspSet, lo, hi) -> None:
    """Draw one view of :func:`render_grasps`.

    ``view`` is (elev, azim) in degrees, ``pts`` the (n, 3) world cloud, ``table`` the (4, 3)
    or (0, 3) table corners, ``meshes`` one :func:`gripper_meshes` list per grasp of
    ``shown`` (best first), and ``lo``, ``hi`` the (3,) world corners of the axes box.
    """
    elev, azim = view
    eye = _eye_direction(elev, azim)
    _draw_table(ax, table)
    _draw_cloud(ax, pts, norm, eye, lo, hi)
    for rank, parts in enumerate(meshes):
        _draw_gripper(ax, parts, rank == 0, eye, lo, hi)
    _draw_tcp_markers(ax, shown, eye, lo, hi)
    _style_axes(ax, lo, hi, elev, azim)


def _draw_gripper(ax, parts, best: bool, eye, lo, hi) -> None:
    """Add one grasp's (vertices, faces, rgba) part meshes, each as a shaded collection."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    light = _light_direction(eye)
    for verts, faces, rgba in parts:
        base = np.asarray(rgba[:3]) if best else np.asarray(_OTHER_RGB)
        alpha = rgba[3] if best else _OTHER_ALPHA
        if not best:
            # Translucent: only camera-facing faces, so overlaps do not double the alpha.
            faces = faces[_facing(verts, faces, eye)]
        shade = _face_shading(verts, faces, light)[:, None]
        colours = np.concatenate([base * shade, np.full((len(faces), 1), alpha)], axis=1)
        mesh = Poly3DCollection(verts[faces], facecolors=colours)
        if best:
            mesh.set_edgecolor(_EDGE_RGBA)
            mesh.set_linewidth(0.15)
        else:
            mesh.set_edgecolor("none")
        mesh.set_zorder(_depth_zorder(verts, eye, lo, hi))
        ax.add_collection3d(mesh)


def _draw_tcp_markers(ax, shown: GraspSet, eye, lo, hi) -> None:
    """Mark each grasp's TCP (world frame) with a flag-coloured dot and its 1-based rank.

    Better ranks are drawn later, so the best grasp's marker stays on top; rank numbers of
    nearby TCPs are stacked so they stay readable.
    """
    tcp = shown.tcp
    labels = _label_positions(tcp, eye, float(np.max(np.asarray(hi) - lo)))
    for rank, (point, at, ok) in enumerate(
        zip(tcp, labels, shown.collision_free, strict=True), start=1
    ):
        colour = _FREE_COLOUR if ok else _HIT_COLOUR
        order = _TOP_ZORDER - 2 * rank
        dot = ax.scatter(*point, c=[colour], s=36, edgecolors="black", linewidths=0.6)
        dot.set_zorder(order)
        label = ax.text(*at, f"  {rank}", color=colour, fontsize=9, fontweight="bold")
        label.set_zorder(order + 1)


def _label_positions(points: np.ndarray, eye: np.ndarray, extent: float) -> np.ndarray:
    """(k, 3) world anchors for labels of (k, 3) ``points``: each label is moved up the screen
    (orthographic camera looking along -``eye``) until it clears the labels placed before it.
    """
    up = np.array([0.0, 0.0, 1.0]) - eye[2] * eye
    if np.linalg.norm(up) < 1e-6:  # looking straight down: screen up is world +y
        up = np.array([0.0, 1.0, 0.0])
    up /= np.linalg.norm(up)
    right = np.cross(up, eye)
    step = 0.04 * extent
    placed: list[np.ndarray] = []
    out = np.array(points, dtype=np.float64)
    for i, p in enumerate(points):
        screen = np.array([p @ right, p @ up])
        while any(abs(screen[0] - q[0]) < step and abs(screen[1] - q[1]) < step for q in placed):
            screen[1] += step
        out[i] = p + (screen[1] - p @ up) * up
        placed.append(screen)
    return out


def _grasp_title(grasps: GraspSet, shown: int, title: str | None) -> str:
    if len(grasps) == 0:
        info = f"{grasps.method}: no grasps"
    else:
        info = (
            f"{grasps.method}: {len(grasps)} grasps, top {shown} shown; best: width "
            f"{1000 * grasps.widths[0]:.1f} mm, score {grasps.scores[0] + 0.0:.4g}"
        )
    return info if title is None else f"{title}\n{info}"


def _add_grasp_legend(fig) -> None:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    def dot(colour, label):
        return Line2D([], [], ls="", marker="o", mfc=colour, mec="black", label=label)

    handles = [
        dot(_FREE_COLOUR, "TCP: collision-free (planner flag)"),
        dot(_HIT_COLOUR, "TCP: in collision (planner flag)"),
        Patch(facecolor="white", edgecolor=_EDGE_RGBA[:3], label="#1 best grasp (opaque)"),
        Patch(
            facecolor=(*_OTHER_RGB, 0.4), edgecolor="none", label="#2.. other grasps (translucent)"
        ),
    ]
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=8, frameon=False)
