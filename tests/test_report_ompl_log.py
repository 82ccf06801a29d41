"""OMPL benchmark logs of the records' OMPL runs: OMPL's own script reads them into a database with one
run per ``ompl_runs`` entry; the same records give the same bytes; records without the column are
refused in one line, and ``graspbench-report --ompl-log`` writes the logs of a run folder."""

from __future__ import annotations

import dataclasses
import json
import sqlite3
import subprocess
import sys
from pathlib import Path
from typing import Any

import pandas as pd
import pytest

from graspbench.cli import report_main
from graspbench.errors import ConfigError
from graspbench.experiment.key import TrialKey
from graspbench.experiment.settings import StudySettings
from graspbench.experiment.store import RecordStore
from graspbench.experiment.trial import run_trial
from graspbench.report import ompl_logs, recorded_machine, write_ompl_logs
from graspbench.report.ompl_log import GRASPBENCH_STATUSES, OMPL_STATUS_OF, OMPL_STATUSES
from graspbench.vocabulary import SEGMENTS, SELECTIONS

REPO = Path(__file__).resolve().parents[1]
STATISTICS = Path(sys.executable).parent / "ompl_benchmark_statistics"  # OMPL's script, as the README runs it
KEYS = (
    TrialKey("pick_place", "on_table", "pringles", None, 0, 0),
    TrialKey("pick_place", "on_table", "pringles", None, 1, 0),
    TrialKey("pour", "pour", "white_cup", "red_cup", 0, 0),
)


@pytest.fixture(scope="module")
def study() -> tuple[dict[str, Any], dict[TrialKey, list[dict[str, Any]]]]:
    """Real trials of a small study (planned only, about a second each) and its settings as meta.json holds
    them."""
    settings = StudySettings(execute=None)
    rows = {key: run_trial(settings, key) for key in KEYS}
    return {"planner": dataclasses.asdict(settings.planner), "seed": 0}, rows


@pytest.fixture(scope="module")
def records(study: tuple[dict[str, Any], dict[TrialKey, list[dict[str, Any]]]]) -> pd.DataFrame:
    return pd.DataFrame([row for rows in study[1].values() for row in rows])


@pytest.fixture(scope="module")
def settings(study: tuple[dict[str, Any], dict[TrialKey, list[dict[str, Any]]]]) -> dict[str, Any]:
    return study[0]


def _database(logs: list[Path], db: Path) -> sqlite3.Connection:
    """The database OMPL's ``ompl_benchmark_statistics`` builds of ``logs``."""
    proc = subprocess.run(
        [str(STATISTICS), *map(str, logs), "-d", str(db)], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 0, proc.stderr
    conn = sqlite3.connect(db)
    conn.row_factory = sqlite3.Row
    return conn


def _expected(records: pd.DataFrame) -> dict[tuple[str, str, str | None], list[dict[str, Any]]]:
    """(experiment, object, receiver) -> the ompl_runs entries of its records, in trial order, with trial."""
    out: dict[tuple[str, str, str | None], list[dict[str, Any]]] = {}
    for row in records.sort_values("trial", kind="stable").to_dict("records"):
        entries = json.loads(row["ompl_runs"])
        if entries:
            receiver = None if pd.isna(row["receiver"]) else row["receiver"]
            key = (f"{row['task']}.{row['variant']}.{row['selection']}", row["object"], receiver)
            out.setdefault(key, []).extend({**e, "trial": row["trial"]} for e in entries)
    return out


# ------------------------------------------------------------------------------- OMPL's parser reads them
def test_the_database_holds_one_run_per_ompl_runs_entry(
    records: pd.DataFrame, settings: dict[str, Any], tmp_path: Path
) -> None:
    logs = write_ompl_logs(records, tmp_path / "logs", settings=settings)
    conn = _database(logs, tmp_path / "ompl.db")
    expected = _expected(records)
    experiments = conn.execute("SELECT * FROM experiments").fetchall()
    assert len(experiments) == len(logs) == len(expected) == 10  # 2 conditions × 5 selections
    for exp in experiments:
        assert exp["version"].startswith("OMPL ") and exp["seed"] == "0"
        assert exp["timelimit"] == settings["planner"]["time_limit_s"] and exp["memorylimit"] == 0
        assert exp["name"] == f"{exp['task']}.{exp['variant']}.{exp['selection']}"
        runs = conn.execute(
            "SELECT runs.*, plannerConfigs.name AS planner, plannerConfigs.settings AS planner_settings "
            "FROM runs JOIN plannerConfigs ON runs.plannerid = plannerConfigs.id "
            "WHERE experimentid = ? ORDER BY runs.id",
            (exp["id"],),
        ).fetchall()
        entries = expected[(exp["name"], exp["object"], exp["receiver"])]
        assert len(runs) == len(entries), exp["name"]
        assert exp["runcount"] == len(entries)
        assert exp["totaltime"] == pytest.approx(sum(e["time_s"] for e in entries), abs=1e-6)
        for run, e in zip(runs, entries, strict=True):
            assert run["planner"] == f"geometric_{e['planner']}"
            assert "time_limit_s = " in run["planner_settings"]
            # SQLite's own text-to-REAL conversion may land one ulp off the written decimal
            assert run["time"] == pytest.approx(e["time_s"], rel=1e-12) and run["memory"] is None
            assert run["solved"] == int(e["solved"]) and run["straight_line"] == int(e["line"])
            if e["solved"]:
                assert run["solution_length"] == pytest.approx(e["length_rad"], rel=1e-12)
            else:
                assert run["solution_length"] is None
            assert GRASPBENCH_STATUSES[run["graspbench_status"]] == e["status"]
            assert OMPL_STATUSES[run["status"]] == OMPL_STATUS_OF[e["status"]]
            assert SEGMENTS[run["task_segment"]] == e["segment"]
            assert (run["attempts"], run["checks"], run["trial"]) == (e["attempts"], e["checks"], e["trial"])
    enums = conn.execute("SELECT name, value, description FROM enums ORDER BY name, value").fetchall()
    by_name: dict[str, list[str]] = {}
    for name, value, description in enums:
        assert value == len(by_name.setdefault(name, []))
        by_name[name].append(description)
    assert by_name == {
        "status": list(OMPL_STATUSES),
        "graspbench_status": list(GRASPBENCH_STATUSES),
        "task_segment": list(SEGMENTS),
    }


def test_every_status_maps_to_an_ompl_status(records: pd.DataFrame, tmp_path: Path) -> None:
    """A synthetic row holding one run of each of our statuses, read back by OMPL's script."""
    row = records[records["task"] == "pick_place"].iloc[[0]].copy()
    entries = [
        {
            "segment": "reach",
            "planner": "RRTConnect",
            "status": status,
            "solved": status == "exact",
            "line": False,
            "attempts": 2 if status == "invalid_path" else 1,
            "time_s": 0.25,
            "checks": 100 + i,
            "length_rad": 1.5 if status == "exact" else None,
        }
        for i, status in enumerate(GRASPBENCH_STATUSES)
    ]
    row["ompl_runs"] = json.dumps(entries)
    logs = write_ompl_logs(row, tmp_path / "logs")
    rows = _database(logs, tmp_path / "ompl.db").execute("SELECT * FROM runs ORDER BY checks").fetchall()
    got = {
        GRASPBENCH_STATUSES[r["graspbench_status"]]: (
            OMPL_STATUSES[r["status"]],
            r["solved"],
            r["correct_solution_strict"],
            r["solution_length"],
        )
        for r in rows
    }
    assert got == {
        "exact": ("Exact solution", 1, 1, 1.5),
        "timeout": ("Timeout", 0, None, None),
        "approximate": ("Approximate solution", 0, None, None),
        "invalid_start": ("Invalid start", 0, None, None),
        "invalid_goal": ("Invalid goal", 0, None, None),
        "invalid_path": ("Exact solution", 0, 0, None),  # OMPL's exact path, refused by re-validation
    }


def test_the_same_records_give_the_same_bytes(records: pd.DataFrame, settings: dict[str, Any]) -> None:
    logs = ompl_logs(records, settings=settings)
    assert ompl_logs(records.sample(frac=1.0, random_state=3), settings=settings) == logs  # any row order
    # One log per condition × selection: <task>.<variant>.<selection>.<object>[.<receiver>].log
    names = {".".join(p for p in key if p) + ".log": len(e) for key, e in _expected(records).items()}
    assert {log.filename: log.n_runs for log in logs} == names
    assert [log.experiment for log in logs][:5] == [f"pick_place.on_table.{s}" for s in SELECTIONS]


def test_the_machine_comes_from_the_records_report_when_there_is_one(records: pd.DataFrame) -> None:
    machine = recorded_machine(REPO / "results" / "paper_physics")
    assert machine is not None and machine["cpus"] >= 1 and "mujoco" in machine
    assert recorded_machine(REPO / "configs") is None
    text = ompl_logs(records, machine=machine)[0].text
    assert "Running on unrecorded" in text and f"platform: {machine['platform']}" in text
    assert "source: the machine the study ran on" in text
    here = ompl_logs(records)[0].text
    assert "source: the current host" in here and "0 common properties" in here


# ----------------------------------------------------------------------------------------------- refusals
@pytest.mark.parametrize("how", ["dropped", "missing"])
def test_records_without_ompl_runs_are_refused_in_one_line(
    records: pd.DataFrame, tmp_path: Path, how: str
) -> None:
    old = records.drop(columns="ompl_runs") if how == "dropped" else records.assign(ompl_runs=None)
    with pytest.raises(ConfigError) as err:
        write_ompl_logs(old, tmp_path / "logs")
    message = str(err.value)
    assert "\n" not in message and "ompl_runs" in message and "rerun the study" in message
    assert not (tmp_path / "logs").exists()


def test_a_malformed_entry_is_refused(records: pd.DataFrame, tmp_path: Path) -> None:
    bad = records.copy()
    bad.loc[bad.index[0], "ompl_runs"] = json.dumps([{"segment": "reach", "status": "lost"}])
    with pytest.raises(ConfigError, match="lacks planner"):
        write_ompl_logs(bad, tmp_path / "logs")
    assert not (tmp_path / "logs").exists()


def test_other_logs_in_the_folder_are_refused(records: pd.DataFrame, tmp_path: Path) -> None:
    out = tmp_path / "logs"
    write_ompl_logs(records, out)
    write_ompl_logs(records, out)  # writing the same export again is fine
    (out / "ompl_other_run.log").write_text("")
    with pytest.raises(ConfigError, match=r"ompl_other_run\.log"):
        write_ompl_logs(records, out)


# --------------------------------------------------------------------------------------------------- CLI
def test_cli_writes_the_logs_of_a_run_folder(
    study: tuple[dict[str, Any], dict[TrialKey, list[dict[str, Any]]]],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    settings, rows = study
    store = RecordStore(tmp_path / "run", settings=settings)
    for key, trial_rows in rows.items():
        store.append(key.as_dict(), trial_rows)
    store.close()
    report_main([str(tmp_path / "run"), "--ompl-log", str(tmp_path / "logs")])
    lines = capsys.readouterr().out.strip().splitlines()
    logs = sorted((tmp_path / "logs").glob("*.log"))
    assert len(lines) == len(logs) == 10
    assert sorted(line.removeprefix("graspbench-report: ") for line in lines) == [str(p) for p in logs]
    assert not (tmp_path / "run" / "report").exists()  # the logs instead of the report
    text = (tmp_path / "logs" / "pour.pour.avg.white_cup.red_cup.log").read_text()
    assert f"{settings['planner']['time_limit_s']!r} seconds per run" in text
    assert "receiver TEXT = red_cup" in text


def test_cli_refuses_records_made_before_ompl_runs(
    records: pd.DataFrame, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    old = tmp_path / "old"
    old.mkdir()
    records.drop(columns=["ompl_runs"]).to_parquet(old / "records.parquet")  # an older study's format
    with pytest.raises(SystemExit) as exit_:
        report_main([str(old), "--ompl-log", str(tmp_path / "logs")])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("graspbench-report: error: records lack column ompl_runs")
    assert not (tmp_path / "logs").exists()
