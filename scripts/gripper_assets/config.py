"""Sources, frame axes and build settings of the gripper assets."""

from __future__ import annotations

from pathlib import Path

import numpy as np

PACKAGE = "envpool-assets-mujoco-large"
MODULE = "envpool_assets_mujoco_large"
SUBDIR = "mujoco/playground/assets/mujoco_menagerie/franka_emika_panda"
MJCF = "hand.xml"
REPO_ROOT = Path(__file__).resolve().parents[2]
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
