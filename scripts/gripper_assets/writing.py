"""Writing the assets: ``gripper.json``, ``SOURCE.md`` and the copied source files."""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
import re
import shutil
from pathlib import Path

from .config import DEFAULT_OUT, MJCF, MODULE, PACKAGE, SUBDIR
from .mjcf import Model


def package_version() -> str:
    """The installed version of the source package, or (rebuilding from the bundled copy without
    it) the version the bundled ``SOURCE.md`` records."""
    try:
        return importlib.metadata.version(PACKAGE)
    except importlib.metadata.PackageNotFoundError:
        text = (DEFAULT_OUT / "SOURCE.md").read_text()
        match = re.search(rf"`{PACKAGE}` ([0-9][^ ]*) \(PyPI\)", text)
        if match is None:
            raise
        return match.group(1)


def sha256(path: Path) -> str:
    """Hex sha256 of a file."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


def dump_json(data: dict, path: Path) -> None:
    """Write JSON with one short numeric array (vertex, face, rgba) per line.

    Parameters
    ----------
    data : dict
        JSON-serialisable data.
    path : Path
        Output file.
    """
    text = json.dumps(data, indent=1)
    text = re.sub(r"\[\s+([-0-9.e,\s]+?)\s+\]", lambda m: "[" + " ".join(m[1].split()) + "]", text)
    path.write_text(text + "\n")


def copy_sources(src: Path, out: Path, model: Model) -> list[str]:
    """Copy ``hand.xml``, ``LICENSE`` and the referenced meshes.

    Parameters
    ----------
    src : Path
        Menagerie ``franka_emika_panda`` directory.
    out : Path
        Output directory.
    model : Model
        Parsed ``hand.xml`` (its meshes are copied into ``out / meshdir``).

    Returns
    -------
    list of str
        Copied files, relative to ``out``.
    """
    files = [MJCF, "LICENSE"] + [f"{model.meshdir}/{f}" for f in model.mesh_files.values()]
    for rel in files:
        (out / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src / rel, out / rel)
    return files


def write_source_md(out: Path, files: list[str], date: str) -> None:
    """Write ``SOURCE.md`` with provenance and checksums.

    Parameters
    ----------
    out : Path
        Output directory (holding the copied and generated files).
    files : list of str
        Copied files, relative to ``out``.
    date : str
        ISO date recorded as the extraction date.
    """
    version = package_version()
    licence = (out / "LICENSE").read_text()
    assert "Apache License" in licence and "Version 2.0" in licence
    rows = "\n".join(f"| `{f}` | `{sha256(out / f)}` |" for f in files)
    text = f"""# Source of the Franka Panda hand assets

- Package: `{PACKAGE}` {version} (PyPI), Python module `{MODULE}`
- Path inside the package: `{SUBDIR}/`
  (MuJoCo Menagerie `franka_emika_panda`, derived from Franka Emika's `franka_description`)
- Licence: Apache-2.0 (see `LICENSE`, copied verbatim)
- Extracted: {date}
- Regenerate: `python scripts/build_gripper_assets.py` (from the repository root)

## Copied files (unmodified)

`hand.xml`, `LICENSE` and exactly the meshes `hand.xml` references (`meshdir="assets"`).
The OBJ files name a `material_0.mtl` that is not part of the model; MuJoCo ignores it and
the colours come from the MJCF materials.

| file | sha256 |
| --- | --- |
{rows}

## Generated files

| file | sha256 | by |
| --- | --- | --- |
| `gripper.json` | `{sha256(out / "gripper.json")}` | `scripts/build_gripper_assets.py` |

`gripper.json` (format `steingrasp.gripper/1`) is derived from the files above: convex hulls
of each body's collision geoms (meshes and fingertip pad boxes) at q = 0, decimated visual
meshes, the inner-surface point cloud, preshapes and SDF settings, all in the hand body frame.
"""
    (out / "SOURCE.md").write_text(text)
