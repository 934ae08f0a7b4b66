"""The ``steingrasp.grasps/1`` grasp file: its JSON object from a grasp set, and the strict
parse of one back into :class:`~steingrasp.grasps.GraspSet` fields (layout in
:mod:`steingrasp.grasps`). Poses are ``(n, 4, 4)`` hand-frame poses in the file's ``frame``,
TCPs ``(n, 3)`` points in that frame, metres.
"""

from __future__ import annotations

import copy
import math

import numpy as np

from .checks import _check_poses, _is_int_or_none, _is_number
from .frames import _known_tcp, default_tcp

#: Value of the ``"format"`` key of a grasp file.
GRASP_FORMAT = "steingrasp.grasps/1"

_TCP_TOL = 1e-6  # metres; slack for tcp vs pose consistency in files
_TOP_KEYS = ("format", "frame", "gripper", "method", "seed", "grasps", "timing_s")
_GRASP_KEYS = ("pose", "tcp", "width", "score", "matching_error", "energy", "collision_free")


def _grasp_file_dict(gs) -> dict:
    """The grasp-file JSON object of GraspSet ``gs`` (grasps in their current order)."""
    tcp = gs.tcp
    grasps = []
    for i in range(len(gs)):
        grasps.append(
            {
                "pose": gs.poses[i].tolist(),
                "tcp": tcp[i].tolist(),
                "width": float(gs.widths[i]),
                "score": float(gs.scores[i]),
                "matching_error": _nan_to_none(gs.matching_errors[i]),
                "energy": None if gs.energies is None else _nan_to_none(gs.energies[i]),
                "collision_free": bool(gs.collision_free[i]),
            }
        )
    d = {
        "format": GRASP_FORMAT,
        "frame": gs.frame,
        "gripper": gs.gripper,
        "method": gs.method,
        "seed": gs.seed,
        "grasps": grasps,
        "timing_s": dict(gs.timing_s),
    }
    if gs.meta:
        d["meta"] = copy.deepcopy(gs.meta)
    return d


def _grasp_set_fields(d) -> dict:
    """Check grasp-file JSON object ``d`` strictly; return the GraspSet constructor arguments.

    Poses come as (n, 4, 4) and ``tcp_local`` as (3,) float64 arrays (see
    :meth:`~steingrasp.grasps.GraspSet.from_dict`).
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
    return dict(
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


def _check_keys(d: dict, required, optional, what: str) -> None:
    missing = [k for k in required if k not in d]
    if missing:
        raise ValueError(f"{what} is missing key(s) {missing}")
    unknown = [k for k in d if k not in required and k not in optional]
    if unknown:
        raise ValueError(f"{what} has unknown key(s) {unknown}")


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
