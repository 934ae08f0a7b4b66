"""Where a result came from: the git commit of the checkout this package runs from, and the
versions of the stack that decides a lift-and-shake verdict.

Experiment runs (``runs.json``, ``environment.json``, every shard) and data shards
(``meta.source``, ``meta.versions``) record both, so a record that no longer replans can be
traced to the code that made it, and a run is never extended under another simulator.
"""

from __future__ import annotations

import platform
from pathlib import Path

#: The lift-and-shake protocol's version (docs/evaluator.md, "Changes of protocol"): 1 the
#: first 1 s shake, 2 the grasp-pose penetration check and the 6.8 s shake, 3 a finger servo
#: that is stable without implicit damping and contact checks read over the last 0.05 s of
#: each hold (the verdict no longer depends on the MuJoCo release).
EVALUATOR_PROTOCOL = "lift-and-shake/3"
#: The distributions whose versions decide a verdict or a label; ``constraints.txt`` pins
#: each exactly.
PINNED_STACK = ("mujoco", "mujoco-core", "coacd", "trimesh", "numpy")


def source_commit() -> dict:
    """The git commit of the checkout this package runs from, and whether it has uncommitted
    changes (``{"commit": None}`` outside a git checkout)."""
    import subprocess

    root = Path(__file__).resolve().parents[2]
    try:
        head = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--", "python", "rust", "assets"],
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return {"commit": None}
    return {"commit": head, "dirty": bool(dirty)}


def stack_versions() -> dict:
    """``{distribution: version or None}`` of :data:`PINNED_STACK`, with the package's own
    version, the protocol and Python (read from the installed metadata: nothing is imported,
    so planning-only installs can call it)."""
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for name in ("steingrasp", *PINNED_STACK):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    out["protocol"] = EVALUATOR_PROTOCOL
    out["python"] = platform.python_version()
    return out


def stack_differences(recorded: dict | None, current: dict | None = None) -> list[str]:
    """The entries of :data:`PINNED_STACK` and the protocol where ``recorded`` differs from
    ``current`` (default: this environment), as ``"mujoco 4.1.0 -> 4.2.0"``; an unrecorded
    stack differs in everything."""
    current = stack_versions() if current is None else current
    recorded = recorded or {}
    keys = (*PINNED_STACK, "protocol")
    return [
        f"{k} {recorded.get(k)} -> {current.get(k)}"
        for k in keys
        if recorded.get(k) != current.get(k)
    ]


def require_same_stack(recorded: dict | None, where, what: str) -> None:
    """ValueError if ``recorded`` is not this environment's stack (:func:`stack_differences`):
    ``what`` made under one simulator and protocol is not extended under another."""
    diff = stack_differences(recorded)
    if diff:
        raise ValueError(
            f"{where} holds {what} made under another evaluator stack ({'; '.join(diff)}); "
            "they cannot be extended here. Install the pinned stack (constraints.txt) or use "
            "a new folder"
        )


__all__ = [
    "EVALUATOR_PROTOCOL",
    "PINNED_STACK",
    "require_same_stack",
    "source_commit",
    "stack_differences",
    "stack_versions",
]
