"""Point-cloud file input and output.

All clouds are returned as C-contiguous ``(n, 3) float64`` arrays of points in metres, in the
frame the file was written in (steingrasp assumes "world": +z up). Every reader funnels its
result through :func:`as_cloud`, and every failure is reported as a one-line ``ValueError``
that names the file.

Modules: :mod:`.cloud` (validation, supported extensions), :mod:`.load` (:func:`load_cloud`,
dispatching to the per-format readers :mod:`.ply`, :mod:`.pcd`, :mod:`.npy` and :mod:`.text`),
:mod:`.save` (:func:`save_cloud` and its writers) and :mod:`.atomic` (:func:`atomic_write`).
"""

from __future__ import annotations

from .atomic import atomic_write
from .cloud import SUPPORTED_CLOUD_EXTENSIONS, as_cloud
from .load import load_cloud
from .save import save_cloud

__all__ = [
    "SUPPORTED_CLOUD_EXTENSIONS",
    "as_cloud",
    "atomic_write",
    "load_cloud",
    "save_cloud",
]
