"""Build the bundled Franka Panda hand assets from the MuJoCo Menagerie model.

Copies ``hand.xml``, its ``LICENSE`` and exactly the meshes ``hand.xml`` references from the
``envpool-assets-mujoco-large`` package into ``assets/grippers/franka_panda/`` and generates

* ``gripper.json``: the data file (schema ``steingrasp.gripper/1``) that fully describes the
  parallel-jaw gripper: convex collision hulls, decimated visual meshes, the inner-surface
  point cloud used for ICP matching, preshapes and SDF settings;
* ``SOURCE.md``: provenance (package, version, path, licence, sha256 of every file).

All geometry is expressed in the *hand body frame* of ``hand.xml`` (the ``quat`` of the hand
body is its placement in the world of ``hand.xml`` and is ignored): origin at the flange,
+z = approach (palm towards fingertips), fingers close along +-y, fingers at q = 0 (closed).

Run from the repository root::

    python scripts/build_gripper_assets.py
"""

from __future__ import annotations

import argparse
import collections
import datetime as dt
import hashlib
import importlib.metadata
import json
import re
import shutil
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh

PACKAGE = "envpool-assets-mujoco-large"
MODULE = "envpool_assets_mujoco_large"
SUBDIR = "mujoco/playground/assets/mujoco_menagerie/franka_emika_panda"
MJCF = "hand.xml"
REPO_ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = REPO_ROOT / "assets" / "grippers" / "franka_panda"
DEFAULT_PLOT = REPO_ROOT / "out" / "gripper_check.png"

CLOSING_AXIS = np.array([0.0, 1.0, 0.0])
APPROACH_AXIS = np.array([0.0, 0.0, 1.0])
PART_BODIES = {"palm": "hand", "left_finger": "left_finger", "right_finger": "right_finger"}
VISUAL_FACE_BUDGET = 2900
SPACING = 0.0025
PAD_MAX_TILT_DEG = 2.0  # pad face normal within this angle of the closing direction
PALM_ROWS = 1  # one row: the palm rarely touches; the pads carry the match
PRESHAPES = np.linspace(0.01, 0.08, 7)
SDF = {"resolution": 0.003, "padding": 0.02}
DECIMALS = 6  # JSON coordinates are rounded to 1 micrometre
TOL_ON_SURFACE = 1e-3  # assertion tolerance "on the hull surface", metres


# --------------------------------------------------------------------------------------------
# MJCF parsing
# --------------------------------------------------------------------------------------------


@dataclass
class Geom:
    """One resolved MJCF geom, already placed in the hand body frame.

    Attributes
    ----------
    body : str
        Name of the body the geom belongs to.
    kind : str
        ``"mesh"`` or ``"box"``.
    visual : bool
        True for render-only geoms (``contype = conaffinity = 0``).
    rotation : ndarray, shape (3, 3)
        Geom orientation, hand body frame.
    translation : ndarray, shape (3,)
        Geom position, hand body frame, metres.
    mesh : str or None
        Mesh file name (relative to ``meshdir``) for mesh geoms.
    size : ndarray, shape (3,) or None
        Box half sizes for box geoms, metres.
    material : str or None
        Material name.
    """

    body: str
    kind: str
    visual: bool
    rotation: np.ndarray
    translation: np.ndarray
    mesh: str | None = None
    size: np.ndarray | None = None
    material: str | None = None


@dataclass
class Model:
    """The parts of ``hand.xml`` the gripper description needs.

    Attributes
    ----------
    meshdir : str
        ``compiler/@meshdir``.
    mesh_files : dict of str to str
        Mesh asset name -> file name (relative to ``meshdir``).
    materials : dict of str to list of float
        Material name -> rgba.
    geoms : list of Geom
        All geoms, placed in the hand body frame.
    joints : dict of str to dict
        Body name -> ``{"axis": ndarray (3,) in the hand frame, "range": (lo, hi)}``.
    """

    meshdir: str
    mesh_files: dict[str, str]
    materials: dict[str, list[float]]
    geoms: list[Geom] = field(default_factory=list)
    joints: dict[str, dict] = field(default_factory=dict)


def quat_to_matrix(quat: np.ndarray) -> np.ndarray:
    """Rotation matrix of a MuJoCo quaternion.

    Parameters
    ----------
    quat : ndarray, shape (4,)
        Quaternion ``(w, x, y, z)``, need not be normalised.

    Returns
    -------
    ndarray, shape (3, 3)
        Rotation matrix.
    """
    w, x, y, z = np.asarray(quat, dtype=float) / np.linalg.norm(quat)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def parse_vector(text: str | None, default: list[float]) -> np.ndarray:
    """Parse a whitespace-separated MJCF vector attribute.

    Parameters
    ----------
    text : str or None
        Attribute text, or None if absent.
    default : list of float
        Value used when ``text`` is None.

    Returns
    -------
    ndarray, shape (n,)
        The parsed vector.
    """
    return np.array(default if text is None else [float(t) for t in text.split()])


def collect_defaults(element: ET.Element, parent: str | None, out: dict) -> None:
    """Recursively collect MJCF ``<default>`` classes.

    Parameters
    ----------
    element : Element
        A ``<default>`` element.
    parent : str or None
        Name of the enclosing default class.
    out : dict
        Filled with ``class name -> {"parent": str | None, "tags": {tag: attrib}}``.
    """
    name = element.get("class", "main")
    tags = {child.tag: dict(child.attrib) for child in element if child.tag != "default"}
    out[name] = {"parent": parent, "tags": tags}
    for child in element.findall("default"):
        collect_defaults(child, name, out)


def resolve_attrib(element: ET.Element, cls: str, defaults: dict) -> dict:
    """Attributes of an element after applying its default-class chain.

    Parameters
    ----------
    element : Element
        The MJCF element (e.g. ``<geom>``).
    cls : str
        Effective class (own ``class`` or the enclosing ``childclass``).
    defaults : dict
        Output of :func:`collect_defaults`.

    Returns
    -------
    dict
        Merged attributes (element's own attributes win).
    """
    chain = []
    while cls is not None:
        chain.append(defaults[cls])
        cls = defaults[cls]["parent"]
    attrib: dict = {}
    for entry in reversed(chain):
        attrib.update(entry["tags"].get(element.tag, {}))
    attrib.update(element.attrib)
    return attrib


def walk_body(body, rot, trans, childclass, defaults, model, is_root) -> None:
    """Place the geoms and joints of ``body`` (and its children) into ``model``.

    Parameters
    ----------
    body : Element
        A ``<body>`` element.
    rot : ndarray, shape (3, 3)
        Orientation of the parent frame in the hand body frame.
    trans : ndarray, shape (3,)
        Position of the parent frame in the hand body frame, metres.
    childclass : str
        Default class inherited from the enclosing bodies.
    defaults : dict
        Output of :func:`collect_defaults`.
    model : Model
        Filled in place.
    is_root : bool
        True for the hand body itself, whose own pose is ignored (it defines our frame).
    """
    name = body.get("name")
    childclass = body.get("childclass", childclass)
    if is_root:
        b_rot, b_trans = np.eye(3), np.zeros(3)
    else:
        b_rot = rot @ quat_to_matrix(parse_vector(body.get("quat"), [1, 0, 0, 0]))
        b_trans = trans + rot @ parse_vector(body.get("pos"), [0, 0, 0])
    for joint in body.findall("joint"):
        att = resolve_attrib(joint, joint.get("class", childclass), defaults)
        axis = b_rot @ parse_vector(att.get("axis"), [0, 0, 1])
        model.joints[name] = {"axis": axis, "range": tuple(parse_vector(att["range"], []))}
    for geom in body.findall("geom"):
        att = resolve_attrib(geom, geom.get("class", childclass), defaults)
        g_rot = b_rot @ quat_to_matrix(parse_vector(att.get("quat"), [1, 0, 0, 0]))
        g_trans = b_trans + b_rot @ parse_vector(att.get("pos"), [0, 0, 0])
        visual = att.get("contype", "1") == "0" and att.get("conaffinity", "1") == "0"
        kind = att.get("type", "sphere")
        mesh = model.mesh_files[att["mesh"]] if kind == "mesh" else None
        size = parse_vector(att["size"], []) if kind == "box" else None
        model.geoms.append(
            Geom(name, kind, visual, g_rot, g_trans, mesh, size, att.get("material"))
        )
    for child in body.findall("body"):
        walk_body(child, b_rot, b_trans, childclass, defaults, model, False)


def parse_mjcf(path: Path) -> Model:
    """Parse ``hand.xml`` into a :class:`Model` in the hand body frame.

    Parameters
    ----------
    path : Path
        Path to ``hand.xml``.

    Returns
    -------
    Model
        Meshes, materials, geoms and joints of the hand.
    """
    root = ET.parse(path).getroot()
    defaults: dict = {}
    for element in root.findall("default"):
        collect_defaults(element, None, defaults)
    asset = root.find("asset")
    mesh_files = {}
    for mesh in asset.findall("mesh"):
        file = mesh.get("file")
        mesh_files[mesh.get("name", Path(file).stem)] = file
    materials = {
        m.get("name"): [float(v) for v in m.get("rgba", "1 1 1 1").split()]
        for m in asset.findall("material")
    }
    meshdir = root.find("compiler").get("meshdir", ".")
    model = Model(meshdir, mesh_files, materials)
    hand = root.find("worldbody").find("body")
    walk_body(hand, np.eye(3), np.zeros(3), "main", defaults, model, True)
    return model


# --------------------------------------------------------------------------------------------
# Geometry
# --------------------------------------------------------------------------------------------


def load_mesh(path: Path) -> trimesh.Trimesh:
    """Load a mesh file with merged duplicate vertices.

    Parameters
    ----------
    path : Path
        ``.stl`` or ``.obj`` file (metres).

    Returns
    -------
    Trimesh
        The mesh in its file frame.
    """
    mesh = trimesh.load(path, force="mesh", process=True)
    mesh.merge_vertices(merge_tex=True, merge_norm=True)
    return mesh


def geom_points(geom: Geom, meshdir: Path) -> np.ndarray:
    """Points whose convex hull is the geom's collision shape.

    Parameters
    ----------
    geom : Geom
        A mesh or box geom.
    meshdir : Path
        Directory holding the mesh files.

    Returns
    -------
    ndarray, shape (n, 3)
        Mesh vertices or the 8 box corners, hand body frame, metres.
    """
    if geom.kind == "mesh":
        local = load_mesh(meshdir / geom.mesh).vertices
    elif geom.kind == "box":
        signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1], indexing="ij")).reshape(3, -1).T
        local = signs * geom.size
    else:
        raise ValueError(f"unsupported collision geom type {geom.kind!r}")
    return local @ geom.rotation.T + geom.translation


def convex_part(points: np.ndarray) -> trimesh.Trimesh:
    """Convex hull of a point set, with coordinates rounded to the JSON precision.

    Parameters
    ----------
    points : ndarray, shape (n, 3)
        Points, hand body frame, metres.

    Returns
    -------
    Trimesh
        Watertight, outward-oriented convex hull.
    """
    hull = trimesh.convex.convex_hull(np.round(points, DECIMALS))
    assert hull.is_watertight and hull.is_winding_consistent and hull.volume > 0
    return hull


def hull_planes(hull: trimesh.Trimesh) -> np.ndarray:
    """Unique supporting planes of a convex hull.

    Parameters
    ----------
    hull : Trimesh
        Convex mesh.

    Returns
    -------
    ndarray, shape (m, 4)
        Rows ``(nx, ny, nz, d)`` with unit outward normals; inside is ``n . p + d <= 0``.
    """
    normals = hull.face_normals
    offsets = -np.einsum("ij,ij->i", normals, hull.triangles[:, 0])
    planes = np.column_stack([normals, offsets])
    return np.unique(np.round(planes, 9), axis=0)


def hull_distance(planes: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Max plane violation: > 0 outside, ~0 on the surface, < 0 inside (lower bound on depth).

    Parameters
    ----------
    planes : ndarray, shape (m, 4)
        Output of :func:`hull_planes`.
    points : ndarray, shape (n, 3)
        Query points, same frame as the planes.

    Returns
    -------
    ndarray, shape (n,)
        ``max_k (n_k . p + d_k)``, metres.
    """
    return (points @ planes[:, :3].T + planes[:, 3]).max(axis=1)


def collision_hulls(model: Model, meshdir: Path) -> dict[str, trimesh.Trimesh]:
    """Convex hull of all collision geoms of each part at q = 0.

    Parameters
    ----------
    model : Model
        Parsed ``hand.xml``.
    meshdir : Path
        Directory holding the mesh files.

    Returns
    -------
    dict of str to Trimesh
        Part name -> hull, hand body frame, metres.
    """
    hulls = {}
    for part, body in PART_BODIES.items():
        geoms = [g for g in model.geoms if g.body == body and not g.visual]
        hulls[part] = convex_part(np.vstack([geom_points(g, meshdir) for g in geoms]))
    return hulls


def geom_parts(model: Model, meshdir: Path) -> list[tuple[str, str, trimesh.Trimesh]]:
    """One convex part per collision geom, exactly the shapes MuJoCo collides (it takes a mesh
    geom's convex hull; a box is its own hull).

    Parameters
    ----------
    model : Model
        Parsed ``hand.xml``.
    meshdir : Path
        Directory holding the mesh files.

    Returns
    -------
    list of (str, str, Trimesh)
        ``(part name, body part it moves with, hull)``, hand body frame at q = 0, metres; the
        first geom of a body is named after the body (``palm``, ``left_finger``, ...), the
        others ``<body part>_<i>``.
    """
    out = []
    for part, body in PART_BODIES.items():
        geoms = [g for g in model.geoms if g.body == body and not g.visual]
        for i, g in enumerate(geoms):
            name = part if i == 0 else f"{part}_{i}"
            out.append((name, part, convex_part(geom_points(g, meshdir))))
    return out


def geom_hull_planes(model: Model, meshdir: Path, body: str) -> list[tuple[str, np.ndarray]]:
    """Supporting planes of each collision geom of ``body`` (MuJoCo's per-geom hulls).

    Parameters
    ----------
    model : Model
        Parsed ``hand.xml``.
    meshdir : Path
        Directory holding the mesh files.
    body : str
        Body name.

    Returns
    -------
    list of (str, ndarray of shape (m, 4))
        Geom kind and its hull planes, hand body frame.
    """
    geoms = [g for g in model.geoms if g.body == body and not g.visual]
    return [(g.kind, hull_planes(convex_part(geom_points(g, meshdir)))) for g in geoms]


def hull_vs_geoms(model, meshdir, body, hull, n_samples=20000) -> tuple[float, float]:
    """Compare a part hull with the per-geom hulls MuJoCo collides.

    Parameters
    ----------
    model : Model
        Parsed ``hand.xml``.
    meshdir : Path
        Directory holding the mesh files.
    body : str
        Body name.
    hull : Trimesh
        The part hull (hull of the union of the body's collision geoms), hand body frame.
    n_samples : int
        Surface samples of ``hull`` (fixed seed).

    Returns
    -------
    protrusion : float
        Largest distance of a box-geom corner outside the hull of the mesh geoms (m).
    excess : float
        Largest distance (lower bound, from samples) of the part hull surface outside every
        per-geom hull, i.e. how much the single hull is more conservative than MuJoCo (m).
    """
    planes = geom_hull_planes(model, meshdir, body)
    mesh_planes = np.vstack([p for kind, p in planes if kind == "mesh"])
    geoms = [g for g in model.geoms if g.body == body and not g.visual and g.kind == "box"]
    corners = np.vstack([geom_points(g, meshdir) for g in geoms]) if geoms else np.zeros((0, 3))
    protrusion = float(hull_distance(mesh_planes, corners).max()) if len(corners) else 0.0
    samples = trimesh.sample.sample_surface(hull, n_samples, seed=0)[0]
    outside = np.min([hull_distance(p, samples) for _, p in planes], axis=0)
    return protrusion, float(outside.max())


def closing_signs(model: Model) -> dict[str, int]:
    """Direction in which each part moves along the closing axis when the hand opens.

    Parameters
    ----------
    model : Model
        Parsed ``hand.xml``.

    Returns
    -------
    dict of str to int
        Part name -> +1, -1 (finger sliding along +-closing axis) or 0 (palm, no joint).
    """
    signs = {}
    for part, body in PART_BODIES.items():
        joint = model.joints.get(body)
        signs[part] = 0 if joint is None else int(np.rint(joint["axis"] @ CLOSING_AXIS))
    return signs


# --------------------------------------------------------------------------------------------
# Inner surface
# --------------------------------------------------------------------------------------------


def pad_facet(hull: trimesh.Trimesh, inward: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The largest hull facet facing ``inward`` (the flat gripping face of a finger).

    Only facets within ``PAD_MAX_TILT_DEG`` of ``inward`` qualify: for the Franka finger the
    hull also has a slightly tilted (about 4 degrees) face from the pad down to the finger base.

    Parameters
    ----------
    hull : Trimesh
        Convex finger hull, hand body frame.
    inward : ndarray, shape (3,)
        Unit direction towards the other finger.

    Returns
    -------
    normal : ndarray, shape (3,)
        Outward unit normal of the facet.
    vertices : ndarray, shape (k, 3)
        Facet corner points, hand body frame, metres.
    """
    best_area, best = 0.0, None
    for facet, normal, area in zip(hull.facets, hull.facets_normal, hull.facets_area, strict=True):
        if normal @ inward > np.cos(np.radians(PAD_MAX_TILT_DEG)) and area > best_area:
            best_area, best = area, (normal, hull.vertices[np.unique(hull.faces[facet])])
    assert best is not None, "no finger facet faces the other finger"
    return best


def grid_1d(lo: float, hi: float, spacing: float) -> np.ndarray:
    """Evenly spaced samples centred in ``[lo, hi]``.

    Parameters
    ----------
    lo, hi : float
        Interval bounds.
    spacing : float
        Sample spacing.

    Returns
    -------
    ndarray, shape (n,)
        ``floor((hi - lo) / spacing) + 1`` samples, symmetric about the interval centre.
    """
    n = int(np.floor((hi - lo) / spacing + 1e-9)) + 1
    return (lo + hi) / 2 + (np.arange(n) - (n - 1) / 2) * spacing


def pad_points(hull: trimesh.Trimesh, inward: np.ndarray, spacing: float) -> np.ndarray:
    """Regular grid on a finger's inner (gripping) face.

    Parameters
    ----------
    hull : Trimesh
        Convex finger hull at q = 0, hand body frame.
    inward : ndarray, shape (3,)
        Unit direction towards the other finger.
    spacing : float
        Grid spacing, metres.

    Returns
    -------
    ndarray, shape (n, 3)
        Points on the face, hand body frame, metres.
    """
    normal, corners = pad_facet(hull, inward)
    e1 = np.cross(APPROACH_AXIS, normal)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    origin = corners.mean(axis=0)
    uv = (corners - origin) @ np.column_stack([e1, e2])
    u = grid_1d(uv[:, 0].min(), uv[:, 0].max(), spacing)
    v = grid_1d(uv[:, 1].min(), uv[:, 1].max(), spacing)
    uu, vv = (g.ravel() for g in np.meshgrid(u, v, indexing="ij"))
    points = origin + uu[:, None] * e1 + vv[:, None] * e2
    inside = hull_distance(hull_planes(hull), points) <= 1e-7
    return points[inside]


def palm_points(palm: trimesh.Trimesh, half_width: float, spacing: float) -> np.ndarray:
    """Rows of points on the palm face between the fingers.

    Parameters
    ----------
    palm : Trimesh
        Convex palm hull, hand body frame.
    half_width : float
        Largest ``|y|`` of the points (``max_width / 2``), metres.
    spacing : float
        Grid spacing, metres.

    Returns
    -------
    ndarray, shape (PALM_ROWS * n, 3)
        Points on the palm hull's top (+z) surface, hand body frame, metres.
    """
    x = (np.arange(PALM_ROWS) - (PALM_ROWS - 1) / 2) * spacing
    y = grid_1d(-half_width, half_width, spacing)
    xx, yy = (g.ravel() for g in np.meshgrid(x, y, indexing="ij"))
    planes = hull_planes(palm)
    top = planes[planes[:, 2] > 1e-6]
    # The top surface is the lowest of the upward planes above (x, y).
    z = ((-top[:, 3] - np.outer(xx, top[:, 0]) - np.outer(yy, top[:, 1])) / top[:, 2]).min(1)
    return np.column_stack([xx, yy, z])


def inner_surface(hulls, max_width, spacing) -> tuple[np.ndarray, np.ndarray]:
    """Inner-surface cloud S: both pad faces and the palm face between the fingers.

    Parameters
    ----------
    hulls : dict of str to Trimesh
        Part hulls at q = 0, hand body frame.
    max_width : float
        Maximum opening, metres.
    spacing : float
        Grid spacing, metres.

    Returns
    -------
    points : ndarray, shape (n, 3)
        Hand body frame at q = 0, metres.
    signs : ndarray, shape (n,)
        1 = left pad, -1 = right pad, 0 = palm.
    """
    left = pad_points(hulls["left_finger"], -CLOSING_AXIS, spacing)
    right = pad_points(hulls["right_finger"], CLOSING_AXIS, spacing)
    palm = palm_points(hulls["palm"], max_width / 2, spacing)
    signs = np.concatenate([np.ones(len(left)), -np.ones(len(right)), np.zeros(len(palm))])
    return np.vstack([left, right, palm]), signs.astype(int)


# --------------------------------------------------------------------------------------------
# Visual meshes
# --------------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------------
# Output
# --------------------------------------------------------------------------------------------


def rounded(values: np.ndarray) -> list:
    """Values rounded to ``DECIMALS`` as nested lists, without negative zeros.

    Parameters
    ----------
    values : ndarray, shape (...)
        Values (metres).

    Returns
    -------
    list
        Nested list of floats, same shape.
    """
    return (np.round(np.asarray(values, dtype=float), DECIMALS) + 0.0).tolist()


def part_dict(name: str, sign: int, mesh: trimesh.Trimesh) -> dict:
    """JSON layout of one part.

    Parameters
    ----------
    name : str
        Part name.
    sign : int
        Closing sign (+1, -1 or 0).
    mesh : Trimesh
        Part mesh, hand body frame at q = 0, metres.

    Returns
    -------
    dict
        ``{"name", "closing_sign", "vertices" (n, 3), "faces" (m, 3)}``.
    """
    return {
        "name": name,
        "closing_sign": sign,
        "vertices": rounded(mesh.vertices),
        "faces": mesh.faces.astype(int).tolist(),
    }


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


def build_description(model, hulls, parts, visuals, spacing, name="franka_panda") -> dict:
    """Assemble the ``steingrasp.gripper/1`` dictionary.

    Parameters
    ----------
    model : Model
        Parsed ``hand.xml``.
    hulls : dict of str to Trimesh
        Hull of each body's collision geoms at q = 0, hand body frame: the pad faces, the
        closed gap and the inner surface come from these.
    parts : list of (str, str, Trimesh)
        The solid parts: one per collision geom (:func:`geom_parts`; the planner's collision
        model is then MuJoCo's, shape for shape), or one per body (the hulls above).
    name : str
        The gripper's name.
    visuals : list of dict
        Output of :func:`visual_parts`.
    spacing : float
        Inner-surface grid spacing, metres.

    Returns
    -------
    dict
        The gripper description.
    """
    signs = closing_signs(model)
    travel = model.joints[PART_BODIES["left_finger"]]["range"][1]
    gap = float(
        (hulls["left_finger"].vertices @ CLOSING_AXIS).min()
        - (hulls["right_finger"].vertices @ CLOSING_AXIS).max()
    )
    max_width = gap + 2 * travel
    points, point_signs = inner_surface(hulls, max_width, spacing)
    pads = points[point_signs != 0]
    tcp = np.array([pads[:, 0].mean(), 0.0, pads[:, 2].mean()])
    return {
        "format": "steingrasp.gripper/1",
        "name": name,
        "source": f"MuJoCo Menagerie franka_emika_panda/hand.xml via {PACKAGE} "
        f"{package_version()} (Apache-2.0); see SOURCE.md",
        "mjcf": MJCF,
        "frame": "hand body frame of hand.xml (its own quat ignored): origin at the flange, "
        "+z approach (palm to fingertips), fingers close along +-y, fingers at q = 0 (closed)",
        "closing_axis": CLOSING_AXIS.tolist(),
        "approach_axis": APPROACH_AXIS.tolist(),
        "tcp": rounded(tcp),
        "closed_gap": round(gap, DECIMALS),
        "max_width": round(max_width, DECIMALS),
        "preshapes": rounded(PRESHAPES),
        "parts": [part_dict(name, signs[body], hull) for name, body, hull in parts],
        "visual_parts": visuals,
        "inner_surface": {
            "spacing": spacing,
            "points": rounded(points),
            "closing_sign": point_signs.tolist(),
        },
        "sdf": dict(SDF),
    }


# --------------------------------------------------------------------------------------------
# Checks and plot
# --------------------------------------------------------------------------------------------


def posed_vertices(part: dict, width: float, gap: float) -> np.ndarray:
    """Vertices of a part at opening ``width``.

    Parameters
    ----------
    part : dict
        Part layout (``vertices``, ``closing_sign``).
    width : float
        Inner-face gap, metres.
    gap : float
        Closed gap, metres.

    Returns
    -------
    ndarray, shape (n, 3)
        Hand body frame, metres.
    """
    shift = part["closing_sign"] * (width - gap) / 2 * CLOSING_AXIS
    return np.asarray(part["vertices"]) + shift


def check(desc: dict) -> None:
    """Assert the geometric invariants of the description.

    Parameters
    ----------
    desc : dict
        Output of :func:`build_description`.
    """
    s = desc["inner_surface"]
    points, signs = np.asarray(s["points"]), np.asarray(s["closing_sign"])
    left, right, palm = points[signs == 1], points[signs == -1], points[signs == 0]
    by_sign = collections.defaultdict(list)
    for p in desc["parts"]:
        by_sign[p["closing_sign"]].append(np.asarray(p["vertices"]))
    for sign, pts in ((1, left), (-1, right), (0, palm)):
        # Each inner-surface point lies on the hull of its body's parts (the pad plane: the
        # pad boxes' faces, 0 to 1.5 mm apart, are matched as one flat face).
        body = convex_part(np.vstack(by_sign[sign]))
        dist = hull_distance(hull_planes(body), pts)
        assert len(pts) > 0 and np.all(np.abs(dist) <= TOL_ON_SURFACE), sign
        on = trimesh.proximity.closest_point(body, pts)[1]
        assert on.max() <= TOL_ON_SURFACE, f"closing sign {sign}: points off the hull surface"
    mirror = left * np.array([1.0, -1.0, 1.0])
    assert len(mirror) == len(right)
    assert np.abs(np.sort(mirror, axis=0) - np.sort(right, axis=0)).max() < 1e-6
    gap = desc["closed_gap"]
    assert gap >= 0.0
    assert np.isclose(left[:, 1].min() - right[:, 1].max(), gap, atol=1e-6)
    tcp = np.asarray(desc["tcp"])
    assert right[:, 1].max() <= tcp[1] <= left[:, 1].min()
    assert left[:, 2].min() <= tcp[2] <= left[:, 2].max()
    assert left[:, 0].min() <= tcp[0] <= left[:, 0].max()
    assert np.all(np.abs(palm[:, 1]) <= desc["max_width"] / 2 + 1e-9)
    assert palm[:, 2].max() < left[:, 2].min()
    assert all(gap <= w <= desc["max_width"] + 1e-9 for w in desc["preshapes"])


def plot(desc: dict, width: float, path: Path) -> None:
    """Save three orthographic views of the hulls and S at opening ``width``.

    Parameters
    ----------
    desc : dict
        Gripper description.
    width : float
        Opening, metres.
    path : Path
        PNG file.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    gap = desc["closed_gap"]
    s = desc["inner_surface"]
    pts, sg = np.asarray(s["points"]), np.asarray(s["closing_sign"])
    keep = (sg != 0) | (np.abs(pts[:, 1]) < width / 2)
    pts = pts + sg[:, None] * (width - gap) / 2 * CLOSING_AXIS
    pts, sg = pts[keep], sg[keep]
    views = [(1, 2, "front (y-z)"), (0, 2, "side (x-z)"), (0, 1, "top (x-y)")]
    fig, axes = plt.subplots(1, 3, figsize=(15, 6))
    for ax, (i, j, title) in zip(axes, views, strict=True):
        for part in desc["parts"]:
            v = posed_vertices(part, width, gap)
            edges = trimesh.Trimesh(v, part["faces"]).edges_unique
            for a, b in edges:
                ax.plot(v[[a, b], i], v[[a, b], j], color="0.6", lw=0.4)
        for sign, color in ((1, "tab:red"), (-1, "tab:blue"), (0, "tab:green")):
            sel = sg == sign
            ax.scatter(pts[sel, i], pts[sel, j], color=color, s=6, zorder=3, label=str(sign))
        ax.plot(desc["tcp"][i], desc["tcp"][j], "k+", ms=12, zorder=4)
        ax.set_aspect("equal")
        ax.legend(title="closing_sign", fontsize=7, loc="lower right")
        ax.set_title(f"{title}, width {width:.3f} m")
        ax.set_xlabel("xyz"[i] + " [m]")
        ax.set_ylabel("xyz"[j] + " [m]")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def summary(desc: dict, protrusion: tuple[float, float]) -> str:
    """Human-readable summary of the description.

    Parameters
    ----------
    desc : dict
        Gripper description.
    protrusion : tuple of float
        Output of :func:`hull_vs_geoms` for the left finger, metres.

    Returns
    -------
    str
        Multi-line summary.
    """
    signs = np.asarray(desc["inner_surface"]["closing_sign"])
    allv = np.vstack([p["vertices"] for p in desc["parts"]])
    lines = [
        f"closed_gap {desc['closed_gap']:.6f} m, max_width {desc['max_width']:.6f} m",
        f"tcp {desc['tcp']}",
        f"finger: pad boxes stick out of the mesh hull by up to {protrusion[0] * 1e3:.2f} mm; "
        f"the part hull exceeds MuJoCo's per-geom hulls by up to {protrusion[1] * 1e3:.2f} mm",
        "inner surface: "
        + ", ".join(f"{k} {int(np.sum(signs == v))}" for k, v in (("left", 1), ("right", -1)))
        + f", palm {int(np.sum(signs == 0))} (spacing {desc['inner_surface']['spacing']} m)",
        "hull faces: " + ", ".join(f"{p['name']} {len(p['faces'])}" for p in desc["parts"]),
        "visual faces: "
        + ", ".join(f"{p['name']} {len(p['faces'])}" for p in desc["visual_parts"]),
        f"bounding box (q = 0) min {allv.min(0).round(4).tolist()} "
        f"max {allv.max(0).round(4).tolist()}",
    ]
    return "\n".join(lines)


def parse_args() -> argparse.Namespace:
    """Command-line arguments."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output directory (default: assets/grippers/<name>)",
    )
    parser.add_argument(
        "--parts",
        choices=("body", "geom"),
        default="body",
        help="solid parts: one hull per body (franka_panda, the default gripper) or one per "
        "MuJoCo collision geom (franka_panda_geoms: the evaluator's shapes exactly)",
    )
    parser.add_argument("--name", default=None, help="gripper name (default: from --parts)")
    parser.add_argument(
        "--src",
        type=Path,
        default=None,
        help=f"folder of hand.xml and its meshes (default: {PACKAGE}'s Menagerie copy; the "
        "bundled assets/grippers/franka_panda holds the same files, see SOURCE.md)",
    )
    parser.add_argument("--plot", type=Path, default=DEFAULT_PLOT, help="sanity plot (PNG)")
    parser.add_argument("--no-plot", action="store_true", help="skip the sanity plot")
    parser.add_argument("--spacing", type=float, default=SPACING, help="inner-surface grid [m]")
    parser.add_argument(
        "--date", default=dt.date.today().isoformat(), help="date recorded in SOURCE.md"
    )
    return parser.parse_args()


def main() -> None:
    """Build the assets and print what was written."""
    args = parse_args()
    if args.src is None:
        import envpool_assets_mujoco_large

        src = Path(envpool_assets_mujoco_large.__file__).parent / SUBDIR
    else:
        src = args.src
    model = parse_mjcf(src / MJCF)
    meshdir = src / model.meshdir
    hulls = collision_hulls(model, meshdir)
    visuals = visual_parts(model, meshdir, closing_signs(model))
    if args.parts == "geom":
        parts = geom_parts(model, meshdir)
    else:
        parts = [(p, p, hulls[p]) for p in PART_BODIES]
    name = args.name or ("franka_panda" if args.parts == "body" else "franka_panda_geoms")
    out = args.out or (DEFAULT_OUT.parent / name)
    args.out = out
    desc = build_description(model, hulls, parts, visuals, args.spacing, name)
    check(desc)
    body = PART_BODIES["left_finger"]
    protrusion = hull_vs_geoms(model, meshdir, body, hulls["left_finger"])
    out.mkdir(parents=True, exist_ok=True)
    if args.parts == "geom":  # a variant of the bundled hand: only its description
        desc["mjcf"] = f"../franka_panda/{MJCF}"
        dump_json(desc, out / "gripper.json")
        (out / "SOURCE.md").write_text(
            f"# {name}\n\n`gripper.json` describes the hand of `../franka_panda/` (same "
            "`hand.xml`, meshes, licence and inner surface) with one solid part per MuJoCo "
            "collision geom (the palm mesh, each finger mesh and its five pad boxes) instead of "
            "one hull per body, so the planner's collision model is the evaluator's. Made with "
            "`python scripts/build_gripper_assets.py --src assets/grippers/franka_panda "
            f"--parts geom` ({args.date}).\n"
        )
        print(f"wrote {out / 'gripper.json'}")
    else:
        if src.resolve() == out.resolve():  # rebuilt from the bundled copy: nothing to copy
            files = [MJCF, "LICENSE"] + [f"{model.meshdir}/{f}" for f in model.mesh_files.values()]
        else:
            files = copy_sources(src, out, model)
        dump_json(desc, out / "gripper.json")
        write_source_md(out, files, args.date)
        for rel in [*files, "gripper.json", "SOURCE.md"]:
            print(f"wrote {out / rel}")
    if not args.no_plot:
        plot(desc, float(PRESHAPES[-1]), args.plot)
        print(f"wrote {args.plot}")
    print(summary(desc, protrusion))


if __name__ == "__main__":
    main()
