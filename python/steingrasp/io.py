"""Point-cloud file input and output.

All clouds are returned as C-contiguous ``(n, 3) float64`` arrays of points in metres, in the
frame the file was written in (steingrasp assumes "world": +z up). Every reader funnels its
result through :func:`as_cloud`, and every failure is reported as a one-line ``ValueError``
that names the file.
"""

from __future__ import annotations

import os
import re
import secrets
from pathlib import Path

import numpy as np

__all__ = [
    "SUPPORTED_CLOUD_EXTENSIONS",
    "as_cloud",
    "atomic_write",
    "load_cloud",
    "save_cloud",
]

#: File extensions understood by :func:`load_cloud` and :func:`save_cloud` (lower case).
SUPPORTED_CLOUD_EXTENSIONS = (".ply", ".pcd", ".npy", ".npz", ".xyz", ".txt")

# Anything beyond 10 km is almost certainly millimetres (or garbage), not metres.
_MAX_ABS_COORD = 1e4

_NPY_MAGIC = b"\x93NUMPY"
_ZIP_MAGIC = b"PK"


# --------------------------------------------------------------------------------------------
# validation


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


# --------------------------------------------------------------------------------------------
# loading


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


# PCD (Point Cloud Library) format --------------------------------------------------------------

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


# NumPy ------------------------------------------------------------------------------------------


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


# Text -------------------------------------------------------------------------------------------

_TEXT_SEP = re.compile(r"[\s,]+")


def _read_text(path: Path) -> np.ndarray:
    text = path.read_bytes().decode("utf-8")
    rows = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        tokens = [t for t in _TEXT_SEP.split(line) if t]
        if len(tokens) < 3:
            raise ValueError(f"line {lineno}: expected at least 3 columns, got {len(tokens)}")
        try:
            rows.append([float(t) for t in tokens[:3]])
        except ValueError:
            raise ValueError(f"line {lineno}: non-numeric value in {line[:60]!r}") from None
    return np.array(rows, dtype=np.float64).reshape(-1, 3)


_READERS = {
    ".ply": _read_ply,
    ".pcd": _read_pcd,
    ".npy": _read_numpy,
    ".npz": _read_numpy,
    ".xyz": _read_text,
    ".txt": _read_text,
}


# --------------------------------------------------------------------------------------------
# saving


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


def atomic_write(path, content) -> Path:
    """Writes ``content`` to ``path`` atomically: a temporary file beside it, then a rename, so
    a reader (or a resumed run) never sees a half-written file.

    Parameters
    ----------
    path : str or path
    content : bytes, str (written as UTF-8), or a callable ``writer(binary_file)``

    The temporary file is created with ``os.open(..., 0o666)`` so the umask applies, unlike
    ``tempfile.mkstemp`` (mode 0600), and removed if writing fails.
    """
    path = Path(os.fspath(path))
    if isinstance(content, str):
        content = content.encode("utf-8")
    writer = content if callable(content) else (lambda f, data=content: f.write(data))
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666)
    try:
        with os.fdopen(fd, "wb") as f:
            writer(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        # Never leave a half-written temporary file behind.
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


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
