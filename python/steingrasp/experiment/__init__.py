"""The experiment of the paper: every method on every group, the top grasp of each plan executed.

:func:`~steingrasp.experiment.run.run_experiment` writes one JSON shard per (method, group) with
one record per seed; :func:`~steingrasp.experiment.report.build_report` turns the shards into
the paper's table, the KDE of group success rates, grasp diversity, timing and failure reasons.
"""

from .report import build_report
from .run import ExperimentTask, run_experiment, tasks_for

__all__ = ["ExperimentTask", "build_report", "run_experiment", "tasks_for"]
