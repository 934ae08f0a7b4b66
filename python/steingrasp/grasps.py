"""Grasp sets and the ``steingrasp.grasps/1`` JSON grasp file.

A grasp pose is the pose of the gripper's hand body frame in the cloud's frame ("world", +z up,
metres): the hand's +z axis is the approach direction (palm towards fingertips), the fingers
close along its ±y axis and its origin is at the flange. The tool-centre point (TCP) is a fixed
point of the hand frame, read from the gripper's description (``gripper.json`` "tcp";
``(0, 0, 0.1029)`` m for the Franka hand).

File layout (grasps best first)::

    {"format": "steingrasp.grasps/1", "frame": str, "gripper": str, "method": str,
     "seed": int | null,
     "grasps": [{"pose": 4x4 row-major nested list, "tcp": [x, y, z], "width": float,
                 "score": float, "matching_error": float | null, "energy": float | null,
                 "collision_free": bool}, ...],
     "timing_s": {str: float},
     "meta": {...}}            # optional, free-form JSON object
"""

from __future__ import annotations

import copy
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from steingrasp.io import atomic_write

__all__ = ["GRASP_FORMAT", "GraspSet", "default_tcp", "pose_from_tq", "tq_from_pose"]

#: Value of the ``"format"`` key of a grasp file.
GRASP_FORMAT = "steingrasp.grasps/1"


def default_tcp(gripper: str | None = None) -> np.ndarray:
    """The TCP ``(3,)`` in the hand frame of ``gripper`` (default: the bundled default hand),
    from its description."""
    from .grippers import DEFAULT_GRIPPER, description_tcp

    return description_tcp(gripper or DEFAULT_GRIPPER)


def _known_tcp(gripper: str | None) -> np.ndarray | None:
    """The TCP of a gripper this installation has a description of, else None (a grasp file
    may name a gripper that is not installed here)."""
    try:
        return default_tcp(gripper)
    except (ValueError, OSError):
        return None


_ORTHO_TOL = 1e-6
_TCP_TOL = 1e-6  # metres; slack for tcp vs pose consistency in files
_TOP_KEYS = ("format", "frame", "gripper", "method", "seed", "grasps", "timing_s")
_GRASP_KEYS = ("pose", "tcp", "width", "score", "matching_error", "energy", "collision_free")


# --------------------------------------------------------------------------------------------
# rotations


def pose_from_tq(t, q) -> np.ndarray:
    """Build homogeneous poses from translations and quaternions.

    Parameters
    ----------
    t : (n, 3) or (3,) array_like of float
        Translations, metres.
    q : (n, 4) or (4,) array_like of float
        Quaternions ``(w, x, y, z)``; normalised here, must be non-zero.

    Returns
    -------
    (n, 4, 4) float64 ndarray, or (4, 4) for unbatched input
        Poses ``[[R, t], [0, 0, 0, 1]]`` mapping the local frame into the parent frame.
    """
    t = np.asanyarray(t, dtype=np.float64)
    q = np.asanyarray(q, dtype=np.float64)
    single = t.ndim == 1 and q.ndim == 1
    t, q = np.atleast_2d(t), np.atleast_2d(q)
    if t.ndim != 2 or t.shape[1] != 3:
        raise ValueError(f"t must have shape (n, 3), got {t.shape}")
    if q.ndim != 2 or q.shape[1] != 4 or len(q) != len(t):
        raise ValueError(f"q must have shape ({len(t)}, 4), got {q.shape}")
    norm = np.linalg.norm(q, axis=1)
    if not np.all(np.isfinite(norm) & (norm > 1e-12)):
        raise ValueError("q must contain finite, non-zero quaternions")
    w, x, y, z = (q / norm[:, None]).T
    poses = np.zeros((len(t), 4, 4))
    poses[:, 0, 0] = 1 - 2 * (y * y + z * z)
    poses[:, 0, 1] = 2 * (x * y - w * z)
    poses[:, 0, 2] = 2 * (x * z + w * y)
    poses[:, 1, 0] = 2 * (x * y + w * z)
    poses[:, 1, 1] = 1 - 2 * (x * x + z * z)
    poses[:, 1, 2] = 2 * (y * z - w * x)
    poses[:, 2, 0] = 2 * (x * z - w * y)
    poses[:, 2, 1] = 2 * (y * z + w * x)
    poses[:, 2, 2] = 1 - 2 * (x * x + y * y)
    poses[:, :3, 3] = t
    poses[:, 3, 3] = 1.0
    return poses[0] if single else poses


def tq_from_pose(poses) -> tuple[np.ndarray, np.ndarray]:
    """Split homogeneous poses into translations and unit quaternions.

    Parameters
    ----------
    poses : (n, 4, 4) or (4, 4) array_like of float
        Poses with rotation blocks that are (close to) proper rotations.

    Returns
    -------
    t : (n, 3) float64 ndarray, or (3,) for unbatched input
        Translations.
    q : (n, 4) float64 ndarray, or (4,) for unbatched input
        Unit quaternions ``(w, x, y, z)`` with ``w >= 0``.
    """
    poses = np.asanyarray(poses, dtype=np.float64)
    single = poses.ndim == 2
    if single:
        poses = poses[None]
    if poses.ndim != 3 or poses.shape[1:] != (4, 4):
        raise ValueError(f"poses must have shape (n, 4, 4), got {poses.shape}")
    q = _quat_from_rotmat(poses[:, :3, :3])
    t = poses[:, :3, 3].copy()
    return (t[0], q[0]) if single else (t, q)


def _quat_from_rotmat(r: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotations -> (n, 4) unit quaternions (w, x, y, z), w >= 0 (Shepperd)."""
    trace = np.trace(r, axis1=1, axis2=2)
    diag = np.stack([trace, r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]], axis=1)
    # Divide by the largest of |w|, |x|, |y|, |z| to stay accurate near 180 degrees.
    case = np.argmax(diag, axis=1)
    largest = np.take_along_axis(diag, case[:, None], axis=1)[:, 0]
    s = 2.0 * np.sqrt(np.maximum(1.0 + 2.0 * largest - trace, 1e-300))  # s = 4 * largest
    q = np.empty((len(r), 4))
    for k in range(4):
        m = case == k
        if m.any():
            q[m] = _shepperd_case(k, r[m], s[m])
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 0] < 0] *= -1.0
    return q


def _shepperd_case(k: int, r: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Quaternion components for Shepperd case k, with s = 4 * (the largest component)."""
    a = (r[:, 2, 1] - r[:, 1, 2]) / s
    b = (r[:, 0, 2] - r[:, 2, 0]) / s
    c = (r[:, 1, 0] - r[:, 0, 1]) / s
    xy = (r[:, 0, 1] + r[:, 1, 0]) / s
    xz = (r[:, 0, 2] + r[:, 2, 0]) / s
    yz = (r[:, 1, 2] + r[:, 2, 1]) / s
    quarter = s / 4.0
    if k == 0:
        return np.stack([quarter, a, b, c], axis=1)
    if k == 1:
        return np.stack([a, quarter, xy, xz], axis=1)
    if k == 2:
        return np.stack([b, xy, quarter, yz], axis=1)
    return np.stack([c, xz, yz, quarter], axis=1)


# --------------------------------------------------------------------------------------------
# grasp set


@dataclass(eq=False)
class GraspSet:
    """A set of n grasps for one cloud, conventionally ordered best first.

    Parameters
    ----------
    poses : (n, 4, 4) float
        Hand-frame poses in ``frame`` (see module docstring); finite, proper rotations.
    widths : (n,) float
        Finger opening widths, metres, >= 0.
    scores : (n,) float
        Finite quality scores; higher is better.
    matching_errors : (n,) float
        Matching error of each grasp; NaN means unknown (written as null).
    collision_free : (n,) bool
        Whether each grasp passed the collision check.
    energies : (n,) float or None
        Planner energy of each grasp (NaN = unknown), or None when not computed.
    gripper, method : str
        Gripper name and the planner that produced the grasps.
    seed : int or None
        Random seed of the run, if any.
    frame : str
        Name of the frame poses are expressed in.
    tcp_local : (3,) float
        Tool-centre point in the hand frame, metres.
    timing_s : dict of str to float
        Wall-clock timings of the run's stages, seconds.
    meta : dict
        Free-form JSON-serialisable metadata.
    """

    poses: np.ndarray
    widths: np.ndarray
    scores: np.ndarray
    matching_errors: np.ndarray
    collision_free: np.ndarray
    energies: np.ndarray | None = None
    gripper: str = "franka_panda"
    method: str = "as-icp"
    seed: int | None = None
    frame: str = "world"
    tcp_local: np.ndarray = field(default_factory=default_tcp)
    timing_s: dict[str, float] = field(default_factory=dict)
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.poses = _check_poses(self.poses)
        n = len(self.poses)
        self.widths = _float_vector(self.widths, "widths", n)
        if np.any(self.widths < 0):
            raise ValueError("widths must be >= 0 (metres)")
        self.scores = _float_vector(self.scores, "scores", n)
        self.matching_errors = _float_vector(
            self.matching_errors, "matching_errors", n, allow_nan=True
        )
        if self.energies is not None:
            self.energies = _float_vector(self.energies, "energies", n, allow_nan=True)
        cf = np.asanyarray(self.collision_free)
        if cf.dtype != np.bool_ or cf.shape != (n,):
            raise ValueError(
                f"collision_free must be a bool array of shape ({n},), got {cf.dtype} {cf.shape}"
            )
        self.collision_free = cf
        for name in ("gripper", "method", "frame"):
            value = getattr(self, name)
            if not isinstance(value, str) or not value:
                raise ValueError(f"{name} must be a non-empty string, got {value!r}")
        if isinstance(self.seed, np.integer):
            self.seed = int(self.seed)
        if not _is_int_or_none(self.seed):
            raise ValueError(f"seed must be an int or None, got {self.seed!r}")
        self.tcp_local = _float_vector(self.tcp_local, "tcp_local", 3)
        self.timing_s = _check_timing(self.timing_s)
        self.meta = _check_meta(self.meta)

    # -- views --------------------------------------------------------------------------------

    def __len__(self) -> int:
        return len(self.poses)

    @property
    def positions(self) -> np.ndarray:
        """(n, 3) float: hand-frame origins (flange) in ``frame``."""
        return self.poses[:, :3, 3]

    @property
    def tcp(self) -> np.ndarray:
        """(n, 3) float: tool-centre points in ``frame`` (``pose @ tcp_local``)."""
        return self.poses[:, :3, :3] @ self.tcp_local + self.poses[:, :3, 3]

    @property
    def quaternions(self) -> np.ndarray:
        """(n, 4) float: hand orientations as unit quaternions (w, x, y, z), w >= 0."""
        return tq_from_pose(self.poses)[1]

    @property
    def approach(self) -> np.ndarray:
        """(n, 3) float: approach directions (hand +z axis) in ``frame``, unit length."""
        return self.poses[:, :3, 2]

    def __getitem__(self, index) -> GraspSet:
        """Select grasps by int, slice, integer index array or boolean mask; always a GraspSet."""
        if isinstance(index, (int, np.integer)) and not isinstance(index, bool):
            n = len(self)
            if not -n <= index < n:
                raise IndexError(f"grasp index {index} out of range for {n} grasps")
            index = [int(index)]
        elif not isinstance(index, slice):
            index = np.asanyarray(index)
            if index.dtype.kind not in "iub" or index.ndim != 1:
                raise IndexError("grasp index must be an int, a slice or a 1-D int/bool array")
        return self._select(index)

    def _select(self, index) -> GraspSet:
        return GraspSet(
            poses=self.poses[index],
            widths=self.widths[index],
            scores=self.scores[index],
            matching_errors=self.matching_errors[index],
            collision_free=self.collision_free[index],
            energies=None if self.energies is None else self.energies[index],
            gripper=self.gripper,
            method=self.method,
            seed=self.seed,
            frame=self.frame,
            tcp_local=self.tcp_local.copy(),
            timing_s=dict(self.timing_s),
            meta=copy.deepcopy(self.meta),
        )

    def sorted_by_score(self) -> GraspSet:
        """Return a copy sorted by descending score (best first); ties keep their order."""
        return self._select(np.argsort(-self.scores, kind="stable"))

    def top(self, k: int) -> GraspSet:
        """Return the first ``k`` grasps (the set is best first), all of them if fewer than k."""
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 0:
            raise ValueError(f"k must be a non-negative int, got {k!r}")
        return self[: int(k)]

    # -- serialisation ------------------------------------------------------------------------

    def to_dict(self) -> dict:
        """Return the grasp-file JSON object (grasps in their current order)."""
        tcp = self.tcp
        grasps = []
        for i in range(len(self)):
            grasps.append(
                {
                    "pose": self.poses[i].tolist(),
                    "tcp": tcp[i].tolist(),
                    "width": float(self.widths[i]),
                    "score": float(self.scores[i]),
                    "matching_error": _nan_to_none(self.matching_errors[i]),
                    "energy": None if self.energies is None else _nan_to_none(self.energies[i]),
                    "collision_free": bool(self.collision_free[i]),
                }
            )
        d = {
            "format": GRASP_FORMAT,
            "frame": self.frame,
            "gripper": self.gripper,
            "method": self.method,
            "seed": self.seed,
            "grasps": grasps,
            "timing_s": dict(self.timing_s),
        }
        if self.meta:
            d["meta"] = copy.deepcopy(self.meta)
        return d

    @classmethod
    def from_dict(cls, d) -> GraspSet:
        """Build a GraspSet from a grasp-file JSON object, checking it strictly.

        ``tcp_local`` is recovered from the grasps' ``tcp`` and ``pose`` (and must agree
        between grasps); with no grasps it defaults to the Franka TCP. An ``energy`` that is
        null for every grasp gives ``energies=None``.

        Raises
        ------
        ValueError
            If the format string, a key, a type or a shape is wrong, or poses are invalid.
        """
        if not isinstance(d, dict):
            raise ValueError(f"grasp file must be a JSON object, got {type(d).__name__}")
        if d.get("format") != GRASP_FORMAT:
            raise ValueError(
                f"unsupported grasp file format {d.get('format')!r} (expected {GRASP_FORMAT!r})"
            )
        _check_keys(d, _TOP_KEYS, ("meta",), "grasp file")
        for name in ("frame", "gripper", "method"):
            if not isinstance(d[name], str):
                raise ValueError(f"'{name}' must be a string, got {d[name]!r}")
        if not _is_int_or_none(d["seed"]):
            raise ValueError(f"'seed' must be an integer or null, got {d['seed']!r}")
        if not isinstance(d["grasps"], list):
            raise ValueError("'grasps' must be a list")
        if not isinstance(d["timing_s"], dict) or not all(
            _is_number(v) for v in d["timing_s"].values()
        ):
            raise ValueError("'timing_s' must be an object mapping names to numbers")
        if not isinstance(d.get("meta", {}), dict):
            raise ValueError("'meta' must be a JSON object")

        rows = [_parse_grasp(i, g) for i, g in enumerate(d["grasps"])]
        n = len(rows)
        poses = np.array([r[0] for r in rows], dtype=np.float64).reshape(n, 4, 4)
        tcp = np.array([r[1] for r in rows], dtype=np.float64).reshape(n, 3)
        energies = [r[6] for r in rows]
        gs = cls(
            poses=poses,
            widths=np.array([r[2] for r in rows], dtype=np.float64),
            scores=np.array([r[3] for r in rows], dtype=np.float64),
            matching_errors=np.array([_none_to_nan(r[4]) for r in rows], dtype=np.float64),
            collision_free=np.array([r[5] for r in rows], dtype=bool),
            energies=None
            if all(e is None for e in energies)
            else np.array([_none_to_nan(e) for e in energies], dtype=np.float64),
            gripper=d["gripper"],
            method=d["method"],
            seed=d["seed"],
            frame=d["frame"],
            tcp_local=_tcp_local_from(poses, tcp, _known_tcp(d["gripper"])),
            timing_s=d["timing_s"],
            meta=d.get("meta", {}),
        )
        return gs

    def save(self, path) -> None:
        """Write the grasp file (JSON, indent 2) atomically: temp file, then ``os.replace``."""
        text = json.dumps(self.to_dict(), indent=2, allow_nan=False) + "\n"
        atomic_write(path, text)

    @classmethod
    def load(cls, path) -> GraspSet:
        """Read and validate a grasp file; any problem is a ValueError naming ``path``."""
        p = Path(os.fspath(path))
        try:
            text = p.read_bytes().decode("utf-8")
            d = json.loads(text, parse_constant=_reject_constant)
            return cls.from_dict(d)
        except json.JSONDecodeError as exc:
            raise ValueError(
                f"cannot load grasp file '{p}': invalid JSON at line {exc.lineno} column "
                f"{exc.colno}: {exc.msg}"
            ) from exc
        except (OSError, ValueError) as exc:
            msg = " ".join(str(exc).split()) or type(exc).__name__
            raise ValueError(f"cannot load grasp file '{p}': {msg}") from exc


# --------------------------------------------------------------------------------------------
# validation helpers


def _check_poses(poses, label: str = "poses[{i}]") -> np.ndarray:
    """Return poses as (n, 4, 4) float64, or raise ValueError naming the first bad pose.

    ``label`` is formatted with the pose index ``i`` for error messages.
    """
    p = np.asanyarray(poses)
    if p.dtype.kind not in "iuf":
        raise ValueError(f"poses must be numeric, got dtype {p.dtype}")
    p = np.ascontiguousarray(p, dtype=np.float64)
    if p.ndim != 3 or p.shape[1:] != (4, 4):
        raise ValueError(f"poses must have shape (n, 4, 4), got {p.shape}")
    finite = np.isfinite(p).all(axis=(1, 2))
    if not finite.all():
        raise ValueError(f"{label.format(i=int(np.argmin(finite)))} has NaN or inf entries")
    last = np.abs(p[:, 3, :] - [0.0, 0.0, 0.0, 1.0]).max(axis=1, initial=0.0)
    if np.any(last > 1e-9):
        raise ValueError(f"{label.format(i=int(np.argmax(last)))}: last row must be [0, 0, 0, 1]")
    r = p[:, :3, :3]
    err = np.abs(r.transpose(0, 2, 1) @ r - np.eye(3)).max(axis=(1, 2), initial=0.0)
    if np.any(err > _ORTHO_TOL):
        i = int(np.argmax(err))
        raise ValueError(
            f"{label.format(i=i)}: rotation is not orthonormal (max |R^T R - I| = {err[i]:.3g})"
        )
    det = np.linalg.det(r) if len(r) else np.ones(0)
    if np.any(det < 0):
        i = int(np.argmin(det))
        raise ValueError(f"{label.format(i=i)}: rotation is a reflection (det < 0)")
    return p


def _float_vector(values, name: str, n: int, allow_nan: bool = False) -> np.ndarray:
    """Return values as a (n,) float64 array; finite unless allow_nan (then NaN, not inf)."""
    v = np.asanyarray(values)
    if v.dtype.kind not in "iuf":
        raise ValueError(f"{name} must be numeric, got dtype {v.dtype}")
    v = np.ascontiguousarray(v, dtype=np.float64)
    if v.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {v.shape}")
    bad = np.isinf(v) if allow_nan else ~np.isfinite(v)
    if bad.any():
        what = "inf" if allow_nan else "NaN or inf"
        raise ValueError(f"{name}[{int(np.argmax(bad))}] is {what}")
    return v


def _check_timing(timing) -> dict[str, float]:
    if not isinstance(timing, dict):
        raise ValueError(f"timing_s must be a dict, got {type(timing).__name__}")
    out = {}
    for key, value in timing.items():
        if not isinstance(key, str) or isinstance(value, bool):
            raise ValueError(f"timing_s must map str to float, got {key!r}: {value!r}")
        try:
            out[key] = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"timing_s[{key!r}] must be a number, got {value!r}") from None
        if not math.isfinite(out[key]):
            raise ValueError(f"timing_s[{key!r}] must be finite")
    return out


def _check_meta(meta) -> dict:
    if not isinstance(meta, dict):
        raise ValueError(f"meta must be a dict, got {type(meta).__name__}")
    try:
        # Fail at construction, not at save time, for things JSON cannot hold.
        json.dumps(meta, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"meta must be JSON-serialisable: {exc}") from None
    return meta


def _check_keys(d: dict, required, optional, what: str) -> None:
    missing = [k for k in required if k not in d]
    if missing:
        raise ValueError(f"{what} is missing key(s) {missing}")
    unknown = [k for k in d if k not in required and k not in optional]
    if unknown:
        raise ValueError(f"{what} has unknown key(s) {unknown}")


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _is_int_or_none(x) -> bool:
    return x is None or (isinstance(x, int) and not isinstance(x, bool))


def _is_number_list(x, n: int) -> bool:
    return isinstance(x, list) and len(x) == n and all(_is_number(v) for v in x)


def _parse_grasp(i: int, g) -> tuple:
    """Check one grasp object; return (pose, tcp, width, score, matching_error, cf, energy)."""
    if not isinstance(g, dict):
        raise ValueError(f"grasp {i}: must be a JSON object")
    _check_keys(g, _GRASP_KEYS, (), f"grasp {i}")
    pose = g["pose"]
    if not (isinstance(pose, list) and len(pose) == 4 and all(_is_number_list(r, 4) for r in pose)):
        raise ValueError(f"grasp {i}: 'pose' must be a 4x4 list of numbers")
    if not _is_number_list(g["tcp"], 3):
        raise ValueError(f"grasp {i}: 'tcp' must be a list of 3 numbers")
    for key in ("width", "score"):
        if not _is_number(g[key]):
            raise ValueError(f"grasp {i}: '{key}' must be a number, got {g[key]!r}")
    for key in ("matching_error", "energy"):
        if g[key] is not None and not _is_number(g[key]):
            raise ValueError(f"grasp {i}: '{key}' must be a number or null, got {g[key]!r}")
    if not isinstance(g["collision_free"], bool):
        raise ValueError(f"grasp {i}: 'collision_free' must be true or false")
    return (
        pose,
        g["tcp"],
        g["width"],
        g["score"],
        g["matching_error"],
        g["collision_free"],
        g["energy"],
    )


def _tcp_local_from(poses: np.ndarray, tcp: np.ndarray, known: np.ndarray | None) -> np.ndarray:
    """Recover the hand-frame TCP from world TCPs, checking all grasps agree; ``known`` is the
    named gripper's TCP if its description is installed (snapped to, and used when empty)."""
    if len(poses) == 0:
        return np.array(known) if known is not None else default_tcp()
    # Validate first so a bad rotation is reported as such, not as an inconsistent tcp.
    _check_poses(poses, label="grasp {i}: 'pose'")
    local = np.einsum("nji,nj->ni", poses[:, :3, :3], tcp - poses[:, :3, 3])
    dev = np.linalg.norm(local - local[0], axis=1)
    if np.any(dev > _TCP_TOL):
        i = int(np.argmax(dev))
        raise ValueError(
            f"grasp {i}: 'tcp' is inconsistent with its pose (differs by {dev[i]:.3g} m from "
            "the tool-centre point implied by grasp 0)"
        )
    # Snap to the gripper's known TCP to avoid carrying float noise through round trips.
    if known is not None and np.allclose(local[0], known, rtol=0.0, atol=1e-12):
        return np.array(known)
    return local[0]


def _nan_to_none(x) -> float | None:
    x = float(x)
    return None if math.isnan(x) else x


def _none_to_nan(x) -> float:
    return math.nan if x is None else float(x)


def _reject_constant(name: str):
    raise ValueError(f"non-standard JSON constant {name} (use null for unknown values)")
