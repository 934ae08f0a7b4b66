"""Running independent tasks in a local process pool or on a Ray cluster, with a progress bar.

Dataset generation and the experiment both call :func:`run_tasks`. A failing task is recorded
and the others go on, so a long run loses nothing but that task's shard.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed

EXECUTORS = ("local", "ray")


def check_executor(executor: str, workers: int) -> None:
    """ValueError unless ``executor`` is known and ``workers >= 1``."""
    if executor not in EXECUTORS:
        raise ValueError(f"executor must be 'local' or 'ray', got {executor!r}")
    if int(workers) < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")


def run_tasks(
    fn: Callable,
    items: Sequence,
    args: tuple = (),
    *,
    name: Callable[[object], str] = str,
    workers: int = 1,
    executor: str = "local",
    progress: bool = True,
    desc: str = "tasks",
    unit: str = "task",
) -> dict:
    """Calls ``fn(item, *args)`` for every item.

    ``fn`` must be importable at module level (it is sent to other processes). ``executor="ray"``
    runs the calls as Ray tasks of one CPU each (``RAY_ADDRESS`` selects a cluster, a local one
    is started otherwise; ``workers`` is then ignored).

    Returns
    -------
    dict
        ``{"done": [names], "failed": {name: "Type: message"}, "elapsed_s": float}``.
    """
    check_executor(executor, workers)
    done, failed = [], {}
    bar = None
    if progress and items:
        from tqdm import tqdm

        bar = tqdm(total=len(items), desc=desc, unit=unit, smoothing=0.1)

    def record(item, call) -> None:
        try:
            call()
            done.append(name(item))
        except Exception as e:  # one failing task must not lose the others
            failed[name(item)] = f"{type(e).__name__}: {e}"
        if bar is not None:
            bar.update()

    t0 = time.perf_counter()
    try:
        if executor == "ray":
            _run_ray(fn, items, args, record)
        elif int(workers) == 1:
            for item in items:
                record(item, lambda item=item: fn(item, *args))
        else:
            import multiprocessing as mp

            with ProcessPoolExecutor(int(workers), mp_context=mp.get_context("spawn")) as ex:
                futures = {ex.submit(fn, item, *args): item for item in items}
                for f in as_completed(futures):
                    record(futures[f], f.result)
    finally:
        if bar is not None:
            bar.close()
    return {"done": sorted(done), "failed": failed, "elapsed_s": time.perf_counter() - t0}


def _run_ray(fn: Callable, items: Sequence, args: tuple, record) -> None:
    """Runs the calls as Ray tasks (``pip install 'ray>=2.9,<3'``)."""
    try:
        import ray
    except ModuleNotFoundError as e:
        raise ModuleNotFoundError("executor='ray' needs Ray: pip install 'ray>=2.9,<3'") from e
    started = not ray.is_initialized()
    if started:
        ray.init(ignore_reinit_error=True, log_to_driver=False)
    try:
        task = ray.remote(num_cpus=1)(fn)
        pending = {task.remote(item, *args): item for item in items}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            item = pending.pop(ready[0])
            record(item, lambda ref=ready[0]: ray.get(ref))
    finally:
        if started:
            ray.shutdown()


__all__ = ["EXECUTORS", "check_executor", "run_tasks"]
