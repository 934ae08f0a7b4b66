"""The :class:`GraspSet` type: n grasps of one cloud, best first, with their poses, widths,
scores and flags (frames and file layout in :mod:`steingrasp.grasps`).
"""

from __future__ import annotations

import copy
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from steingrasp.io import atomic_write

from .checks import _check_meta, _check_poses, _check_timing, _float_vector, _is_int_or_none
from .frames import default_tcp, tq_from_pose
from .grasp_file import _grasp_file_dict, _grasp_set_fields, _reject_constant


@dataclass(eq=False)
class GraspSet:
    """A set of n grasps for one cloud, conventionally ordered best first.

    Parameters
    ----------
    poses : (n, 4, 4) float
        Hand-frame poses in ``frame`` (see :mod:`steingrasp.grasps`); finite, proper rotations.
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
        return _grasp_file_dict(self)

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
        return cls(**_grasp_set_fields(d))

    def save(self, path) -> None:
        """Write the grasp file (JSON, indent 2) with :func:`steingrasp.io.atomic_write`: a
        regular file atomically (temp file, then ``os.replace``), a device, a FIFO or
        ``/dev/stdout`` directly; a failed write raises OSError."""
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
