"""The bundled gripper's shipped signed-distance grids."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys

import numpy as np
from steingrasp import _core
from steingrasp.grippers import description_path


def test_the_shipped_grids_are_used_and_equal_a_fresh_build(tmp_path):
    path = description_path("franka_panda")
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    shipped = path.parent / f"sdf-{digest}.bin"
    assert shipped.is_file(), "run steingrasp.grippers.ship_sdf_grids() after changing the hand"
    # A fresh process with an empty cache writes nothing there: it read the shipped grids.
    cache = tmp_path / "cache"
    code = "from steingrasp.grippers import load_gripper; load_gripper()"
    env = {**os.environ, "STEINGRASP_CACHE": str(cache)}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert not cache.exists() or not any(cache.iterdir())
    # The same penalties as grids built from scratch.
    built = _core.Gripper(str(path), str(tmp_path / "fresh.bin"))
    read = _core.Gripper(str(path), str(shipped))
    rng = np.random.default_rng(0)
    cloud = rng.uniform(-0.05, 0.05, size=(400, 3)) + [0, 0, 0.1]
    q = rng.normal(size=(20, 4))
    poses = np.hstack(
        [rng.normal(scale=0.02, size=(20, 3)), q / np.linalg.norm(q, axis=1)[:, None]]
    )
    for pre in (0, 6):
        a = _core.collision(cloud, built, pre, poses, table_z=0.0)
        b = _core.collision(cloud, read, pre, poses, table_z=0.0)
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
