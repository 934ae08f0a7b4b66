"""The wheel stands alone: built, installed into a fresh venv without torch or MuJoCo, it plans
from a ``.ply`` outside the checkout with the default method (and the paper's hybrid) and draws
the picture.

Slow (it builds the wheel and installs numpy, matplotlib, tqdm, plyfile and pypcd4 into a new
venv from pip's cache or PyPI): ``python -m pytest -m slow tests/test_wheel.py``. CI runs it
(``scripts/test.sh``).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from steingrasp.assets import example_cloud

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.slow


def run(cmd, cwd=None, env=None, timeout=1800, ok=(0,)) -> subprocess.CompletedProcess:
    """Runs ``cmd``; its exit status must be one of ``ok``."""
    out = subprocess.run(
        [str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout
    )
    assert out.returncode in ok, f"{cmd}: {out.stdout[-2000:]}\n{out.stderr[-4000:]}"
    return out


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    if shutil.which("maturin") is None:
        pytest.skip("maturin not installed")
    out = tmp_path_factory.mktemp("wheel")
    run(["maturin", "build", "--release", "--quiet", "-o", out], cwd=ROOT)
    (whl,) = out.glob("steingrasp-*.whl")
    return whl


def test_the_wheel_plans_on_its_own(wheel, tmp_path):
    venv = tmp_path / "venv"
    run([sys.executable, "-m", "venv", venv])
    py = venv / "bin" / "python"
    run([py, "-m", "pip", "install", "--quiet", wheel])
    # Only the plain dependencies: no torch, no MuJoCo, no trimesh.
    probe = run(
        [
            py,
            "-c",
            "import importlib.util as u; print([m for m in "
            "('torch', 'mujoco', 'trimesh', 'safetensors') if u.find_spec(m)])",
        ]
    )
    assert probe.stdout.strip() == "[]"
    work = tmp_path / "elsewhere"
    work.mkdir()
    cloud = shutil.copy(example_cloud("025_mug", "yaw090_h0.70"), work / "mug.ply")
    env = {k: v for k, v in os.environ.items() if k != "STEINGRASP_ASSETS"}
    env["STEINGRASP_CACHE"] = str(tmp_path / "cache")
    exe = venv / "bin" / "steingrasp"
    run([exe, "plan", cloud, "-o", "g.json", "--render", "g.png", "-q"], cwd=work, env=env)
    grasps = json.loads((work / "g.json").read_text())
    assert grasps["method"] == "as-icp+proposals+ebm" and len(grasps["grasps"]) >= 1
    assert (work / "g.png").read_bytes()[:4] == b"\x89PNG"
    # The paper's hybrid and its cost variant need no torch either: their loop runs in the core.
    # On this view (no viewpoint) neither ends with a collision-free particle: exit status 3,
    # the grasps written all the same.
    for method in ("hybrid", "hybrid+cost"):
        args = [exe, "plan", cloud, "-o", "h.json", "-q", "--method", method]
        run(args, cwd=work, env=env, ok=(0, 3))
        planned = json.loads((work / "h.json").read_text())
        assert planned["method"] == method and len(planned["grasps"]) >= 1
    # The package's own assets, not the checkout's.
    where = run(
        [py, "-c", "from steingrasp.assets import asset_dir; print(asset_dir())"], cwd=work, env=env
    )
    assert str(venv) in where.stdout
