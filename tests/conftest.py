"""Shared fixtures: the bundled gripper, example clouds and plans on them (computed once)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

TESTS = Path(__file__).resolve().parent
if str(TESTS) not in sys.path:  # for `import gripper_geometry`
    sys.path.insert(0, str(TESTS))

#: (object, view) pairs of bundled partial clouds used by the planning tests.
PLAN_CLOUDS = (("006_mustard_bottle", "yaw000_h0.10"), ("025_mug", "yaw090_h0.70"))


@pytest.fixture(scope="session")
def gripper():
    """The bundled Franka hand as the Rust model."""
    from steingrasp.grippers import load_gripper

    return load_gripper()


@pytest.fixture(scope="session")
def gripper_json() -> Path:
    """Path of the bundled Franka hand description."""
    from gripper_geometry import GRIPPER_JSON

    return GRIPPER_JSON


def load_example(name: str, view: str) -> np.ndarray:
    """A bundled partial cloud, (n, 3) float64."""
    from steingrasp.assets import example_cloud
    from steingrasp.io import load_cloud

    return load_cloud(example_cloud(name, view))


@pytest.fixture(scope="session")
def mustard_cloud() -> np.ndarray:
    return load_example(*PLAN_CLOUDS[0])


@pytest.fixture(scope="session", params=PLAN_CLOUDS, ids=[k[0] for k in PLAN_CLOUDS])
def planned(request) -> tuple[np.ndarray, object]:
    """``(cloud, GraspSet)``: a default plan (seed 0, 2 threads) on each of :data:`PLAN_CLOUDS`."""
    import steingrasp

    cloud = load_example(*request.param)
    return cloud, steingrasp.plan(cloud, method="as-icp", seed=0, threads=2)
