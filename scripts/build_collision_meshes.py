"""Builds the CoACD convex decompositions of the bundled example objects.

Writes ``assets/objects/<name>/collision/part_XX.obj`` and ``collision/meta.json`` (CoACD
version, settings, mesh SHA-256) for every ``assets/objects/<name>/mesh.stl``.

Usage: ``python scripts/build_collision_meshes.py [name ...]``
"""

from __future__ import annotations

import sys
import time

import trimesh
from steingrasp.assets import asset_dir
from steingrasp.sim.collision import coacd_meta, decompose, mesh_sha256, write_pieces


def main(names: list[str]) -> None:
    """Decomposes the named objects (all bundled ones when ``names`` is empty)."""
    root = asset_dir() / "objects"
    folders = [root / n for n in names] if names else sorted(root.iterdir())
    for folder in folders:
        mesh = folder / "mesh.stl"
        if not mesh.is_file():
            continue
        t0 = time.perf_counter()
        tm = trimesh.load(mesh, force="mesh")
        pieces = decompose(tm.vertices, tm.faces)
        write_pieces(folder / "collision", pieces, coacd_meta(mesh_sha256(mesh)))
        print(f"{folder.name}: {len(pieces)} pieces in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main(sys.argv[1:])
