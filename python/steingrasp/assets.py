"""Where steingrasp's bundled assets (grippers, example objects, models) live.

The assets folder ships inside the package (``steingrasp/_assets``: in a checkout a link to the
repository's ``assets/``, in a wheel a copy of it); set ``STEINGRASP_ASSETS`` to use another one.
Derived caches (signed-distance grids) go to ``STEINGRASP_CACHE`` or ``~/.cache/steingrasp``.
"""

from __future__ import annotations

import os
from pathlib import Path

_PACKAGE_ASSETS = Path(__file__).resolve().parent / "_assets"
_REPO_ASSETS = Path(__file__).resolve().parents[2] / "assets"


def asset_dir() -> Path:
    """The assets folder; raises ``FileNotFoundError`` naming where it looked."""
    env = os.environ.get("STEINGRASP_ASSETS")
    if env:
        root = Path(env)
    else:
        # resolve(): in a checkout the link's target, so paths read as the repository's.
        root = _PACKAGE_ASSETS.resolve() if _PACKAGE_ASSETS.is_dir() else _REPO_ASSETS
    if not root.is_dir():
        raise FileNotFoundError(
            f"steingrasp assets not found at {root}; set STEINGRASP_ASSETS to the repository's "
            "assets/ folder"
        )
    return root


def cache_dir() -> Path:
    """The folder for derived caches (created on demand by the writers)."""
    env = os.environ.get("STEINGRASP_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "steingrasp"


def example_objects() -> list[str]:
    """Names of the bundled example objects (folders of ``assets/objects``)."""
    root = asset_dir() / "objects"
    return sorted(p.name for p in root.iterdir() if (p / "mesh.stl").is_file())


def example_mesh(name: str) -> Path:
    """Path of a bundled example mesh, e.g. ``example_mesh("006_mustard_bottle")``."""
    path = asset_dir() / "objects" / name / "mesh.stl"
    if not path.is_file():
        raise ValueError(
            f"unknown example object {name!r}; bundled: {', '.join(example_objects())}"
        )
    return path


def example_cloud(name: str, view: str = "yaw000_h0.70") -> Path:
    """Path of a bundled partial cloud of an example object (``assets/objects/<name>/views``)."""
    path = asset_dir() / "objects" / name / "views" / view / "cloud.ply"
    if not path.is_file():
        raise ValueError(f"no bundled view {view!r} of {name!r} at {path}")
    return path
