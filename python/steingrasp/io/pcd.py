"""PCD (Point Cloud Library) cloud reader.

Reads ``DATA ascii``, ``binary`` and ``binary_compressed`` files and returns the x/y/z fields
as an ``(n, 3)`` float64 array in the file's frame, metres. Rows with a NaN coordinate (the
holes of organized clouds) are dropped.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

_PCD_KEYS = (
    "VERSION",
    "FIELDS",
    "SIZE",
    "TYPE",
    "COUNT",
    "WIDTH",
    "HEIGHT",
    "VIEWPOINT",
    "POINTS",
    "DATA",
)
_PCD_DTYPES = {
    ("F", 4): "f4",
    ("F", 8): "f8",
    ("I", 1): "i1",
    ("I", 2): "i2",
    ("I", 4): "i4",
    ("I", 8): "i8",
    ("U", 1): "u1",
    ("U", 2): "u2",
    ("U", 4): "u4",
    ("U", 8): "u8",
}
_PCD_MAX_HEADER_LINES = 100


def _read_pcd(path: Path) -> np.ndarray:
    with open(path, "rb") as f:
        header = _read_pcd_header(f)
        body = f.read()
    fields, dtype, npoints, data_kind = _parse_pcd_header(header)
    if data_kind == "ascii":
        table = _parse_pcd_ascii(body, dtype, npoints)
    elif data_kind == "binary":
        table = _parse_pcd_binary(body, dtype, npoints)
    elif data_kind == "binary_compressed":
        table = _parse_pcd_compressed(path, body, dtype, npoints)
    else:
        raise ValueError(
            f"unknown PCD DATA type '{data_kind}' (expected ascii, binary or binary_compressed)"
        )
    xyz = np.column_stack([table[fields.index(c)].astype(np.float64) for c in "xyz"])
    # Organized clouds mark missing points with NaN; they are holes, not errors.
    keep = ~np.isnan(xyz).any(axis=1)
    if len(xyz) and not keep.any():
        raise ValueError(f"all {len(xyz)} PCD points are NaN")
    return xyz[keep]


def _read_pcd_header(f) -> dict[str, list[str]]:
    """Read header lines up to and including DATA; return {KEY: [values]}."""
    header: dict[str, list[str]] = {}
    for _ in range(_PCD_MAX_HEADER_LINES):
        raw = f.readline()
        if not raw:
            raise ValueError("PCD header ended before the DATA line (empty or truncated file)")
        line = raw.decode("ascii").strip()
        if not line or line.startswith("#"):
            continue
        key, *values = line.split()
        key = key.upper()
        if not raw.endswith(b"\n") and key != "DATA":
            raise ValueError("PCD header ended before the DATA line (truncated file)")
        if key not in _PCD_KEYS:
            raise ValueError(f"not a PCD file: unexpected header entry '{key[:40]}'")
        if key in header:
            raise ValueError(f"PCD header entry {key} appears twice")
        header[key] = values
        if key == "DATA":
            return header
    raise ValueError(f"PCD header has no DATA line within {_PCD_MAX_HEADER_LINES} lines")


def _parse_pcd_header(header: dict[str, list[str]]) -> tuple[list[str], np.dtype, int, str]:
    """Return (field names, per-point record dtype, number of points, DATA kind)."""
    for key in ("FIELDS", "SIZE", "TYPE", "DATA"):
        if not header.get(key):
            raise ValueError(f"PCD header lacks {key}")
    fields = header["FIELDS"]
    sizes = _pcd_ints(header, "SIZE")
    types = [t.upper() for t in header["TYPE"]]
    counts = _pcd_ints(header, "COUNT") if "COUNT" in header else [1] * len(fields)
    if not len(fields) == len(sizes) == len(types) == len(counts):
        raise ValueError(
            f"PCD header FIELDS/SIZE/TYPE/COUNT lengths differ "
            f"({len(fields)}/{len(sizes)}/{len(types)}/{len(counts)})"
        )
    for c in "xyz":
        if c not in fields:
            raise ValueError(f"PCD file has no '{c}' field; FIELDS are {fields}")
    # Duplicate names (PCL pads with several '_' fields) are fine: index by position.
    items = []
    for i, (size, typ, count) in enumerate(zip(sizes, types, counts, strict=True)):
        code = _PCD_DTYPES.get((typ, size))
        if code is None or count < 1:
            raise ValueError(
                f"PCD field '{fields[i]}' has invalid TYPE/SIZE/COUNT {typ}/{size}/{count}"
            )
        items.append((f"f{i}", "<" + code, (count,)))
    if "POINTS" in header:
        npoints = _pcd_ints(header, "POINTS")[0]
    elif "WIDTH" in header:
        height = _pcd_ints(header, "HEIGHT")[0] if "HEIGHT" in header else 1
        npoints = _pcd_ints(header, "WIDTH")[0] * height
    else:
        raise ValueError("PCD header lacks POINTS and WIDTH")
    if npoints < 0:
        raise ValueError(f"PCD header has a negative point count {npoints}")
    return fields, np.dtype(items), npoints, header["DATA"][0].lower()


def _pcd_ints(header: dict[str, list[str]], key: str) -> list[int]:
    try:
        return [int(v) for v in header[key]]
    except ValueError:
        raise ValueError(f"PCD header {key} must be integers, got {header[key]}") from None


def _parse_pcd_ascii(body: bytes, dtype: np.dtype, npoints: int) -> list[np.ndarray]:
    """Return one (npoints,) array per field, holding that field's first element."""
    ncols = [dtype[i].shape[0] for i in range(len(dtype))]
    rows = [line.split() for line in body.decode("ascii").splitlines() if line.strip()]
    if len(rows) != npoints:
        raise ValueError(f"PCD ascii data has {len(rows)} rows, header says POINTS {npoints}")
    width = sum(ncols)
    for i, row in enumerate(rows):
        if len(row) != width:
            raise ValueError(f"PCD ascii data row {i} has {len(row)} values, expected {width}")
    try:
        values = np.array(rows, dtype=np.float64).reshape(npoints, width)
    except ValueError:
        raise ValueError("PCD ascii data contains non-numeric values") from None
    starts = np.concatenate([[0], np.cumsum(ncols)[:-1]]).astype(int)
    return [values[:, s] for s in starts]


def _parse_pcd_binary(body: bytes, dtype: np.dtype, npoints: int) -> list[np.ndarray]:
    """Return one (npoints,) array per field, holding that field's first element."""
    need = npoints * dtype.itemsize
    if len(body) < need:
        raise ValueError(
            f"PCD binary data is truncated: {len(body)} bytes, expected {need} for "
            f"{npoints} points of {dtype.itemsize} bytes"
        )
    records = np.frombuffer(body, dtype=dtype, count=npoints)
    return [records[name][:, 0] for name in dtype.names]


def _parse_pcd_compressed(path: Path, body: bytes, dtype: np.dtype, npoints: int) -> list:
    """Decode ``DATA binary_compressed`` (what PCL's ``savePCDFileBinaryCompressed`` writes:
    two uint32 sizes, then LZF-compressed columns) with pypcd4, a maintained PCD library.

    The sizes are checked against the header first, so a corrupted file can neither make the
    codec allocate an absurd buffer nor return a cloud of the wrong length.
    """
    if len(body) < 8:
        raise ValueError("PCD binary_compressed data is truncated: no size header")
    compressed, uncompressed = np.frombuffer(body[:8], dtype="<u4")
    need = npoints * dtype.itemsize
    if uncompressed != need:
        raise ValueError(
            f"PCD binary_compressed data says {uncompressed} bytes uncompressed, expected "
            f"{need} for {npoints} points of {dtype.itemsize} bytes"
        )
    if compressed > len(body) - 8:
        raise ValueError(
            f"PCD binary_compressed data is truncated: {len(body) - 8} bytes, header says "
            f"{compressed}"
        )
    if npoints == 0:
        return [np.zeros(0) for _ in range(len(dtype))]
    from pypcd4 import PointCloud  # lazy: pydantic's import costs ~0.1 s

    try:
        cloud = PointCloud.from_path(path)
    except Exception as err:  # the codec and pydantic raise assorted types
        reason = " ".join(str(err).split())  # one line, whatever the codec wrote
        raise ValueError(f"PCD binary_compressed data is corrupted ({reason})") from None
    names = cloud.fields
    if len(names) != len(dtype):
        raise ValueError(f"PCD reader returned {len(names)} fields, header has {len(dtype)}")
    columns = cloud.pc_data
    return [np.asarray(columns[name]).reshape(npoints, -1)[:, 0] for name in columns.dtype.names]
