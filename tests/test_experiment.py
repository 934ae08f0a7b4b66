"""The experiment: a --quick run end to end, its report's structure and provenance."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("mujoco")

from steingrasp.cli import main  # noqa: E402
from steingrasp.ebm.checkpoint import model_paths  # noqa: E402
from steingrasp.experiment.report import THRESHOLDS  # noqa: E402
from steingrasp.experiment.run import load_task_shard, tasks_for  # noqa: E402
from steingrasp.sim import REASONS  # noqa: E402


def test_quick_experiment_end_to_end(tmp_path):
    methods = ["naive", "as-icp"]
    if model_paths("ycb_group")[0].is_file():
        methods.append("hybrid")
    out = tmp_path / "run"
    rc = main(["experiment", "run", "--quick", "-q", "--methods", ",".join(methods),
               "--out", str(out)])  # fmt: skip
    assert rc == 0
    report = json.loads((out / "report.json").read_text())
    for name in ("report.md", "kde.png", "diversity.png"):
        assert (out / name).stat().st_size > 0
    assert sorted(report["methods"]) == sorted(methods)
    # Every number comes from this run's shards: recompute them.
    shards = [load_task_shard(out / "shards" / n) for n in report["shards"]]
    assert len(shards) == 2 * len(methods)
    for m, s in report["methods"].items():
        mine = [x for x in shards if x["method"] == m]
        rates = np.array([np.mean([r["success"] for r in x["records"]]) for x in mine])
        assert s["groups"] == len(mine)
        assert s["mean"] == pytest.approx(rates.mean())
        assert s["std"] == pytest.approx(rates.std())
        for t in THRESHOLDS:
            assert s[f"frac_ge_{t}"] == pytest.approx((rates >= t).mean())
        counts = {k: sum(r["reason"] == k for x in mine for r in x["records"]) for k in REASONS}
        assert s["reasons"] == counts
        assert sum(counts.values()) == s["attempts"]
        assert s["plan_s_median"] > 0 or m == "naive"
    md = (out / "report.md").read_text()
    for m in methods:
        assert f"| {m} |" in md
    # Resuming does not redo finished tasks.
    before = {p.name: p.stat().st_mtime_ns for p in (out / "shards").iterdir()}
    assert main(["experiment", "run", "--quick", "-q", "--methods", ",".join(methods),
                 "--out", str(out)]) == 0  # fmt: skip
    assert before == {p.name: p.stat().st_mtime_ns for p in (out / "shards").iterdir()}


def test_unknown_method_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown method"):
        tasks_for(["magic"], [], {})


def test_report_of_an_empty_folder_is_a_clear_error(tmp_path, capsys):
    assert main(["experiment", "report", str(tmp_path)]) == 2
    assert "no experiment shards" in capsys.readouterr().err
