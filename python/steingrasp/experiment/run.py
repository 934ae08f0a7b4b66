"""Running the experiment: one task per (method, group), ``seeds`` plans each, top grasp executed.

A shard ``<method>__<group>.json`` holds, per seed, the executed grasp (TCP, quaternion, width),
its lift-and-shake outcome and the plan's timing. Finished shards are skipped, so a run resumes
after an interruption. The naive top-down baseline has no randomness: it runs once per group and
its one outcome counts for every seed.
"""

from __future__ import annotations

import json
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path

from ..data.generate import Group

#: Methods of the experiment: the naive baseline and the planner's methods.
ALL_METHODS = ("naive", "as-icp", "ebm", "hybrid-metrics", "hybrid", "hybrid+cost")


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
        return f"{self.method.replace('+', '_plus_')}__{self.group.name}"


def tasks_for(methods, groups: list[Group], split_of: dict[str, str]) -> list[ExperimentTask]:
    """Every (method, group) pair; ``split_of`` maps object ids to their split."""
    for m in methods:
        if m not in ALL_METHODS:
            raise ValueError(f"unknown method {m!r}; one of {', '.join(ALL_METHODS)}")
    # Group-major, so that a partial run covers every method on the same groups.
    return [
        ExperimentTask(m, g, split_of.get(g.object, "bundled")) for g in groups for m in methods
    ]


def run_task(task: ExperimentTask, out_dir, seeds: int, plan_params: dict) -> str:
    """Plans ``seeds`` times (the naive baseline once), executes each plan's top grasp and writes
    the task's shard; returns its path."""
    from .. import plan, sim
    from ..baselines import top_down

    view = task.group.view()
    cam = view.camera_pose[:3, 3]
    records = []
    for seed in range(1 if task.method == "naive" else seeds):
        t0 = time.perf_counter()
        if task.method == "naive":
            grasps = top_down(view.points, view.table_z)
        else:
            grasps = plan(view.points, method=task.method, table_z=view.table_z, viewpoint=cam,
                          seed=seed, threads=1, **plan_params)  # fmt: skip
        plan_s = time.perf_counter() - t0
        top = grasps.top(1)
        (outcome,) = sim.evaluate(view, top, workers=1)
        records.append(
            {
                "seed": seed,
                "reason": outcome.reason,
                "success": outcome.success,
                "tcp": top.tcp[0].tolist(),
                "quaternion": top.quaternions[0].tolist(),
                "width": float(top.widths[0]),
                "collision_free": bool(top.collision_free[0]),
                "plan_s": plan_s,
                "timing_s": dict(grasps.timing_s),
            }
        )
    shard = {
        "format": "steingrasp.experiment/1",
        "method": task.method,
        "group": asdict(task.group),
        "group_name": task.group.name,
        "object": task.group.object,
        "split": task.split,
        "seeds": seeds,
        "plan_params": plan_params,
        "records": records,
    }
    path = Path(out_dir) / f"{task.name}.json"
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(shard, indent=1))
    os.replace(tmp, path)
    return str(path)


def load_task_shard(path) -> dict:
    """A task shard, or ValueError if it is not a readable one."""
    try:
        d = json.loads(Path(path).read_text())
        if d.get("format") != "steingrasp.experiment/1" or not d.get("records"):
            raise ValueError("not an experiment shard")
    except (OSError, ValueError) as e:
        raise ValueError(f"{path}: not a readable experiment shard ({e})") from e
    return d


def run_experiment(tasks, out_dir, seeds=10, plan_params=None, workers=1, progress=True) -> dict:
    """Runs the tasks whose shards are missing; ``{"done", "skipped", "failed", "elapsed_s"}``."""
    out = Path(out_dir)
    (out / "shards").mkdir(parents=True, exist_ok=True)
    params = dict(plan_params or {})

    def done_already(t: ExperimentTask) -> bool:
        try:
            load_task_shard(out / "shards" / f"{t.name}.json")
            return True
        except ValueError:
            return False

    todo = [t for t in tasks if not done_already(t)]
    result = {"done": [], "skipped": [t.name for t in tasks if t not in todo], "failed": {}}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), desc="experiment", unit="task", smoothing=0.1)
    t0 = time.perf_counter()

    def record(t: ExperimentTask, fn) -> None:
        try:
            fn()
            result["done"].append(t.name)
        except Exception as e:  # one failing task must not lose the others
            result["failed"][t.name] = f"{type(e).__name__}: {e}"
        if bar is not None:
            bar.update()

    if workers <= 1:
        for t in todo:
            record(t, lambda t=t: run_task(t, out / "shards", seeds, params))
    else:
        import multiprocessing as mp

        with ProcessPoolExecutor(int(workers), mp_context=mp.get_context("spawn")) as ex:
            futs = {ex.submit(run_task, t, out / "shards", seeds, params): t for t in todo}
            for f in as_completed(futs):
                record(futs[f], f.result)
    if bar is not None:
        bar.close()
    result["elapsed_s"] = time.perf_counter() - t0
    return result


__all__ = ["ALL_METHODS", "ExperimentTask", "load_task_shard", "run_experiment", "tasks_for"]
