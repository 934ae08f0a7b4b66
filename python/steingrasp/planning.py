"""Planning grasps from a partial cloud: input checks, downsampling and dispatch.

``plan(cloud, method=...)`` is the one entry point. It checks and downsamples the cloud (and
takes the obstacles out of a ``scene``: :mod:`steingrasp.obstacles`), builds a
:class:`~steingrasp.methods.PlanRequest` and hands it to the method of
:data:`~steingrasp.methods.METHODS`, whose ranked arrays become a
:class:`~steingrasp.grasps.GraspSet`.
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path

import numpy as np

from . import _core
from .grasps import GraspSet, pose_from_tq
from .grippers import DEFAULT_GRIPPER, load_gripper
from .io import as_cloud, load_cloud
from .methods import DEFAULT_METHOD, METHODS, PlanRequest
from .obstacles import scene_obstacles

#: Clouds above this many points are voxel-downsampled before planning.
DEFAULT_MAX_POINTS = 4096
#: Clouds above this many points are first randomly thinned (bounded memory for the voxel grid).
_PRETHIN_POINTS = 200_000
#: The core's planner defaults (``PlanParams::default()`` in ``rust/planner/params.rs``, the one
#: source): every name ``**params`` accepts, with its default.
CORE_DEFAULTS: dict = dict(_core.default_params())
#: Those the Python API exposes by name (the rest go through ``**params``).
DEFAULT_PARTICLES = int(CORE_DEFAULTS["particles"])
DEFAULT_ITERATIONS = int(CORE_DEFAULTS["iterations"])
DEFAULT_CUTOFF = float(CORE_DEFAULTS["cutoff"])
DEFAULT_LENGTH_SCALE = float(CORE_DEFAULTS["length_scale"])
DEFAULT_SEED = int(CORE_DEFAULTS["seed"])
#: Depth behind the observed surface a gripper point may reach, m (the core's constant).
DEFAULT_OCCLUSION_TOLERANCE = float(_core.DEFAULT_OCCLUSION_TOLERANCE)
#: TCP-to-centre pull when a viewpoint is given (the core's default of 1 applies otherwise). On a
#: single view the matching term alone settles the pads on the visible front, a pinch that closes
#: on air; pulling the TCP to the centre estimated behind that surface keeps the object between
#: the pads. Measured on 8 bundled views (one seed, every particle lift-and-shaken): 8 % of the
#: particles hold at weight 1, 14 % at 20; the top grasp held on 4 of 8 views at both.
VIEW_CENTROID_WEIGHT = 20.0


def prepare_cloud(cloud, max_points: int = DEFAULT_MAX_POINTS, seed: int = 0) -> np.ndarray:
    """A checked, downsampled copy of a cloud.

    Parameters
    ----------
    cloud : (n, 3) float array-like, or a path to a cloud file
        World frame, metres.
    max_points : int
        Voxel-downsample (doubling the voxel from 2 mm) until at most this many points remain.
    seed : int
        Seed of the random thinning of very large clouds.

    Returns
    -------
    (m, 3) float64
    """
    pts = load_cloud(cloud) if isinstance(cloud, (str, Path)) else as_cloud(cloud)
    if max_points < 1:
        raise ValueError(f"max_points must be positive, got {max_points}")
    if len(pts) > _PRETHIN_POINTS:
        keep = np.random.default_rng(seed).choice(len(pts), _PRETHIN_POINTS, replace=False)
        pts = pts[np.sort(keep)]
    out, voxel = pts, 0.002
    while len(out) > max_points:
        # Always from the original points: centroids of centroids drift.
        out = _core.voxel_downsample(pts, voxel)
        voxel *= 2.0
    return np.ascontiguousarray(out, dtype=np.float64)


def plan(
    cloud,
    method: str = DEFAULT_METHOD,
    gripper: str | Path = DEFAULT_GRIPPER,
    particles: int = DEFAULT_PARTICLES,
    iterations: int = DEFAULT_ITERATIONS,
    seed: int = 0,
    top: int | None = None,
    table_z: float | None = None,
    centroid=None,
    max_points: int = DEFAULT_MAX_POINTS,
    threads: int | None = None,
    progress: bool = False,
    viewpoint=None,
    occlusion_tolerance: float = DEFAULT_OCCLUSION_TOLERANCE,
    scene=None,
    **params,
) -> GraspSet:
    """Plans grasps on a partial point cloud.

    Parameters
    ----------
    cloud : (n, 3) float array-like, or a path (.ply, .pcd, .npy, .npz, .xyz, .txt)
        The object's observed points (segmented: all are the object), world frame (+z up), m.
    method : str
        One of :data:`METHODS` (:mod:`steingrasp.methods` says what each does): the default
        ``"as-icp+proposals+ebm"`` orders AS-ICP's grasps and the heuristic proposals by an
        energy model (``"as-icp+ebm"``: AS-ICP's alone, by two); ``"as-icp"`` and
        ``"proposals"`` use no model; ``"hybrid"`` is the paper's. Learned methods take
        ``model=`` (a name or a path).
    gripper : str or path
        A bundled gripper's name or a ``gripper.json``.
    particles, iterations : int
        Particles per preshape (AS-ICP optimises one group per preshape); SVGD iterations.
    seed : int
        Seed of every random draw: the same seed gives the same grasps on any thread count.
    top : int, optional
        Keep the best ``top`` grasps only.
    table_z : float, optional
        Height of the table plane (the cloud's lowest point by default).
    centroid : (3,) float, optional
        The object's centre for the TCP pull; :func:`estimate_center` with a viewpoint, else the
        cloud's centroid.
    max_points : int
        Larger clouds are voxel-downsampled first.
    threads : int, optional
        Worker threads of the core (all cores by default); ``progress`` shows a progress bar.
    viewpoint : (3,) float, optional
        The camera position in the cloud's frame (strongly recommended): the space behind the
        observed surface is then an obstacle too, so no finger is planned inside the unseen part.
    occlusion_tolerance : float
        How deep behind the observed surface a gripper point may reach, m (the core's).
    scene : (k, 3) float array-like, or a path, optional
        The whole scene around the object, same frame (it may hold the object's points): its
        points more than 3 mm from every object point and within the hand's reach are obstacles
        of the collision check, the ranking and the strict check, and with a viewpoint the unseen
        space behind them is one too (:mod:`steingrasp.obstacles`). No points: no scene.
    **params
        Further parameters of ``steingrasp._core.SteinIcp``, e.g. ``cutoff``, ``learning_rate``,
        ``centroid_weight`` (:data:`VIEW_CENTROID_WEIGHT` when a viewpoint is given).

    Returns
    -------
    GraspSet
        Best first. ``as-icp``: collision-free grasps that hold at least ``min_points_in_grasp``
        (10) cloud points between the pads, then the other collision-free ones, then the rest,
        each by matching error. The learned methods: collision-free first, then by energy; the
        re-ranking methods' looser gate (:func:`steingrasp.methods.ordering.rerank_gate`) may
        put a grasp flagged ``collision_free = False`` on top.
    """
    return _plan(**locals())  # every argument by name (``params``: the ``**params``)


def _plan(
    *,
    cloud,
    method: str,
    gripper: str | Path,
    particles: int,
    iterations: int,
    seed: int,
    top: int | None,
    table_z: float | None,
    centroid,
    max_points: int,
    threads: int | None,
    progress: bool,
    viewpoint,
    occlusion_tolerance: float,
    scene,
    params: dict,
) -> GraspSet:
    """:func:`plan`'s work: checks the inputs, prepares the cloud, runs the method, packs."""
    _check_method(method)
    _check_counts(particles, iterations, seed, threads, top)
    t0 = time.perf_counter()
    raw, pts = _checked_cloud(cloud, max_points, seed)
    table = _checked_table(raw, table_z)
    centroid, viewpoint = _checked_view(pts, centroid, viewpoint, params)
    model = load_gripper(gripper)
    _warn_of_another_hands_models(method, model.name)
    obstacles = (
        None if scene is None else scene_obstacles(scene, raw, model, table, threads=threads)
    )
    t1 = time.perf_counter()
    core_params = {"particles": int(particles), "iterations": int(iterations), "seed": int(seed)}
    core_params.update(params)
    request = PlanRequest(
        pts,
        model,
        table,
        centroid,
        viewpoint,
        core_params,
        threads,
        bool(progress),
        float(occlusion_tolerance),
        obstacles,
    )
    result, timing = METHODS[method](request)
    grasps = _to_grasp_set(result, model, method, seed, core_params)
    grasps.timing_s = {"prepare_s": t1 - t0, **timing, "total_s": time.perf_counter() - t0}
    grasps.meta = {
        "points_used": len(pts),
        "table_z": table,
        "particles_per_preshape": int(particles),
        "iterations": int(iterations),
        "viewpoint": viewpoint,
        "centroid": centroid,
    }
    if scene is not None:
        grasps.meta["obstacle_points"] = 0 if obstacles is None else len(obstacles)
    return grasps if top is None else grasps.top(int(top))


def _warn_of_another_hands_models(method: str, gripper_name: str) -> None:
    """A learned method's models score another hand's grasps with that hand's point sets
    (:func:`~steingrasp.methods.models.get_core_model`); only the default's order, and only for
    the hands of :data:`~steingrasp.methods.rerank.VALIDATED_GRIPPERS`, was measured so
    (``as-icp`` and ``proposals`` need no model)."""
    from .methods import LEARNED_METHODS
    from .methods.rerank import VALIDATED_GRIPPERS

    if method not in LEARNED_METHODS or gripper_name == DEFAULT_GRIPPER:
        return
    if method == DEFAULT_METHOD and gripper_name in VALIDATED_GRIPPERS:
        return
    measured = ", ".join(g for g in VALIDATED_GRIPPERS if g != DEFAULT_GRIPPER)
    warnings.warn(
        f"{method!r} orders grasps by energy models trained on the {DEFAULT_GRIPPER} hand's "
        f"grasps, scoring {gripper_name!r}'s with its own point sets; that order was measured "
        f"only for the default method with {measured} (reports/gripper_choice); "
        "method='as-icp' needs no model",
        stacklevel=4,
    )


def _check_method(method: str) -> None:
    """Raises ValueError unless ``method`` is one of :data:`METHODS`."""
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; available: {', '.join(METHODS)}")


def _check_counts(particles, iterations, seed, threads, top) -> None:
    """Raises ValueError unless the integer arguments of :func:`plan` are in range."""
    _check_count(particles, "particles", minimum=1)
    _check_count(iterations, "iterations", minimum=1)
    _check_count(seed, "seed", minimum=0)
    if threads is not None:
        _check_count(threads, "threads", minimum=1)
    if top is not None:
        _check_count(top, "top", minimum=0)


def _checked_cloud(cloud, max_points: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``(raw, prepared)``: the checked cloud as given and its downsampled copy."""
    raw = load_cloud(cloud) if isinstance(cloud, (str, Path)) else as_cloud(cloud)
    return raw, prepare_cloud(raw, max_points=max_points, seed=seed)


def _checked_table(raw: np.ndarray, table_z) -> float:
    """The table height: ``table_z``, or the lowest point of the full cloud (downsampling lifts
    the lowest point by up to half a voxel); ValueError unless finite."""
    table = float(raw[:, 2].min()) if table_z is None else float(table_z)
    if not np.isfinite(table):
        raise ValueError(f"table_z must be finite, got {table_z}")
    return table


def _checked_view(pts: np.ndarray, centroid, viewpoint, params: dict):
    """``(centroid, viewpoint)`` checked; with a viewpoint, the centroid defaults to
    :func:`estimate_center` and ``params["centroid_weight"]`` to :data:`VIEW_CENTROID_WEIGHT`
    (set in ``params``)."""
    if centroid is not None:
        centroid = _point3(centroid, "centroid")
    if viewpoint is not None:
        viewpoint = _point3(viewpoint, "viewpoint")
        if centroid is None:
            centroid = estimate_center(pts, viewpoint).tolist()
        params.setdefault("centroid_weight", VIEW_CENTROID_WEIGHT)
    return centroid, viewpoint


def plan_many(clouds, progress: bool = False, viewpoints=None, **kwargs) -> list[GraspSet]:
    """Plans every cloud of a list with the same arguments (:func:`plan`'s); the models load
    once per process.

    Parameters
    ----------
    clouds : list of (n, 3) arrays or paths
        World frame, metres, as for :func:`plan`.
    progress : bool
        A progress bar over the clouds.
    viewpoints : list of (3,) or None, optional
        One camera position per cloud (``viewpoint`` of :func:`plan`).
    **kwargs
        Every other argument of :func:`plan`.

    Returns
    -------
    list of GraspSet, in the order of ``clouds``
    """
    clouds = list(clouds)
    if viewpoints is not None and len(viewpoints) != len(clouds):
        raise ValueError(f"{len(viewpoints)} viewpoints for {len(clouds)} clouds")
    from tqdm import tqdm

    out = []
    for i, cloud in enumerate(tqdm(clouds, desc="plan", unit="cloud", disable=not progress)):
        vp = None if viewpoints is None else viewpoints[i]
        out.append(plan(cloud, viewpoint=vp, **kwargs) if vp is not None else plan(cloud, **kwargs))
    return out


def estimate_center(points: np.ndarray, viewpoint) -> np.ndarray:
    """The object's centre estimated from one view: the centroid moved away from the camera.

    A single view shows the front of the object, so the centroid of its points lies in front
    of the true centre. For a round cross-section of half-width ``r`` (seen across the view),
    the centroid of the visible half lies ``2r/π ≈ 0.64 r`` in front of the centre; we move it
    back horizontally by ``0.5 r`` (a little less, for flat faces).

    Parameters
    ----------
    points : (n, 3) float
        The object cloud, world frame (+z up).
    viewpoint : (3,) float
        The camera position, world frame.

    Returns
    -------
    (3,) float
    """
    centroid = points.mean(axis=0)
    view = centroid - np.asarray(viewpoint, dtype=float)
    view[2] = 0.0
    norm = np.linalg.norm(view)
    if norm < 1e-9:  # looking straight down: the centroid is the best guess
        return centroid
    view /= norm
    across = np.array([-view[1], view[0], 0.0])
    spread = points @ across
    half_width = 0.5 * (spread.max() - spread.min())
    return centroid + 0.5 * half_width * view


def _check_count(value, name: str, minimum: int) -> None:
    """Raises ValueError unless ``value`` is an integer ≥ ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")


def _point3(value, name: str) -> list[float]:
    """A finite 3-vector as a list of floats, or a ValueError naming the argument."""
    try:
        v = np.asarray(value, dtype=float).reshape(3)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name} must be 3 numbers (x, y, z), got {value!r}") from e
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite, got {v.tolist()}")
    return [float(c) for c in v]


def _to_grasp_set(result: dict, gripper, method: str, seed: int, params: dict) -> GraspSet:
    """Arrays from the core to a GraspSet.

    score = 1 − error / (cut-off / L)² in [0, 1] for grasps that are collision-free and hold
    cloud points between their pads, and 0 for the others, so that scores never contradict the
    ranking (those grasps first).
    """
    cutoff = float(params.get("cutoff", DEFAULT_CUTOFF))
    length = float(params.get("length_scale", DEFAULT_LENGTH_SCALE))
    worst = (cutoff / length) ** 2
    err = np.asarray(result["matching_error"], dtype=float)
    free = np.asarray(result["collision_free"], dtype=bool)
    holds = np.asarray(result["holds"], dtype=bool)
    states = np.asarray(result["poses"], dtype=float)
    scores = result.get("score")  # the learned methods order and score by energy and error
    if scores is None:
        scores = np.where(holds, np.clip(1.0 - err / worst, 0.0, 1.0), 0.0)
    energy = result.get("energy")
    return GraspSet(
        poses=pose_from_tq(states[:, :3], states[:, 3:]),
        widths=np.asarray(result["width"], dtype=float),
        scores=np.asarray(scores, dtype=float),
        matching_errors=err,
        collision_free=free,
        energies=None if energy is None else np.asarray(energy, dtype=float),
        gripper=gripper.name,
        method=method,
        seed=int(seed),
        tcp_local=np.asarray(gripper.tcp, dtype=float),
    )
