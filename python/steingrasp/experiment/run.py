"""Running the experiment: one task per (method, group), ``seeds`` plans each, top grasp executed.

A shard ``<method>__<group>.json`` holds, per seed, the executed grasp (TCP, quaternion, width),
its lift-and-shake outcome and the plan's timing. Finished shards are skipped, so a run resumes
after an interruption; a shard with fewer seeds than asked for is extended with the missing ones
(same planner parameters only). The naive top-down baseline has no randomness: it runs once per
group and its one outcome counts for every seed. Tasks run in a local process pool or on Ray
(:mod:`steingrasp.parallel`).
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..data.generate import Group
from ..io import atomic_write
from ..methods import LEARNED_METHODS, METHODS
from ..provenance import require_same_stack, source_commit, stack_versions

#: Methods of the experiment: the naive baseline and the planner's methods (their registry,
#: :data:`steingrasp.methods.METHODS`, in its order).
ALL_METHODS = ("naive", *METHODS)
#: Shard format.
FORMAT = "steingrasp.experiment/1"
#: A run folder's record of the stack it runs under (:func:`check_run_environment`).
ENVIRONMENT_FILE = "environment.json"


@dataclass(frozen=True)
class ExperimentTask:
    """One method on one group.

    Attributes
    ----------
    method : str
    group : Group
    split : str
        ``"train"``, ``"unseen"`` or ``"bundled"``.
    """

    method: str
    group: Group
    split: str

    @property
    def name(self) -> str:
        m = self.method.replace("+", "_plus_").replace(":", "_with_")
        return f"{m}__{self.group.name}"


def parse_method(spec: str) -> tuple[str, dict]:
    """``"hybrid:ycb_round2"`` -> ``("hybrid", {"model": "ycb_round2"})``; ValueError if the
    method is unknown or a model is given to a method without one."""
    method, _, model = spec.partition(":")
    if method not in ALL_METHODS:
        raise ValueError(f"unknown method {method!r}; one of {', '.join(ALL_METHODS)}")
    if not model:
        return method, {}
    if method not in LEARNED_METHODS:
        raise ValueError(f"{method!r} takes no model (got {spec!r})")
    return method, {"model": model}


def tasks_for(methods, groups: list[Group], split_of: dict[str, str]) -> list[ExperimentTask]:
    """Every (method, group) pair; ``split_of`` maps object ids to their split."""
    for m in methods:
        parse_method(m)
    # Group-major, so that a partial run covers every method on the same groups.
    return [
        ExperimentTask(m, g, split_of.get(g.object, "bundled")) for g in groups for m in methods
    ]


def seeds_needed(method: str, seeds: int) -> int:
    """Plans a finished task holds: one for the deterministic naive baseline, else ``seeds``."""
    return 1 if method == "naive" else int(seeds)


def seed_planner(method_spec: str, view, plan_params: dict):
    """``plan(seed) -> GraspSet`` of a method (``METHOD[:MODEL]``) on a group's view, as the
    experiment plans it (one thread, the view's camera as the viewpoint)."""
    from .. import plan
    from ..baselines import top_down

    method, model = parse_method(method_spec)

    def plan_seed(seed: int):
        if method == "naive":
            return top_down(view.points, view.table_z, gripper=plan_params.get("gripper"))
        return plan(
            view.points,
            method=method,
            table_z=view.table_z,
            viewpoint=view.camera_pose[:3, 3],
            seed=seed,
            threads=1,
            **plan_params,
            **model,
        )

    return plan_seed


def check_replans(path, record: dict, plan_seed) -> None:
    """ValueError unless ``plan_seed`` plans the record's grasp again, bit for bit."""
    d = record_difference(plan_seed(int(record["seed"])).top(1), record)
    if d != 0.0:
        raise ValueError(
            f"{path}: seed {record['seed']} no longer plans the recorded grasp (differs by "
            f"{d:.2e}); the code or a model changed since, so its seeds cannot be extended. "
            "Re-run the method in full in a new folder (docs/splits.md)"
        )


def run_task(task: ExperimentTask, out_dir, seeds: int, plan_params: dict) -> str:
    """Plans the seeds the task's shard lacks (the naive baseline once), executes each plan's top
    grasp and writes the shard; returns its path.

    ValueError if an existing shard was made with other planner parameters, or if its last
    recorded seed no longer plans the recorded grasp bit for bit (the code or a model changed:
    extending it would mix two planners, docs/splits.md); the shard is left as is.
    """
    from .. import sim

    path = Path(out_dir) / f"{task.name}.json"
    records = []
    try:
        old = load_task_shard(path)
    except ValueError:  # none yet, or unreadable: its seeds are planned again
        old = None
    if old is not None:
        _refuse_other_stack(path, old.get("versions"))
        if old["plan_params"] != plan_params:
            raise ValueError(
                f"{path} was made with planner parameters {old['plan_params']}, not "
                f"{plan_params}; use another output folder"
            )
        records = old["records"]
    view = task.group.view()
    plan_seed = seed_planner(task.method, view, plan_params)
    wanted = seeds_needed(task.method, seeds)
    if records and len(records) < wanted:
        check_replans(path, records[-1], plan_seed)
    for seed in range(len(records), wanted):
        t0 = time.perf_counter()
        grasps = plan_seed(seed)
        plan_s = time.perf_counter() - t0
        top = grasps.top(1)
        (outcome,) = sim.evaluate(view, top, workers=1, gripper=hand_of(task.method, plan_params))
        records.append(
            {
                "seed": seed,
                "reason": outcome.reason,
                "success": outcome.success,
                "tcp": top.tcp[0].tolist(),
                "quaternion": top.quaternions[0].tolist(),
                "width": float(top.widths[0]),
                "collision_free": bool(top.collision_free[0]),
                "grasp_penetration": outcome.grasp_penetration,
                "penetrated": outcome.penetrated,
                "plan_s": plan_s,
                "timing_s": dict(grasps.timing_s),
            }
        )
    shard = {
        "format": FORMAT,
        "method": task.method,
        "group": asdict(task.group),
        "group_name": task.group.name,
        "object": task.group.object,
        "split": task.split,
        "seeds": max(int(seeds), len(records)),
        "plan_params": plan_params,
        "versions": stack_versions(),
        "records": records,
    }
    if old is not None and "probability" in old:  # the scored records keep their settings
        shard["probability"] = old["probability"]
    atomic_write(path, json.dumps(shard, indent=1))
    return str(path)


def hand_of(method: str, plan_params: dict):
    """The gripper whose hand executes a method's grasps: the run's gripper (``plan_params``'
    "gripper", None for the default hand), the naive baseline's too (its top-down grasp is
    built for that hand: :func:`steingrasp.baselines.top_down`). ``method`` is kept for the
    callers that name it."""
    del method
    return plan_params.get("gripper")


def _refuse_other_stack(where, recorded: dict | None) -> None:
    """ValueError if ``recorded`` (a shard's or a run's versions) is not this environment's
    stack: a run's verdicts are only comparable under one simulator and one protocol."""
    require_same_stack(recorded, where, "verdicts")


def check_run_environment(out_dir) -> None:
    """Records this environment's stack in a new run folder's ``environment.json``, or
    ValueError if the folder's recorded stack differs (the run is not extended)."""
    path = Path(out_dir) / ENVIRONMENT_FILE
    if path.is_file():
        try:
            recorded = json.loads(path.read_text())
        except ValueError as e:
            raise ValueError(f"{path}: unreadable ({e}); the run's stack is unknown") from e
        _refuse_other_stack(path.parent, recorded)
        return
    if any(Path(out_dir).glob("shards/*.json")):
        # A folder made before environments were recorded: its stack is unknown.
        _refuse_other_stack(path.parent, None)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, json.dumps(stack_versions(), indent=1) + "\n")


def record_difference(top, record: dict) -> float:
    """Largest absolute difference between a plan's top grasp (a one-grasp ``GraspSet``) and a
    shard record: TCP, quaternion and width (0.0: bit for bit equal)."""
    return max(
        float(np.abs(top.tcp[0] - np.asarray(record["tcp"])).max()),
        float(np.abs(top.quaternions[0] - np.asarray(record["quaternion"])).max()),
        abs(float(top.widths[0]) - float(record["width"])),
    )


def record_invocation(out_dir, argv: list[str]) -> None:
    """Appends this run's command, commit and start time to ``<out_dir>/runs.json``, so the
    report can say which commit ran the experiment (every resumption is listed)."""
    path = Path(out_dir) / "runs.json"
    try:
        runs = json.loads(path.read_text())
    except (OSError, ValueError):
        runs = []
    runs.append(
        {
            "argv": list(argv),
            "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            **source_commit(),
            "versions": stack_versions(),
        }
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, json.dumps(runs, indent=1))


def load_task_shard(path) -> dict:
    """A task shard, or ValueError if it is not a readable one."""
    try:
        d = json.loads(Path(path).read_text())
        if d.get("format") != FORMAT or not d.get("records"):
            raise ValueError("not an experiment shard")
    except (OSError, ValueError) as e:
        raise ValueError(f"{path}: not a readable experiment shard ({e})") from e
    return d


def run_experiment(
    tasks, out_dir, seeds=10, plan_params=None, workers=1, progress=True, executor="local"
) -> dict:
    """Runs the tasks whose shards are missing or short of seeds, in a local pool of ``workers``
    processes or on Ray; ``{"done", "skipped", "failed", "elapsed_s"}``."""
    from ..parallel import check_executor, run_tasks

    check_executor(executor, workers)
    out = Path(out_dir)
    check_run_environment(out)
    (out / "shards").mkdir(parents=True, exist_ok=True)
    params = dict(plan_params or {})

    def done_already(t: ExperimentTask) -> bool:
        try:
            shard = load_task_shard(out / "shards" / f"{t.name}.json")
        except ValueError:
            return False
        return len(shard["records"]) >= seeds_needed(t.method, seeds)

    todo = [t for t in tasks if not done_already(t)]
    result = run_tasks(
        run_task,
        todo,
        (out / "shards", seeds, params),
        name=lambda t: t.name,
        workers=workers,
        executor=executor,
        progress=progress,
        desc="experiment",
    )
    return {**result, "skipped": [t.name for t in tasks if t not in todo]}


__all__ = [
    "ALL_METHODS",
    "ENVIRONMENT_FILE",
    "LEARNED_METHODS",
    "check_run_environment",
    "ExperimentTask",
    "load_task_shard",
    "parse_method",
    "record_difference",
    "record_invocation",
    "run_experiment",
    "seeds_needed",
    "tasks_for",
]
