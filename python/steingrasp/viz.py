"""Pictures of point clouds and grasps, drawn with the real gripper meshes.

Everything is in the cloud's frame ("world": metres, +z up; the table, when known, is the plane
``z = table_z``). Grasp poses place the gripper's hand frame (see :mod:`steingrasp.grasps`) in
that frame. Gripper meshes come from a ``steingrasp.gripper/1`` description (the parsed
``gripper.json``), whose part vertices are given in the hand frame with the fingers closed.

Matplotlib is imported lazily and only through :class:`matplotlib.figure.Figure` and the Agg
canvas, never through pyplot, so a backend chosen by the caller is left alone and no window
ever opens.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from steingrasp.grasps import GraspSet
from steingrasp.io import as_cloud, atomic_write

__all__ = ["DEFAULT_VIEWS", "gripper_meshes", "render_grasps", "render_views_sheet"]

#: Default ``(elevation, azimuth)`` camera angles of :func:`render_grasps`, degrees.
DEFAULT_VIEWS = ((30.0, -60.0), (15.0, 30.0), (80.0, -90.0))

#: At most this many cloud points are drawn (a fixed-seed random subset beyond that).
MAX_DRAWN_POINTS = 20000

_CLOUD_CMAP = "cividis"
_FREE_COLOUR = "#2ca02c"  # green: collision-free by the planner's flag
_HIT_COLOUR = "#d62728"  # red: in collision by the planner's flag
_OTHER_RGB = (0.35, 0.45, 0.85)  # translucent grippers of grasps ranked 2..top
_OTHER_ALPHA = 0.2
_EDGE_RGBA = (0.1, 0.1, 0.12, 0.25)  # thin dark edge of the best gripper
_DEFAULT_PART_RGBA = (0.75, 0.75, 0.78, 1.0)  # collision parts carry no colour
_TABLE_RGBA = (0.55, 0.42, 0.3, 0.18)
_CLOUD_SLABS = 12  # depth slabs of the cloud, so grippers interleave with it
_TOP_ZORDER = 1000.0
_SHEET_COLS = 4


# --------------------------------------------------------------------------------------------
# gripper geometry


def gripper_meshes(description: dict, pose, width: float, visual: bool = True) -> list[tuple]:
    """Place the gripper's part meshes for one grasp in the world frame.

    Parameters
    ----------
    description : dict
        Parsed ``steingrasp.gripper/1`` description (``gripper.json``). Uses ``closing_axis``,
        ``closed_gap`` and ``visual_parts`` (``visual=True``) or ``parts`` (``visual=False``).
    pose : (4, 4) array_like of float
        Hand-frame pose in the world frame: ``world = R @ p_hand + t``.
    width : float
        Finger opening, metres, >= 0. A part with closing sign ``s`` is moved by
        ``s * (width - closed_gap) / 2 * closing_axis`` in the hand frame before ``pose``.
    visual : bool
        Use the detailed visual meshes (True) or the coarse collision meshes (False).

    Returns
    -------
    list of (vertices, faces, rgba)
        One entry per part, in the description's order: ``vertices`` (k, 3) float64 in the
        world frame, ``faces`` (f, 3) int64 vertex indices, ``rgba`` a 4-tuple of floats in
        [0, 1] (a neutral grey for collision parts, which carry no colour).

    Raises
    ------
    ValueError
        For a malformed description, pose or width.
    """
    key = "visual_parts" if visual else "parts"
    axis, closed_gap = _closing_axis_and_gap(description)
    parts = description.get(key)
    if not isinstance(parts, list) or not parts:
        raise ValueError(f"gripper description needs a non-empty list {key!r}")
    pose = _check_pose(pose)
    width = _check_width(width)
    shift = (width - closed_gap) / 2.0 * axis
    meshes = []
    for part in parts:
        local, faces, sign, rgba = _part_arrays(part)
        world = (local + sign * shift) @ pose[:3, :3].T + pose[:3, 3]
        meshes.append((world, faces, rgba))
    return meshes


def _closing_axis_and_gap(description) -> tuple[np.ndarray, float]:
    """Return the unit (3,) closing axis (hand frame) and the closed gap in metres."""
    if not isinstance(description, dict):
        raise ValueError(f"gripper description must be a dict, got {type(description).__name__}")
    missing = [k for k in ("closing_axis", "closed_gap") if k not in description]
    if missing:
        raise ValueError(f"gripper description is missing key(s) {missing}")
    axis = np.asarray(description["closing_axis"], dtype=np.float64)
    norm = float(np.linalg.norm(axis)) if axis.shape == (3,) else 0.0
    if not math.isfinite(norm) or norm < 1e-9:
        raise ValueError(f"closing_axis must be a non-zero 3-vector, got {axis.tolist()}")
    gap = float(description["closed_gap"])
    if not math.isfinite(gap):
        raise ValueError(f"closed_gap must be finite, got {gap}")
    return axis / norm, gap


def _part_arrays(part) -> tuple[np.ndarray, np.ndarray, float, tuple]:
    """Return (vertices (k, 3), faces (f, 3), closing sign, rgba) of one description part."""
    name = part.get("name", "?") if isinstance(part, dict) else "?"
    try:
        verts = np.asarray(part["vertices"], dtype=np.float64)
        faces = np.asarray(part["faces"], dtype=np.int64)
        sign = float(part.get("closing_sign", 0))
        rgba = tuple(float(c) for c in part.get("rgba", _DEFAULT_PART_RGBA))
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ValueError(f"gripper part {name!r} is malformed: {exc}") from None
    if verts.ndim != 2 or verts.shape[1] != 3 or not np.isfinite(verts).all():
        raise ValueError(f"gripper part {name!r}: vertices must be finite, shape (k, 3)")
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise ValueError(f"gripper part {name!r}: faces must have shape (f, 3)")
    if faces.size and (faces.min() < 0 or faces.max() >= len(verts)):
        raise ValueError(f"gripper part {name!r}: face index out of range")
    if len(rgba) != 4:
        raise ValueError(f"gripper part {name!r}: rgba must have 4 entries")
    return verts, faces, sign, rgba


def _check_pose(pose) -> np.ndarray:
    p = np.asarray(pose, dtype=np.float64)
    if p.shape != (4, 4) or not np.isfinite(p).all():
        raise ValueError(f"pose must be a finite (4, 4) array, got shape {p.shape}")
    return p


def _check_width(width) -> float:
    w = float(width)
    if not math.isfinite(w) or w < 0:
        raise ValueError(f"width must be a finite opening >= 0 (metres), got {width!r}")
    return w


# --------------------------------------------------------------------------------------------
# public renderers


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
    if not isinstance(grasps, GraspSet):
        raise ValueError(f"grasps must be a GraspSet, got {type(grasps).__name__}")
    if isinstance(top, bool) or not isinstance(top, (int, np.integer)) or top < 0:
        raise ValueError(f"top must be a non-negative int, got {top!r}")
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
    fig.suptitle(_grasp_title(grasps, len(shown), title), fontsize=10)
    _add_grasp_legend(fig)
    _add_height_colorbar(fig, norm)
    fig.subplots_adjust(left=0.01, right=0.93, bottom=0.1, top=0.88, wspace=0.15)
    return _save(fig, path, dpi)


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


# --------------------------------------------------------------------------------------------
# argument checks


def _check_views(views) -> list[tuple[float, float]]:
    """Return views as a list of (elev, azim) float pairs, degrees; at least one."""
    try:
        out = [(float(e), float(a)) for e, a in views]
    except (TypeError, ValueError):
        raise ValueError(f"views must be a sequence of (elev, azim) pairs, got {views!r}") from None
    if not out or not np.isfinite(out).all():
        raise ValueError(f"views must hold at least one finite (elev, azim) pair, got {views!r}")
    return out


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


# --------------------------------------------------------------------------------------------
# geometry helpers


def _subsample(pts: np.ndarray, limit: int) -> np.ndarray:
    """Return at most ``limit`` rows of (n, 3) ``pts``: a fixed-seed subset, order kept."""
    if len(pts) <= limit:
        return pts
    keep = np.random.default_rng(0).choice(len(pts), size=limit, replace=False)
    return pts[np.sort(keep)]


def _table_corners(pts: np.ndarray, table_z: float | None) -> np.ndarray:
    """(4, 3) corners of a table rectangle under the (n, 3) cloud at z = table_z, or (0, 3)."""
    if table_z is None:
        return np.zeros((0, 3))
    lo, hi = pts[:, :2].min(axis=0), pts[:, :2].max(axis=0)
    margin = max(0.25 * float((hi - lo).max()), 0.02)
    (x0, y0), (x1, y1) = lo - margin, hi + margin
    return np.array([[x0, y0, table_z], [x1, y0, table_z], [x1, y1, table_z], [x0, y1, table_z]])


def _bounds(arrays) -> tuple[np.ndarray, np.ndarray]:
    """Padded (3,) lower and upper corners of all (k, 3) arrays; no axis thinner than 1 cm."""
    stacked = np.concatenate([a for a in arrays if len(a)])
    lo, hi = stacked.min(axis=0), stacked.max(axis=0)
    pad = 0.03 * float((hi - lo).max())
    centre = (lo + hi) / 2.0
    half = np.maximum((hi - lo) / 2.0 + pad, 0.005)
    return centre - half, centre + half


def _eye_direction(elev: float, azim: float) -> np.ndarray:
    """(3,) unit vector from the scene towards matplotlib's camera for (elev, azim) degrees."""
    e, a = math.radians(elev), math.radians(azim)
    return np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])


def _depth_zorder(points: np.ndarray, eye: np.ndarray, lo, hi) -> float:
    """Draw order of an artist at the centroid of (k, 3) ``points``: nearer is larger.

    ``computed_zorder`` is off, so the painter's order between collections is ours: a depth
    along the camera direction, normalised to about [-1, 1] and offset to stay above the table.
    """
    scale = float(np.linalg.norm(np.asarray(hi) - lo)) / 2.0
    centre = (np.asarray(lo) + hi) / 2.0
    return 10.0 + float((points.mean(axis=0) - centre) @ eye) / scale


def _face_shading(verts: np.ndarray, faces: np.ndarray, light: np.ndarray) -> np.ndarray:
    """(f,) brightness in [0.5, 1] of each face of a mesh lit from unit (3,) ``light``."""
    tri = verts[faces]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(normal, axis=1)
    cos = np.abs(normal @ light) / np.where(length > 0, length, 1.0)
    return 0.5 + 0.5 * np.where(length > 0, cos, 1.0)


def _facing(verts: np.ndarray, faces: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """(f,) bool: faces whose outward normal (counter-clockwise winding) faces the camera."""
    tri = verts[faces]
    return np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]) @ eye > 0


def _light_direction(eye: np.ndarray) -> np.ndarray:
    """(3,) unit light direction: from the camera, raised towards +z (world frame)."""
    light = eye + np.array([0.0, 0.0, 0.8])
    return light / np.linalg.norm(light)


# --------------------------------------------------------------------------------------------
# drawing helpers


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
