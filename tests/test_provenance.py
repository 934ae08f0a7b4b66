"""The pinned evaluator stack: recorded beside every result, and no run extended under another.

A verdict is only comparable with another made by the same simulator release and protocol
(issue "Numbers that reproduce"), so run folders, experiment shards and dataset folders record
:func:`~steingrasp.provenance.stack_versions`, and extending one under other versions is refused.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from steingrasp.provenance import (
    EVALUATOR_PROTOCOL,
    PINNED_STACK,
    stack_differences,
    stack_versions,
)

ROOT = Path(__file__).resolve().parents[1]


def test_the_constraints_file_pins_the_whole_stack_to_what_is_installed():
    pins = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        line = line.split("#")[0].strip()
        if line:
            name, _, ver = line.partition("==")
            assert ver, f"{line!r} is not an exact pin"
            pins[name.lower()] = ver
    current = stack_versions()
    for name in PINNED_STACK:
        assert name in pins, f"constraints.txt does not pin {name}"
        # The suite runs under the pinned stack (scripts/setup.sh applies the file).
        assert current[name] == pins[name], f"{name} {current[name]} installed, {pins[name]} pinned"


def test_stack_differences_name_what_changed():
    now = stack_versions()
    assert stack_differences(dict(now)) == []
    old = {**now, "mujoco": "4.1.0"}
    assert stack_differences(old) == [f"mujoco 4.1.0 -> {now['mujoco']}"]
    assert stack_differences({**now, "protocol": "lift-and-shake/2"}) == [
        f"protocol lift-and-shake/2 -> {EVALUATOR_PROTOCOL}"
    ]
    # Nothing recorded: everything differs, so an old folder is never taken for a current one.
    assert len(stack_differences(None)) == len(PINNED_STACK) + 1


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    """A one-task, one-seed experiment folder made here (AS-ICP on the first bundled group)."""
    from steingrasp.cli import QUICK, _bundled_groups
    from steingrasp.experiment.run import ExperimentTask, run_experiment

    out = tmp_path_factory.mktemp("run")
    task = ExperimentTask("as-icp", _bundled_groups()[0], "bundled")
    params = {"iterations": QUICK["iterations"], "particles": QUICK["particles"]}
    result = run_experiment([task], out, seeds=1, plan_params=params, progress=False)
    assert result["done"] == [task.name] and not result["failed"]
    return out, task, params


def test_a_run_records_its_stack_in_the_folder_and_every_shard(quick_run):
    from steingrasp.experiment.run import ENVIRONMENT_FILE, load_task_shard

    out, task, _ = quick_run
    assert json.loads((out / ENVIRONMENT_FILE).read_text()) == stack_versions()
    shard = load_task_shard(out / "shards" / f"{task.name}.json")
    assert shard["versions"] == stack_versions()


def test_a_run_made_under_another_simulator_is_not_extended(quick_run, tmp_path, capsys):
    import shutil

    from steingrasp.experiment.run import ENVIRONMENT_FILE, run_experiment

    src, task, params = quick_run
    out = tmp_path / "run"
    shutil.copytree(src, out)
    env = json.loads((out / ENVIRONMENT_FILE).read_text())
    (out / ENVIRONMENT_FILE).write_text(json.dumps({**env, "mujoco": "4.1.0"}))
    before = sorted(p.read_bytes() for p in (out / "shards").glob("*.json"))
    with pytest.raises(ValueError, match=re.escape(f"mujoco 4.1.0 -> {env['mujoco']}")):
        run_experiment([task], out, seeds=2, plan_params=params, progress=False)
    assert sorted(p.read_bytes() for p in (out / "shards").glob("*.json")) == before
    # The CLI refuses before it writes anything, with exit code 1 and the reason.
    from steingrasp.cli import main

    runs = (out / "runs.json").read_bytes() if (out / "runs.json").exists() else None
    code = main(["experiment", "run", "--quick", "--methods", "as-icp", "-o", str(out), "-q"])
    assert code == 1
    assert "another evaluator stack (mujoco 4.1.0" in capsys.readouterr().err
    assert ((out / "runs.json").read_bytes() if (out / "runs.json").exists() else None) == runs


def test_a_shard_made_under_another_protocol_is_not_extended(quick_run, tmp_path):
    import shutil

    from steingrasp.experiment.run import run_experiment

    src, task, params = quick_run
    out = tmp_path / "run"
    shutil.copytree(src, out)
    path = out / "shards" / f"{task.name}.json"
    shard = json.loads(path.read_text())
    shard["versions"]["protocol"] = "lift-and-shake/2"
    path.write_text(json.dumps(shard))
    result = run_experiment([task], out, seeds=2, plan_params=params, progress=False)
    assert f"protocol lift-and-shake/2 -> {EVALUATOR_PROTOCOL}" in result["failed"][task.name]
    assert json.loads(path.read_text()) == shard


def test_a_dataset_labelled_under_another_stack_is_not_extended(tmp_path):
    from steingrasp.data.generate import generate

    (tmp_path / "generation.json").write_text(
        json.dumps({"versions": {**stack_versions(), "mujoco": "4.1.0"}})
    )
    with pytest.raises(ValueError, match="another evaluator stack"):
        generate([], tmp_path, progress=False)


def test_the_sim_extra_pins_what_the_constraints_pin():
    """`pip install steingrasp[sim]` outside this repository (no constraints file) gets the same
    evaluator stack as the demo, the tests and CI."""
    import tomllib

    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
        "optional-dependencies"
    ]
    pins = dict(
        line.split("#")[0].strip().split("==")
        for line in (ROOT / "constraints.txt").read_text().splitlines()
        if line.split("#")[0].strip()
    )
    for req in extras["sim"]:
        name, _, ver = req.partition("==")
        assert ver, f"the sim extra's {req!r} is not an exact pin"
        assert pins.get(name) == ver, f"{name}: sim extra {ver}, constraints.txt {pins.get(name)}"
