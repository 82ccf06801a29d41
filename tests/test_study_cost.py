"""scripts/study_cost.py: the cost line of a finished run folder."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_cost_line_counts_trials_and_writes_cost_txt(tmp_path: Path) -> None:
    run = tmp_path / "run"
    run.mkdir()
    keys = [
        {
            "task": "pick_place",
            "variant": "on_table",
            "object": "can",
            "receiver": None,
            "trial": t,
            "seed": 0,
        }
        for t in (0, 1, 2, 3)
    ]
    error = [{"selection": "avg", "failure_reason": "error"}]
    done = [{"selection": "avg", "failure_reason": ""}]
    records = [(keys[0], error), *((k, done) for k in keys)]  # trial 0 failed, then was retried: once
    lines = [json.dumps({"key": k, "rows": rows}) for k, rows in records]
    (run / "records.jsonl").write_text("\n".join(lines) + "\n", encoding="utf-8")
    out = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "study_cost.py"), str(run), "--wall", "10", "--workers", "2"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    m = re.match(r"4 trials in 10 s on 2 workers: 5\.00 core-s per trial = ([\d,]+) check-equivalents", out)
    assert m, out
    raw_us = float(re.search(r"one raw check ([\d.]+) µs", out).group(1))  # type: ignore[union-attr]
    assert abs(int(m.group(1).replace(",", "")) - 5e6 / raw_us) <= 1e-3 * 5e6 / raw_us + 1
    assert (run / "cost.txt").read_text(encoding="utf-8").strip() == out.strip()


def test_a_folder_without_records_is_refused_in_one_line(tmp_path: Path) -> None:
    res = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "study_cost.py"), str(tmp_path), "--wall", "1"],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 1
    assert res.stderr.strip().count("\n") == 0 and "records.jsonl" in res.stderr


def test_split_counts_ranking_per_trial_and_plans_and_executions_per_distinct_grasp(tmp_path: Path) -> None:
    """Two selections that chose grasp 3 share one plan and one execution; a failed plan has no
    execution; a selection without a grasp costs nothing; ranking counts once per trial."""
    sys.path.insert(0, str(ROOT / "scripts"))
    import pandas as pd
    from study_cost import split

    key = {"task": "pour", "variant": "pour", "object": "can", "receiver": "cup", "seed": 0}
    rows = [
        {**key, "trial": 0, "selection": "start", "grasp_id": 3, "rank_time_s": 0.1, "plan_time_s": 1.0,
         "exec_wall_s": 5.0},
        {**key, "trial": 0, "selection": "avg", "grasp_id": 3, "rank_time_s": 0.3, "plan_time_s": 1.0,
         "exec_wall_s": 5.0},
        {**key, "trial": 0, "selection": "worst", "grasp_id": 7, "rank_time_s": 0.3, "plan_time_s": 2.0,
         "exec_wall_s": None},
        {**key, "trial": 1, "selection": "start", "grasp_id": -1, "rank_time_s": 0.2, "plan_time_s": 0.0,
         "exec_wall_s": None},
        {"task": "pick_place", "variant": "on_table", "object": "can", "receiver": None, "seed": 0,
         "trial": 0, "selection": "start", "grasp_id": 1, "rank_time_s": 0.05, "plan_time_s": 0.5,
         "exec_wall_s": 1.0},
    ]  # fmt: skip
    table = split(pd.DataFrame(rows))
    assert table.loc["pour", "trials"] == 2
    assert table.loc["pour", "ranking"] == 0.25  # (0.3 + 0.2) / 2
    assert table.loc["pour", "planning"] == 1.5  # (1 + 2 + 0) / 2
    assert table.loc["pour", "execution"] == 2.5  # (5 + 0) / 2
    assert table.loc["pour", "total"] == 4.25
    assert table.loc["pick_place", "total"] == 1.55
    assert table.loc["all", "trials"] == 3
    assert abs(table.loc["all", "worker_h"] - (8.5 + 1.55) / 3600) < 0.01


def test_the_recorded_run_is_read_from_report_md(tmp_path: Path) -> None:
    """Wall time and workers of the run a results folder's report.md recorded: the command's
    executor.workers, else the machine's cores."""
    sys.path.insert(0, str(ROOT / "scripts"))
    from study_cost import recorded_run

    machine = "- **machine**: {'cpus': 4, 'platform': 'Linux'}\n"
    (tmp_path / "report.md").write_text(
        "## Run\n\n- **command**: graspbench executor.workers=2\n- **wall_time_s**: 4975.1\n" + machine
    )
    assert recorded_run(tmp_path) == (4975.1, 2, 4)
    (tmp_path / "report.md").write_text("- **command**: graspbench\n- **wall_time_s**: 12.0\n" + machine)
    assert recorded_run(tmp_path) == (12.0, 4, 4)
    (tmp_path / "report.md").write_text("- **command**: graspbench\n")
    with pytest.raises(ValueError, match="no wall_time_s"):
        recorded_run(tmp_path)


def test_the_cost_model_projects_the_split_it_comes_from() -> None:
    """Per task: ranking per trial, planning per distinct plan, execution per simulated second; the
    projection from them is the records' worker-seconds shared by the workers."""
    sys.path.insert(0, str(ROOT / "scripts"))
    import pandas as pd
    from study_cost import cost_model, projected_wall, split

    key = {"task": "pour", "variant": "pour", "object": "can", "receiver": "cup", "seed": 0}
    rows = [
        {**key, "trial": 0, "selection": "start", "grasp_id": 3, "rank_time_s": 0.2, "plan_time_s": 1.0,
         "exec_wall_s": 2.0, "exec_sim_s": 50.0},
        {**key, "trial": 0, "selection": "avg", "grasp_id": 3, "rank_time_s": 0.2, "plan_time_s": 1.0,
         "exec_wall_s": 2.0, "exec_sim_s": 50.0},
        {**key, "trial": 0, "selection": "worst", "grasp_id": 7, "rank_time_s": 0.2, "plan_time_s": 3.0,
         "exec_wall_s": None, "exec_sim_s": None},
        {**key, "trial": 1, "selection": "start", "grasp_id": 4, "rank_time_s": 0.4, "plan_time_s": 2.0,
         "exec_wall_s": 4.0, "exec_sim_s": 50.0},
    ]  # fmt: skip
    df = pd.DataFrame(rows)
    m = cost_model(df).loc["pour"]
    assert m["trials"] == 2 and m["ranking_s"] == pytest.approx(0.3)
    assert m["plans_per_trial"] == 1.5 and m["s_per_plan"] == pytest.approx(2.0)
    assert m["executions_per_trial"] == 1.0 and m["sim_s_per_execution"] == 50.0
    assert m["cost_per_sim_s"] == pytest.approx(6.0 / 100.0)
    worker_s = split(df).loc["pour", "total"] * 2
    assert projected_wall(cost_model(df), workers=2) == pytest.approx(worker_s / 2)
    assert projected_wall(cost_model(df), workers=1, trials={"pour": 4}) == pytest.approx(2 * worker_s)
