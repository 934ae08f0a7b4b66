"""A PNG contact sheet of one trial: a frame at the end of each phase (offscreen MuJoCo).

Needs an offscreen OpenGL context: set ``MUJOCO_GL=egl`` (GPU or Mesa EGL) or ``osmesa``
before importing mujoco.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from .inputs import check_grasps, resolve_scene, split_params
from .protocol import Outcome, run_trial
from .scene import build_scene


def render_trial(
    scene,
    grasp_pose: np.ndarray,
    width: float,
    path: str | Path,
    size: tuple[int, int] = (240, 320),
    **params,
) -> Outcome:
    """Runs one trial and writes a contact sheet of its phases to ``path`` (PNG).

    Parameters
    ----------
    scene : View, view folder or mesh path
        As for :func:`steingrasp.sim.evaluate`.
    grasp_pose : (4, 4) float
        Hand pose in the world at the grasp.
    width : float
        Planned opening, m.
    path : path
        Output PNG; one frame per phase reached, left to right.
    size : (int, int)
        Frame (height, width), pixels.
    **params
        As for :func:`steingrasp.sim.evaluate`.

    Returns
    -------
    Outcome
    """
    import matplotlib.image

    mesh, pose, table_z = resolve_scene(scene)
    poses, widths = check_grasps(([grasp_pose], [width]))
    scene_kw, trial = split_params(params)
    model, h = build_scene(mesh, pose, table_z, **scene_kw)
    data = mujoco.MjData(model)
    cam = mujoco.MjvCamera()
    cam.lookat[:] = pose[:3, 3] + [0.0, 0.0, 0.18]
    cam.distance, cam.azimuth, cam.elevation = 0.9, 135.0, -15.0
    frames = []
    with mujoco.Renderer(model, *size) as r:

        def grab(name: str) -> None:
            r.update_scene(data, cam)
            frames.append(r.render().copy())

        out = run_trial(model, data, h, poses[0], float(widths[0]), trial, on_phase=grab)
    matplotlib.image.imsave(Path(path), np.concatenate(frames, axis=1))
    return out
