"""PLY cloud reader: the x/y/z properties of the ``vertex`` element (ascii or binary, any
numeric type) as an ``(n, 3)`` float64 array in the file's frame, metres. Also the lazy
``plyfile`` import shared with the PLY writer (:mod:`steingrasp.io.save`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _read_ply(path: Path) -> np.ndarray:
    plyfile = _import_plyfile()
    try:
        with open(path, "rb") as f:
            # Memory-mapped reading is ~1000x faster than plyfile's row-by-row fallback and
            # still checks the file size, so truncated bodies raise here.
            ply = plyfile.PlyData.read(f, mmap="c")
    except plyfile.PlyParseError as exc:
        raise ValueError(f"invalid PLY file: {exc}") from exc
    if "vertex" not in ply:
        raise ValueError("PLY file has no 'vertex' element")
    vertex = ply["vertex"]
    names = [prop.name for prop in vertex.properties]
    missing = [c for c in "xyz" if c not in names]
    if missing:
        raise ValueError(f"PLY vertex element lacks properties {missing}; has {names}")
    data = vertex.data
    for c in "xyz":
        if data[c].dtype.kind not in "iuf":
            raise ValueError(f"PLY vertex property '{c}' is not a numeric scalar")
    # column_stack copies, so nothing returned still refers to the memory map.
    return np.column_stack([data[c].astype(np.float64) for c in "xyz"])


def _import_plyfile():
    try:
        import plyfile
    except ImportError as exc:  # pragma: no cover - plyfile is a declared dependency
        raise ValueError("reading/writing .ply needs plyfile: pip install 'plyfile>=1,<2'") from exc
    return plyfile
