"""Where a result came from: the git commit of the checkout this package runs from.

Experiment runs (``runs.json``) and data shards (``meta.source``) record it, so a record that no
longer replans can be traced to the code that made it.
"""

from __future__ import annotations

from pathlib import Path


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


__all__ = ["source_commit"]
