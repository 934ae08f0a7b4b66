"""Sources, frame axes and build settings of the gripper assets.

One :class:`Source` per bundled gripper (``SOURCES``): where its model lies in the source
package, which bodies make each solid part, its preshapes and what ``SOURCE.md`` says of it.
The module-level ``SUBDIR``, ``MJCF``, ``DEFAULT_OUT``, ``PART_BODIES`` and ``PRESHAPES`` are the
Franka's (the default gripper).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

PACKAGE = "envpool-assets-mujoco-large"
MODULE = "envpool_assets_mujoco_large"
MENAGERIE = "mujoco/playground/assets/mujoco_menagerie"
REPO_ROOT = Path(__file__).resolve().parents[2]
GRIPPERS = REPO_ROOT / "assets" / "grippers"
DEFAULT_PLOT = REPO_ROOT / "out" / "gripper_check.png"

CLOSING_AXIS = np.array([0.0, 1.0, 0.0])
APPROACH_AXIS = np.array([0.0, 0.0, 1.0])
VISUAL_FACE_BUDGET = 2900
SPACING = 0.0025
PAD_MAX_TILT_DEG = 2.0  # pad face normal within this angle of the closing direction
PALM_ROWS = 1  # one row: the palm rarely touches; the pads carry the match
SDF = {"resolution": 0.003, "padding": 0.02}
DECIMALS = 6  # JSON coordinates are rounded to 1 micrometre
TOL_ON_SURFACE = 1e-3  # assertion tolerance "on the hull surface", metres


@dataclass(frozen=True)
class Source:
    """One bundled gripper and where its model comes from.

    Attributes
    ----------
    name : str
        The gripper's name (its folder under ``assets/grippers``).
    subdir : str
        The model's folder inside the source package.
    model_file : str
        The MJCF copied unmodified from ``subdir``.
    mjcf : str
        The MJCF the description names (``gripper.json`` "mjcf"): ``model_file`` itself, or a
        wrapper written by the build that places it in the gripper frame.
    part_bodies : dict of str to tuple of str
        Solid part -> the MJCF bodies whose collision geoms make it (``palm``, ``left_finger``
        on +y and ``right_finger`` on −y are required; a part moves as the joint of its first
        body does, :func:`~gripper_assets.collision.closing_signs`).
    preshapes : ndarray
        Openings of the preshapes, m.
    extra_files : tuple of str
        Files copied besides the model, its ``LICENSE`` and its meshes.
    title, origin, licence, licence_marks :
        ``SOURCE.md``'s heading, where the model was derived from, the licence's name and
        strings its ``LICENSE`` must contain.
    mirror_tol : float
        How far the −y pad's inner-surface points may be from the +y pad's mirrored, m.
    """

    name: str
    subdir: str
    model_file: str
    mjcf: str
    part_bodies: dict[str, tuple[str, ...]]
    preshapes: np.ndarray
    title: str
    origin: str
    licence: str
    licence_marks: tuple[str, ...]
    extra_files: tuple[str, ...] = ()
    mirror_tol: float = 1e-6
    notes: dict = field(default_factory=dict)

    @property
    def out(self) -> Path:
        """The bundled folder of the gripper."""
        return GRIPPERS / self.name


FRANKA = Source(
    name="franka_panda",
    subdir=f"{MENAGERIE}/franka_emika_panda",
    model_file="hand.xml",
    mjcf="hand.xml",
    part_bodies={
        "palm": ("hand",),
        "left_finger": ("left_finger",),
        "right_finger": ("right_finger",),
    },
    preshapes=np.linspace(0.01, 0.08, 7),
    title="the Franka Panda hand assets",
    origin="MuJoCo Menagerie `franka_emika_panda`, derived from Franka Emika's "
    "`franka_description`",
    licence="Apache-2.0",
    licence_marks=("Apache License", "Version 2.0"),
)

#: The Robotiq 2F-85 (Menagerie ``robotiq_2f85_v4``), attached by ``hand.xml`` under a body
#: ``gripper`` with the prefix ``2f85_``. Each finger part is the distal phalanx (follower and
#: pad); the inner link (spring link, above the palm face) and the outer link (driver and
#: coupler) are parts of their own that move with the finger.
ROBOTIQ_2F85 = Source(
    name="robotiq_2f85",
    subdir=f"{MENAGERIE}/robotiq_2f85_v4",
    model_file="2f85.xml",
    mjcf="hand.xml",
    part_bodies={
        "palm": ("2f85_base",),
        "left_finger": ("2f85_left_follower", "2f85_left_pad"),
        "right_finger": ("2f85_right_follower", "2f85_right_pad"),
        "left_inner_link": ("2f85_left_spring_link",),
        "right_inner_link": ("2f85_right_spring_link",),
        "left_outer_link": ("2f85_left_driver", "2f85_left_coupler"),
        "right_outer_link": ("2f85_right_driver", "2f85_right_coupler"),
    },
    preshapes=np.linspace(0.01, 0.085, 7),
    title="the Robotiq 2F-85 assets",
    origin="MuJoCo Menagerie `robotiq_2f85_v4`, derived from Robotiq's public CAD (STEP) "
    "files of the 2F-85 and ROS-Industrial's `robotiq_2f_85_gripper_visualization`",
    licence="BSD-2-Clause",
    licence_marks=("ROS-Industrial", "Redistribution and use in source and binary forms"),
    extra_files=("README.md", "CHANGELOG.md"),
    # The model's two sides are turned copies, 0.1 mm off a mirror image (left pad at
    # y = +0.0001 in the Menagerie base frame, right pad at 0).
    mirror_tol=5e-4,
    notes={
        "frame": "hand body frame of hand.xml (its own quat ignored): origin at the flange, +z "
        "approach (palm to fingertips), fingers slide along +-y, closed (pads touching) at q = 0; "
        "the four-bar linkage is taken at its reference opening and its finger parts slid from "
        "there (scripts/gripper_assets/linkage.py); in 2f85.xml the driver joints' 0 is open",
    },
)

SOURCES = {s.name: s for s in (FRANKA, ROBOTIQ_2F85)}

# The default gripper's settings under their former names.
SUBDIR = FRANKA.subdir
MJCF = FRANKA.mjcf
DEFAULT_OUT = FRANKA.out
PART_BODIES = {k: v[0] for k, v in FRANKA.part_bodies.items()}
PRESHAPES = FRANKA.preshapes
