"""Decimated visual meshes of the parts."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

from .config import PART_BODIES, VISUAL_FACE_BUDGET
from .description import part_dict
from .geometry import load_mesh
from .mjcf import Model


def decimate(mesh: trimesh.Trimesh, target_faces: int) -> trimesh.Trimesh:
    """Quadric decimation to about ``target_faces`` faces (no-op for small meshes).

    Parameters
    ----------
    mesh : Trimesh
        Input mesh.
    target_faces : int
        Desired face count.

    Returns
    -------
    Trimesh
        Decimated mesh in the same frame.
    """
    import fast_simplification

    if len(mesh.faces) <= target_faces:
        return mesh
    reduction = 1.0 - target_faces / len(mesh.faces)
    verts, faces = fast_simplification.simplify(
        mesh.vertices.astype(np.float64), mesh.faces.astype(np.int64), reduction
    )
    return trimesh.Trimesh(verts, faces, process=True)


def visual_parts(model: Model, meshdir: Path, signs: dict[str, int]) -> list[dict]:
    """Decimated visual meshes per part, hand body frame at q = 0.

    Every visual mesh is decimated on its own (its share of ``VISUAL_FACE_BUDGET`` grows with
    the square root of its face count), then the meshes of one body are merged. The part
    colour is the rgba of the material that covers the largest area of the part.

    Parameters
    ----------
    model : Model
        Parsed ``hand.xml``.
    meshdir : Path
        Directory holding the mesh files.
    signs : dict of str to int
        Part name -> closing sign.

    Returns
    -------
    list of dict
        ``{"name", "closing_sign", "rgba", "vertices" (n, 3), "faces" (m, 3)}`` per part.
    """
    visuals = [g for g in model.geoms if g.visual and g.kind == "mesh"]
    sources = {g.mesh: load_mesh(meshdir / g.mesh) for g in visuals}
    # Budget share ~ sqrt(face count): large meshes are decimated harder than small ones.
    weight = {k: np.sqrt(len(m.faces)) for k, m in sources.items()}
    scale = VISUAL_FACE_BUDGET / sum(weight[g.mesh] for g in visuals)
    small = {k: decimate(m, round(scale * weight[k])) for k, m in sources.items()}
    parts = []
    for part, body in PART_BODIES.items():
        meshes, areas = [], {}
        for g in (g for g in visuals if g.body == body):
            mesh = small[g.mesh].copy()
            mesh.vertices = mesh.vertices @ g.rotation.T + g.translation
            meshes.append(mesh)
            areas[g.material] = areas.get(g.material, 0.0) + mesh.area
        merged = trimesh.util.concatenate(meshes)
        rgba = model.materials[max(areas, key=areas.get)]
        parts.append(part_dict(part, signs[part], merged) | {"rgba": rgba})
    return parts
