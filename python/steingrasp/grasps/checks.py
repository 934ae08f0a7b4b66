"""Checks of the arrays and fields of a :class:`~steingrasp.grasps.GraspSet`, shared with the
grasp-file parser: the ``_check_*`` ones return the checked value or raise a ValueError naming
the culprit; the ``_is_*`` predicates return a bool.
"""

from __future__ import annotations

import json
import math

import numpy as np

_ORTHO_TOL = 1e-6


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


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _is_int_or_none(x) -> bool:
    return x is None or (isinstance(x, int) and not isinstance(x, bool))
