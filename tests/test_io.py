"""Tests for steingrasp.io: point-cloud validation, loading and saving."""

from __future__ import annotations

import os
import pickle
import stat
import threading

import numpy as np
import plyfile
import pytest
from steingrasp.io import SUPPORTED_CLOUD_EXTENSIONS, as_cloud, load_cloud, save_cloud

F32_TOL = 1e-6  # float32 keeps ~7 significant digits; test clouds are within 1 m


@pytest.fixture
def cloud() -> np.ndarray:
    """(50, 3) float64 points in metres, with non-trivial decimals."""
    rng = np.random.default_rng(0)
    return rng.uniform(-0.5, 0.5, size=(50, 3)) + np.array([0.1, -0.2, 0.7])


def assert_load_error(path, *fragments: str) -> ValueError:
    """load_cloud(path) must raise a one-line ValueError naming path and all fragments."""
    with pytest.raises(ValueError) as info:
        load_cloud(path)
    msg = str(info.value)
    assert str(path) in msg
    assert "\n" not in msg
    reason = msg.replace(str(path), "").lower()  # test names in tmp_path must not count
    for frag in fragments:
        assert frag.lower() in reason, msg
    return info.value


# --------------------------------------------------------------------------------------------
# as_cloud


def test_as_cloud_returns_contiguous_float64():
    pts = np.arange(24, dtype=np.int32).reshape(4, 6)[:, ::2]  # non-contiguous ints
    out = as_cloud(pts)
    assert out.dtype == np.float64 and out.flags.c_contiguous
    np.testing.assert_array_equal(out, pts)
    assert as_cloud([[1, 2, 3]]).shape == (1, 3)


@pytest.mark.parametrize(
    ("points", "fragment"),
    [
        (np.zeros((5, 4)), "(n, 3)"),
        (np.zeros((5, 2)), "(n, 3)"),
        (np.zeros(3), "(n, 3)"),
        (np.zeros((2, 5, 3)), "(n, 3)"),
        (np.array([["a", "b", "c"]]), "numeric"),
        (np.array([[1, 2, 3]], dtype=object), "numeric"),
        (np.ones((2, 3), dtype=complex), "numeric"),
        (np.ones((2, 3), dtype=bool), "numeric"),
        ([[1, 2, 3], [1, 2]], "array-like"),
        (np.zeros((0, 3)), "at least 1"),
        (np.array([[0, 0, 0], [np.nan, 0, 0], [0, np.inf, 0]]), "2 of 3 rows"),
        (np.array([[0, 0, 0], [1e5, 0, 0]]), "metres"),
    ],
)
def test_as_cloud_rejects(points, fragment):
    with pytest.raises(ValueError) as info:
        as_cloud(points, name="my_points")
    assert "my_points" in str(info.value)
    assert fragment in str(info.value)


def test_as_cloud_min_points():
    as_cloud(np.zeros((3, 3)), min_points=3)
    with pytest.raises(ValueError, match="at least 4"):
        as_cloud(np.zeros((3, 3)), min_points=4)


# --------------------------------------------------------------------------------------------
# round trips: files written by other tools / by hand


@pytest.mark.parametrize(("text", "byte_order"), [(True, "="), (False, "<"), (False, ">")])
@pytest.mark.parametrize("coord_type", ["f4", "f8", "i4"])
def test_ply_written_by_plyfile(tmp_path, cloud, text, byte_order, coord_type):
    pts = np.round(cloud * 1000) if coord_type == "i4" else cloud
    vertex = np.empty(
        len(pts),
        dtype=[("x", coord_type), ("y", coord_type), ("z", coord_type), ("red", "u1")],
    )
    for i, c in enumerate("xyz"):
        vertex[c] = pts[:, i]
    vertex["red"] = 200
    face = np.array([([0, 1, 2],)], dtype=[("vertex_indices", "i4", (3,))])
    ply = plyfile.PlyData(
        [plyfile.PlyElement.describe(vertex, "vertex"), plyfile.PlyElement.describe(face, "face")],
        text=text,
        byte_order=byte_order,
    )
    path = tmp_path / "cloud.ply"
    ply.write(str(path))
    out = load_cloud(path)
    assert out.dtype == np.float64 and out.shape == pts.shape
    tol = {"f4": F32_TOL, "f8": 1e-12, "i4": 0.0}[coord_type]
    np.testing.assert_allclose(out, pts, atol=tol, rtol=0)


def _pcd_header(fields, sizes, types, counts, width, height, data):
    return (
        "# .PCD v0.7 - Point Cloud Data file format\n"
        "VERSION 0.7\n"
        f"FIELDS {' '.join(fields)}\n"
        f"SIZE {' '.join(map(str, sizes))}\n"
        f"TYPE {' '.join(types)}\n"
        f"COUNT {' '.join(map(str, counts))}\n"
        f"WIDTH {width}\nHEIGHT {height}\n"
        "VIEWPOINT 0 0 0 1 0 0 0\n"
        f"POINTS {width * height}\n"
        f"DATA {data}\n"
    ).encode("ascii")


def _pcd_records(pts):
    """Structured (n,) records x y z rgb normal[3] (COUNT 3) as PCL would write them."""
    rec = np.zeros(
        len(pts),
        dtype=[("x", "<f4"), ("rgb", "<u4"), ("y", "<f4"), ("z", "<f4"), ("n", "<f4", (3,))],
    )
    rec["x"], rec["y"], rec["z"] = pts.T
    rec["rgb"] = 0x00FF8800
    rec["n"] = [0.0, 0.0, 1.0]
    return rec


PCD_FIELDS = (["x", "rgb", "y", "z", "normal"], [4, 4, 4, 4, 4], list("FUFFF"), [1, 1, 1, 1, 3])


def test_pcd_binary_with_extra_fields(tmp_path, cloud):
    path = tmp_path / "cloud.pcd"
    header = _pcd_header(*PCD_FIELDS, width=len(cloud), height=1, data="binary")
    path.write_bytes(header + _pcd_records(cloud).tobytes())
    np.testing.assert_allclose(load_cloud(path), cloud, atol=F32_TOL, rtol=0)


def test_pcd_ascii_with_extra_fields(tmp_path, cloud):
    path = tmp_path / "cloud.pcd"
    header = _pcd_header(*PCD_FIELDS, width=len(cloud), height=1, data="ascii")
    lines = [f"{x:.8f} 4286595072 {y:.8f} {z:.8f} 0 0 1" for x, y, z in cloud]
    path.write_bytes(header + ("\n".join(lines) + "\n").encode())
    np.testing.assert_allclose(load_cloud(path), cloud, atol=1e-8, rtol=0)


@pytest.mark.parametrize("data", ["ascii", "binary"])
def test_pcd_organized_cloud_drops_nan_rows(tmp_path, data):
    width, height = 4, 3
    pts = np.arange(width * height * 3, dtype=np.float64).reshape(-1, 3) / 100
    holes = [1, 5, 6, 11]
    pts[holes] = np.nan
    path = tmp_path / "organized.pcd"
    header = _pcd_header(["x", "y", "z"], [4] * 3, ["F"] * 3, [1] * 3, width, height, data)
    if data == "binary":
        body = pts.astype("<f4").tobytes()
    else:
        body = "".join(f"{x} {y} {z}\n" for x, y, z in pts).encode()
    path.write_bytes(header + body)
    expected = np.delete(pts, holes, axis=0)
    np.testing.assert_allclose(load_cloud(path), expected, atol=F32_TOL, rtol=0)


def test_pcd_all_nan_raises(tmp_path):
    path = tmp_path / "holes.pcd"
    header = _pcd_header(["x", "y", "z"], [4] * 3, ["F"] * 3, [1] * 3, 2, 2, "binary")
    path.write_bytes(header + np.full((4, 3), np.nan, dtype="<f4").tobytes())
    assert_load_error(path, "NaN")


def test_npy_and_npz(tmp_path, cloud):
    np.save(tmp_path / "a.npy", cloud)
    np.testing.assert_array_equal(load_cloud(tmp_path / "a.npy"), cloud)
    np.savez(tmp_path / "b.npz", points=cloud, colors=np.zeros((50, 3)))
    np.testing.assert_array_equal(load_cloud(tmp_path / "b.npz"), cloud)
    np.savez_compressed(tmp_path / "c.npz", xyz=cloud.astype(np.float32))
    np.testing.assert_allclose(load_cloud(tmp_path / "c.npz"), cloud, atol=F32_TOL)


def test_xyz_and_txt(tmp_path, cloud):
    (tmp_path / "a.xyz").write_text(
        "".join(f"{x!r} {y!r}\t{z!r}  0.5\n" for x, y, z in cloud.tolist())
    )
    np.testing.assert_array_equal(load_cloud(tmp_path / "a.xyz"), cloud)
    text = "# exported by a scanner\n"
    text += "".join(f"{x!r}, {y!r},{z!r}, 255\n" for x, y, z in cloud[:25].tolist())
    text += "\n   # a comment in the middle\n"
    text += "".join(f"{x!r},{y!r},{z!r} # trailing\n" for x, y, z in cloud[25:].tolist())
    (tmp_path / "b.txt").write_text(text)
    np.testing.assert_array_equal(load_cloud(tmp_path / "b.txt"), cloud)


def test_extension_is_case_insensitive(tmp_path, cloud):
    path = tmp_path / "CLOUD.NPY"
    with open(path, "wb") as f:
        np.save(f, cloud)
    np.testing.assert_array_equal(load_cloud(path), cloud)


# --------------------------------------------------------------------------------------------
# round trips through save_cloud


@pytest.mark.parametrize("ext", SUPPORTED_CLOUD_EXTENSIONS + (".PLY",))
def test_save_load_round_trip(tmp_path, cloud, ext):
    path = tmp_path / f"out{ext}"
    save_cloud(path, cloud)
    out = load_cloud(path)
    assert out.shape == cloud.shape and out.dtype == np.float64
    np.testing.assert_allclose(out, cloud, atol=F32_TOL, rtol=0)
    assert sorted(os.listdir(tmp_path)) == [path.name]  # no temporary files left behind


def test_saved_ply_is_binary_little_endian_float32(tmp_path, cloud):
    path = tmp_path / "out.ply"
    save_cloud(path, cloud)
    ply = plyfile.PlyData.read(str(path))
    assert not ply.text and ply.byte_order == "<"
    assert [p.val_dtype for p in ply["vertex"].properties] == ["f4"] * 3


def test_saved_pcd_is_binary(tmp_path, cloud):
    path = tmp_path / "out.pcd"
    save_cloud(path, cloud)
    raw = path.read_bytes()
    assert b"\nDATA binary\n" in raw
    assert raw.endswith(cloud.astype("<f4").tobytes())


def test_save_rejects_bad_points_and_extension(tmp_path, cloud):
    with pytest.raises(ValueError, match="NaN"):
        save_cloud(tmp_path / "a.ply", np.full((3, 3), np.nan))
    with pytest.raises(ValueError, match=r"\.obj"):
        save_cloud(tmp_path / "a.obj", cloud)
    assert os.listdir(tmp_path) == []


# --------------------------------------------------------------------------------------------
# bad inputs


@pytest.mark.parametrize("ext", SUPPORTED_CLOUD_EXTENSIONS)
def test_empty_file(tmp_path, ext):
    path = tmp_path / f"empty{ext}"
    path.write_bytes(b"")
    assert_load_error(path)


@pytest.mark.parametrize("ext", SUPPORTED_CLOUD_EXTENSIONS)
def test_one_line_garbage(tmp_path, ext):
    path = tmp_path / f"garbage{ext}"
    path.write_bytes(b"hello world, this is not a point cloud\n")
    assert_load_error(path)


@pytest.mark.parametrize("ext", SUPPORTED_CLOUD_EXTENSIONS)
def test_binary_garbage(tmp_path, ext):
    path = tmp_path / f"noise{ext}"
    path.write_bytes(np.random.default_rng(1).bytes(4096))
    assert_load_error(path)


@pytest.mark.parametrize("byte_order", ["<", ">"])
def test_truncated_binary_ply(tmp_path, cloud, byte_order):
    vertex = np.array([tuple(p) for p in cloud], dtype=[("x", "f4"), ("y", "f4"), ("z", "f4")])
    path = tmp_path / "cut.ply"
    plyfile.PlyData(
        [plyfile.PlyElement.describe(vertex, "vertex")], text=False, byte_order=byte_order
    ).write(str(path))
    raw = path.read_bytes()
    path.write_bytes(raw[:-7])
    assert_load_error(path)


def test_truncated_binary_pcd(tmp_path, cloud):
    path = tmp_path / "cut.pcd"
    save_cloud(path, cloud)
    path.write_bytes(path.read_bytes()[:-5])
    assert_load_error(path, "truncated")


def test_truncated_ascii_pcd(tmp_path):
    path = tmp_path / "cut.pcd"
    header = _pcd_header(["x", "y", "z"], [4] * 3, ["F"] * 3, [1] * 3, 3, 1, "ascii")
    path.write_bytes(header + b"0 0 0\n1 1 1\n2 2")
    assert_load_error(path, "row 2 has 2 values")
    path.write_bytes(header + b"0 0 0\n1 1 1\n")
    assert_load_error(path, "2 rows", "POINTS 3")


def test_truncated_pcd_header(tmp_path, cloud):
    path = tmp_path / "cut.pcd"
    save_cloud(path, cloud)
    path.write_bytes(path.read_bytes()[:60])
    assert_load_error(path, "DATA")


def _write_compressed_pcd(path, columns: dict) -> None:
    """Write ``DATA binary_compressed`` with pypcd4, the library the reader delegates to."""
    from pypcd4 import Encoding, PointCloud

    names = tuple(columns)
    data = np.column_stack([np.asarray(v, dtype=np.float32) for v in columns.values()])
    cloud = PointCloud.from_points(data, names, tuple(np.float32 for _ in names))
    cloud.save(path, encoding=Encoding.BINARY_COMPRESSED)


def test_pcd_binary_compressed_written_by_pypcd4(tmp_path, cloud):
    path = tmp_path / "c.pcd"
    xyz = cloud.astype(np.float32)
    with_holes = xyz.copy()
    with_holes[::7] = np.nan  # organized clouds mark missing pixels with NaN
    intensity = np.arange(len(xyz), dtype=np.float32)
    _write_compressed_pcd(
        path,
        {
            "x": with_holes[:, 0],
            "intensity": intensity,
            "y": with_holes[:, 1],
            "z": with_holes[:, 2],
        },
    )
    assert b"DATA binary_compressed" in path.read_bytes()[:400]
    loaded = load_cloud(path)
    keep = ~np.isnan(with_holes).any(axis=1)
    np.testing.assert_array_equal(loaded, xyz[keep].astype(np.float64))


def test_pcd_binary_compressed_corrupted(tmp_path, cloud):
    path = tmp_path / "c.pcd"
    xyz = np.round(np.tile(cloud, (4, 1)), 2)  # pypcd4 writes binary when LZF cannot shrink it
    _write_compressed_pcd(path, {"x": xyz[:, 0], "y": xyz[:, 1], "z": xyz[:, 2]})
    good = path.read_bytes()
    start = good.index(b"binary_compressed\n") + len(b"binary_compressed\n")
    body = bytearray(good[start:])
    body[8:] = bytes(len(body) - 8)  # the LZF stream is zeros: undecodable
    path.write_bytes(good[:start] + bytes(body))
    assert_load_error(path, "binary_compressed", "corrupted")
    path.write_bytes(good[:-20])
    assert_load_error(path, "binary_compressed", "truncated")
    lying = (
        good[:start] + good[start : start + 4] + (10**9).to_bytes(4, "little") + good[start + 8 :]
    )
    path.write_bytes(lying)
    assert_load_error(path, "uncompressed", "expected")


def test_pcd_without_z_field(tmp_path):
    path = tmp_path / "xy.pcd"
    header = _pcd_header(["x", "y"], [4] * 2, ["F"] * 2, [1] * 2, 1, 1, "ascii")
    path.write_bytes(header + b"1 2\n")
    assert_load_error(path, "'z'")


def test_npy_wrong_shape(tmp_path):
    path = tmp_path / "flat.npy"
    np.save(path, np.zeros((10, 2)))
    assert_load_error(path, "(n, 3)", "(10, 2)")


class _Payload:
    """Pickles to a call of os.makedirs(target): proof that unpickling ran code."""

    def __init__(self, target):
        self.target = str(target)

    def __reduce__(self):
        return (os.makedirs, (self.target,))


def _evil_array(target) -> np.ndarray:
    arr = np.empty((1, 3), dtype=object)
    arr[0, 0] = _Payload(target)
    return arr


def test_npy_of_objects_is_not_unpickled(tmp_path):
    # The payload really executes when unpickled, so the checks below can fail.
    np.save(tmp_path / "probe.npy", _evil_array(tmp_path / "probe_ran"), allow_pickle=True)
    np.load(tmp_path / "probe.npy", allow_pickle=True)
    assert (tmp_path / "probe_ran").is_dir()

    np.save(tmp_path / "evil.npy", _evil_array(tmp_path / "npy_ran"), allow_pickle=True)
    assert_load_error(tmp_path / "evil.npy", "pickle")
    assert not (tmp_path / "npy_ran").exists()

    np.savez(tmp_path / "evil.npz", points=_evil_array(tmp_path / "npz_ran"))
    assert_load_error(tmp_path / "evil.npz", "pickle")
    assert not (tmp_path / "npz_ran").exists()


def test_raw_pickle_named_npy_is_rejected(tmp_path):
    path = tmp_path / "raw.npy"
    path.write_bytes(pickle.dumps(_Payload(tmp_path / "raw_ran")))
    assert_load_error(path)
    assert not (tmp_path / "raw_ran").exists()


def test_npz_with_two_unknown_keys(tmp_path):
    path = tmp_path / "two.npz"
    np.savez(path, foo=np.zeros((3, 3)), bar=np.zeros((3, 3)))
    assert_load_error(path, "'foo'", "'bar'", "points")


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("ext", [".npy", ".xyz", ".ply"])
def test_non_finite_values(tmp_path, cloud, ext, bad):
    pts = cloud.copy()
    pts[3, 1] = bad
    path = tmp_path / f"bad{ext}"
    if ext == ".npy":
        np.save(path, pts)
    elif ext == ".xyz":
        np.savetxt(path, pts)
    else:
        vertex = np.array([tuple(p) for p in pts], dtype=[("x", "f8"), ("y", "f8"), ("z", "f8")])
        plyfile.PlyData([plyfile.PlyElement.describe(vertex, "vertex")]).write(str(path))
    assert_load_error(path, "1 of 50 rows", "NaN or inf")


def test_pcd_inf_is_an_error_not_a_hole(tmp_path, cloud):
    path = tmp_path / "inf.pcd"
    header = _pcd_header(["x", "y", "z"], [4] * 3, ["F"] * 3, [1] * 3, 2, 1, "ascii")
    path.write_bytes(header + b"0 0 0\ninf 0 0\n")
    assert_load_error(path, "inf")


def test_millimetres_rejected(tmp_path, cloud):
    path = tmp_path / "mm.npy"
    np.save(path, cloud * 1e5)
    assert_load_error(path, "metres")


def test_text_with_too_few_columns(tmp_path):
    path = tmp_path / "short.xyz"
    path.write_text("0 0 0\n1 2\n")
    assert_load_error(path, "line 2")


def test_unknown_extension(tmp_path, cloud):
    path = tmp_path / "mesh.obj"
    path.write_text("v 0 0 0\n")
    err = assert_load_error(path, ".obj")
    for ext in SUPPORTED_CLOUD_EXTENSIONS:
        assert ext in str(err)


def test_missing_file(tmp_path):
    assert_load_error(tmp_path / "nope.ply", "no such file")


def test_directory(tmp_path):
    path = tmp_path / "dir.ply"
    path.mkdir()
    assert_load_error(path, "directory")


def test_atomic_write_takes_bytes_text_or_a_writer_and_leaves_nothing_on_failure(tmp_path):
    from steingrasp.io import atomic_write

    assert atomic_write(tmp_path / "a.bin", b"\x00\x01").read_bytes() == b"\x00\x01"
    assert atomic_write(tmp_path / "b.txt", "µ").read_text(encoding="utf-8") == "µ"
    atomic_write(tmp_path / "c.bin", lambda f: f.write(b"xyz"))
    assert (tmp_path / "c.bin").read_bytes() == b"xyz"

    def broken(f):
        f.write(b"half")
        raise RuntimeError("disk full")

    (tmp_path / "c.bin").write_bytes(b"old")
    with pytest.raises(RuntimeError):
        atomic_write(tmp_path / "c.bin", broken)
    assert (tmp_path / "c.bin").read_bytes() == b"old"  # the old file is untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.bin", "b.txt", "c.bin"]


# --------------------------------------------------------------------------------------------
# atomic_write on special files: written in place, never renamed over


def test_atomic_write_to_dev_full_raises_naming_it():
    from steingrasp.io import atomic_write

    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full here")
    # /dev/full accepts the bytes into the buffer and refuses them at flush: still an error.
    with pytest.raises(OSError, match="No space left on device") as info:
        atomic_write("/dev/full", b"grasps")
    assert info.value.filename == "/dev/full"
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)


def test_atomic_write_keeps_a_character_device_a_device():
    from steingrasp.io import atomic_write

    # As root, a rename over /dev/null would replace the device with a regular file.
    atomic_write("/dev/null", "nothing")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    assert not [n for n in os.listdir("/dev") if n.startswith(".null.")]  # no temporary file


def test_atomic_write_writes_a_fifo_directly(tmp_path):
    from steingrasp.io import atomic_write

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()), daemon=True)
    reader.start()
    atomic_write(fifo, lambda f: f.write(b"x" * 200_000))  # more than a pipe's buffer
    reader.join(timeout=10)
    assert got == [b"x" * 200_000]
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert [p.name for p in tmp_path.iterdir()] == ["pipe"]


def test_atomic_write_still_replaces_a_regular_file_atomically(tmp_path):
    from steingrasp.io import atomic_write

    target = tmp_path / "g.json"
    target.write_text("old")
    with open(target, encoding="utf-8") as before:  # a reader holding the old file
        atomic_write(target, "new")
        assert before.read() == "old"  # it still sees the whole old file: a rename, not a rewrite
    assert target.read_text() == "new"
    link = tmp_path / "link.json"
    link.symlink_to(target.name)
    atomic_write(link, "through the link")  # the file it names is replaced, the link kept
    assert link.is_symlink() and target.read_text() == "through the link"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.json", "link.json"]


def test_atomic_write_errors_name_the_target_not_the_temporary_file(tmp_path):
    from steingrasp.io import atomic_write

    target = tmp_path / "no" / "dir" / "g.json"
    with pytest.raises(FileNotFoundError) as info:
        atomic_write(target, "x")
    assert info.value.filename == str(target) and ".tmp" not in str(info.value)


def test_is_stdout_follows_the_links_to_descriptor_1(tmp_path):
    from steingrasp.io.atomic import STDOUT, is_stdout

    if not os.path.exists("/proc/self/fd"):
        pytest.skip("no /proc here")
    assert is_stdout(STDOUT) and is_stdout("/dev/fd/1") and is_stdout("/proc/self/fd/1")
    assert not is_stdout("/dev/stderr") and not is_stdout(tmp_path / "1")
