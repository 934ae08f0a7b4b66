"""Saving point clouds: :func:`save_cloud` and one writer per format.

Each writer takes a binary file and a validated ``(n, 3)`` float64 cloud (metres, the frame
it is given in) and writes it; :func:`save_cloud` picks one by extension and writes atomically.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .atomic import atomic_write
from .cloud import _check_extension, _one_line, as_cloud
from .ply import _import_plyfile


def save_cloud(path, points) -> None:
    """Write a point cloud; the format follows the (case-insensitive) extension.

    ``.ply`` is binary little endian with float32 x/y/z, ``.pcd`` is ``DATA binary`` float32,
    ``.npy``/``.npz`` keep float64 (npz under key ``points``), ``.xyz``/``.txt`` are
    space-separated text with full float64 precision. The file is written atomically
    (temporary file + rename), so readers never see a partial file.

    Parameters
    ----------
    path : str or os.PathLike
        Destination file; its directory must exist.
    points : (n, 3) array_like of float
        Points in metres (validated with :func:`as_cloud`).

    Raises
    ------
    ValueError
        For invalid points, an unsupported extension or a failed write (message names path).
    """
    pts = as_cloud(points, name="points")
    p = Path(os.fspath(path))
    try:
        ext = _check_extension(p)
        atomic_write(p, lambda f: _WRITERS[ext](f, pts))
    except Exception as exc:
        raise ValueError(f"cannot save point cloud '{p}': {_one_line(exc)}") from exc


def _write_ply(f, pts: np.ndarray) -> None:
    plyfile = _import_plyfile()
    vertex = np.empty(len(pts), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4")])
    for i, c in enumerate("xyz"):
        vertex[c] = pts[:, i]
    element = plyfile.PlyElement.describe(vertex, "vertex")
    plyfile.PlyData([element], text=False, byte_order="<").write(f)


def _write_pcd(f, pts: np.ndarray) -> None:
    n = len(pts)
    header = (
        "# .PCD v0.7 - Point Cloud Data file format\n"
        "VERSION 0.7\n"
        "FIELDS x y z\n"
        "SIZE 4 4 4\n"
        "TYPE F F F\n"
        "COUNT 1 1 1\n"
        f"WIDTH {n}\n"
        "HEIGHT 1\n"
        "VIEWPOINT 0 0 0 1 0 0 0\n"
        f"POINTS {n}\n"
        "DATA binary\n"
    )
    f.write(header.encode("ascii"))
    f.write(np.ascontiguousarray(pts, dtype="<f4").tobytes())


def _write_npy(f, pts: np.ndarray) -> None:
    np.save(f, pts, allow_pickle=False)


def _write_npz(f, pts: np.ndarray) -> None:
    np.savez(f, points=pts)


def _write_text(f, pts: np.ndarray) -> None:
    # %.17g round-trips float64 exactly.
    np.savetxt(f, pts, fmt="%.17g", delimiter=" ")


_WRITERS = {
    ".ply": _write_ply,
    ".pcd": _write_pcd,
    ".npy": _write_npy,
    ".npz": _write_npz,
    ".xyz": _write_text,
    ".txt": _write_text,
}
