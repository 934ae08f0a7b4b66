"""Loading point clouds: :func:`load_cloud` dispatches on the extension to a per-format reader
and validates its ``(n, 3)`` result with :func:`~steingrasp.io.cloud.as_cloud`.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .cloud import _check_extension, _one_line, as_cloud
from .npy import _read_numpy
from .pcd import _read_pcd
from .ply import _read_ply
from .text import _read_text


def load_cloud(path) -> np.ndarray:
    """Load a point cloud from a file, dispatching on the (case-insensitive) extension.

    Supported: ``.ply`` (ascii and binary, vertex x/y/z of any numeric type), ``.pcd``
    (DATA ascii, binary or binary_compressed; rows with NaN coordinates, used by organized
    clouds for missing points, are dropped), ``.npy`` (an ``(n, 3)`` array), ``.npz`` (key
    ``points``, or the only array), ``.xyz`` / ``.txt`` (whitespace- or comma-separated, first
    three columns, ``#`` comments).

    Parameters
    ----------
    path : str or os.PathLike
        File to read.

    Returns
    -------
    points : (n, 3) float64 ndarray
        Points in metres, in the file's frame, n >= 1.

    Raises
    ------
    ValueError
        One-line message containing ``path`` for any failure: missing file, unsupported
        extension, malformed/truncated content, or invalid points (see :func:`as_cloud`).
    """
    p = Path(os.fspath(path))
    try:
        ext = _check_extension(p)
        if not p.exists():
            raise ValueError("no such file")
        if p.is_dir():
            raise ValueError("is a directory, expected a point-cloud file")
        raw = _READERS[ext](p)
        if len(raw) == 0:
            raise ValueError("file contains no points")
        return as_cloud(raw, name="points")
    except Exception as exc:
        raise ValueError(f"cannot load point cloud '{p}': {_one_line(exc)}") from exc


_READERS = {
    ".ply": _read_ply,
    ".pcd": _read_pcd,
    ".npy": _read_numpy,
    ".npz": _read_numpy,
    ".xyz": _read_text,
    ".txt": _read_text,
}
