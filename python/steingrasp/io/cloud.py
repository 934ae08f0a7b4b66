"""Point-cloud validation and the cloud file extensions :mod:`steingrasp.io` understands.

A valid cloud is a C-contiguous ``(n, 3) float64`` array of finite points in metres, in the
frame of its source (steingrasp assumes "world": +z up).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: File extensions understood by :func:`load_cloud` and :func:`save_cloud` (lower case).
SUPPORTED_CLOUD_EXTENSIONS = (".ply", ".pcd", ".npy", ".npz", ".xyz", ".txt")

# Anything beyond 10 km is almost certainly millimetres (or garbage), not metres.
_MAX_ABS_COORD = 1e4


def as_cloud(points, name: str = "cloud", min_points: int = 1) -> np.ndarray:
    """Validate a point cloud and return it as a C-contiguous float64 array.

    Parameters
    ----------
    points : (n, 3) array_like of real numbers
        Points in metres, one per row.
    name : str
        Name of the argument, used in error messages.
    min_points : int
        Minimum number of points required.

    Returns
    -------
    (n, 3) float64 ndarray
        C-contiguous; shares memory with ``points`` when no conversion was needed.

    Raises
    ------
    ValueError
        If ``points`` is not numeric, is not of shape ``(n, 3)``, has fewer than ``min_points``
        rows, contains NaN/inf, or has coordinates beyond 1e4 (not metres).
    """
    if isinstance(min_points, bool) or not isinstance(min_points, (int, np.integer)):
        raise ValueError(f"min_points must be an integer, got {min_points!r}")
    try:
        arr = np.asanyarray(points)
    except Exception as exc:  # ragged nested lists and the like
        raise ValueError(f"{name} is not array-like: {_one_line(exc)}") from exc
    if arr.dtype.kind not in "iuf":
        raise ValueError(f"{name} must be a numeric array, got dtype {arr.dtype}")
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n, 3), got {arr.shape}")
    if arr.shape[0] < min_points:
        raise ValueError(f"{name} has {arr.shape[0]} points, at least {min_points} required")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    bad_rows = ~np.isfinite(arr).all(axis=1)
    if bad_rows.any():
        raise ValueError(
            f"{name} has {int(bad_rows.sum())} of {arr.shape[0]} rows with NaN or inf values"
        )
    if arr.size and np.abs(arr).max() > _MAX_ABS_COORD:
        raise ValueError(
            f"{name} has coordinates up to {np.abs(arr).max():.6g}; coordinates must be in "
            f"metres (|x| <= {_MAX_ABS_COORD:g})"
        )
    return arr


def _one_line(exc: BaseException) -> str:
    """Return an exception message squeezed onto one line, with its type as fallback."""
    msg = " ".join(str(exc).split())
    return msg or type(exc).__name__


def _extension(path: Path) -> str:
    return path.suffix.lower()


def _check_extension(path: Path) -> str:
    ext = _extension(path)
    if ext not in SUPPORTED_CLOUD_EXTENSIONS:
        shown = f"'{ext}'" if ext else "no extension"
        raise ValueError(
            f"unsupported point-cloud file type ({shown}); supported: "
            + ", ".join(SUPPORTED_CLOUD_EXTENSIONS)
        )
    return ext
