"""Every planning method gives the grasps it gave when ``tests/data/plan_reference.npz`` was
recorded: refactors of the planning code must not change what a seed plans.

Re-record only when a change of the planner's numerics is intended (and say so in the commit):
``python tests/test_plan_reference.py --record``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from steingrasp import plan
from steingrasp.assets import example_cloud
from steingrasp.planning import METHODS

REFERENCE = Path(__file__).parent / "data" / "plan_reference.npz"
VIEWPOINT = [0.0, -0.6, 0.5]
#: Small runs: the reference checks the plumbing from the request to the final order, not the
#: optimiser's quality.
SETTINGS = {"particles": 4, "iterations": 8, "seed": 3, "threads": 1, "top": 12}
FIELDS = ("poses", "widths", "scores", "collision_free", "matching_errors")


def planned(method: str) -> dict[str, np.ndarray]:
    cloud = example_cloud("006_mustard_bottle", "yaw090_h0.70")
    grasps = plan(cloud, method=method, viewpoint=VIEWPOINT, **SETTINGS)
    return {f: np.asarray(getattr(grasps, f), dtype=float) for f in FIELDS}


def record() -> None:
    arrays = {f"{m}/{f}": v for m in METHODS for f, v in planned(m).items()}
    np.savez_compressed(REFERENCE, **arrays)
    print(f"recorded {len(METHODS)} methods into {REFERENCE}")


@pytest.mark.parametrize("method", list(METHODS))
def test_a_seed_plans_what_it_planned_when_recorded(method):
    reference = np.load(REFERENCE, allow_pickle=False)
    if f"{method}/poses" not in reference:
        pytest.fail(f"{method} has no recorded reference; record it (see the module docstring)")
    now = planned(method)
    for field, value in now.items():
        np.testing.assert_allclose(
            value,
            reference[f"{method}/{field}"],
            rtol=1e-6,
            atol=1e-7,
            err_msg=f"{method}: {field}",
        )


if __name__ == "__main__":
    if sys.argv[1:] != ["--record"]:
        sys.exit(__doc__)
    record()
