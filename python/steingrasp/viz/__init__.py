"""Pictures of point clouds and grasps, drawn with the real gripper meshes.

Everything is in the cloud's frame ("world": metres, +z up; the table, when known, is the plane
``z = table_z``). Grasp poses place the gripper's hand frame (see :mod:`steingrasp.grasps`) in
that frame. Gripper meshes come from a ``steingrasp.gripper/1`` description (the parsed
``gripper.json``), whose part vertices are given in the hand frame with the fingers closed.

Matplotlib is imported lazily and only through :class:`matplotlib.figure.Figure` and the Agg
canvas, never through pyplot, so a backend chosen by the caller is left alone and no window
ever opens.

Modules: :mod:`.grasp_plot` (:func:`render_grasps`), :mod:`.sheet` (:func:`render_views_sheet`),
:mod:`.meshes` (:func:`gripper_meshes`), :mod:`.figure` (figures, axes, the cloud and the table)
and :mod:`.geometry` (bounds, camera directions, draw order and shading).
"""

from __future__ import annotations

from .figure import DEFAULT_VIEWS
from .figure import MAX_DRAWN_POINTS as MAX_DRAWN_POINTS
from .figure import _style_axes as _style_axes
from .grasp_plot import render_grasps
from .meshes import gripper_meshes
from .sheet import render_views_sheet

__all__ = ["DEFAULT_VIEWS", "gripper_meshes", "render_grasps", "render_views_sheet"]
