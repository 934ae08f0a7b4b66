"""NumPy cloud reader: an ``(n, 3)`` array from a ``.npy`` file, or from a ``.npz`` archive
(key ``points``, or its only array), in the file's frame, metres. Nothing is unpickled.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

_NPY_MAGIC = b"\x93NUMPY"
_ZIP_MAGIC = b"PK"


def _read_numpy(path: Path) -> np.ndarray:
    """Read .npy or .npz by content (magic bytes), never unpickling anything."""
    with open(path, "rb") as f:
        magic = f.read(len(_NPY_MAGIC))
    if magic.startswith(_ZIP_MAGIC):
        return _read_npz(path)
    if magic != _NPY_MAGIC:
        raise ValueError("not a NumPy .npy/.npz file (bad magic bytes; empty or corrupted?)")
    arr = np.load(path, allow_pickle=False)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f".npy array must have shape (n, 3), got {arr.shape}")
    return arr


def _read_npz(path: Path) -> np.ndarray:
    with np.load(path, allow_pickle=False) as archive:
        keys = list(archive.files)
        if "points" in keys:
            key = "points"
        elif len(keys) == 1:
            key = keys[0]
        else:
            raise ValueError(
                f".npz archive needs a 'points' array or exactly one array; has keys {keys}"
            )
        arr = archive[key]
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f".npz array '{key}' must have shape (n, 3), got {arr.shape}")
    return arr
