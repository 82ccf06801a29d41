"""A small real study, executed in physics (the default), gives the same records whatever runs it: serial,
2 local workers, Ray; and judged without execution, the same planned records."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from graspbench.experiment.key import TrialKey
from graspbench.experiment.runner import run_study
from graspbench.experiment.store import RecordStore
from graspbench.experiment.trial import StudySettings, run_trial
from graspbench.vocabulary import EXEC_COLUMNS, TIME_COLUMNS

TIMING = list(TIME_COLUMNS)
KEYS = [
    TrialKey("pick_place", "on_table", "sun_maid", None, 0, 3),
    TrialKey("pick_place", "on_table", "sun_maid", None, 1, 3),
    TrialKey("pour", "pour", "pringles", "red_plate", 0, 3),
]


def _run(tmp: Path, executor: str, workers: int, settings: StudySettings | None = None) -> pd.DataFrame:
    store = RecordStore(tmp / executor, settings={"study": "test_study"})
    settings = settings or StudySettings()
    summary = run_study(KEYS, run_trial, settings, store, executor=executor, workers=workers, progress=False)
    assert summary.n_run == len(KEYS) and summary.n_errors == 0
    return store.frame().drop(columns=TIMING)


@pytest.fixture(scope="module")
def serial(tmp_path_factory: pytest.TempPathFactory) -> pd.DataFrame:
    return _run(tmp_path_factory.mktemp("serial"), "serial", 1)


def test_serial_records_are_complete(serial: pd.DataFrame) -> None:
    assert len(serial) == len(KEYS) * 5
    assert set(serial["selection"]) == {"start", "goal", "avg", "worst", "random"}
    assert serial["error"].isna().all() or (serial["error"].fillna("") == "").all()
    assert serial["exec_success"].notna().all() and serial["plan_success"].any()
    assert serial.loc[serial["plan_success"], "exec_sim_s"].gt(0).all()


def test_execution_changes_no_planned_record(serial: pd.DataFrame, tmp_path: Path) -> None:
    planned = _run(tmp_path, "serial", 1, StudySettings(execute=None))
    assert planned[[c for c in EXEC_COLUMNS if c in planned]].isna().all().all()
    columns = [c for c in serial.columns if c not in EXEC_COLUMNS]
    pd.testing.assert_frame_equal(planned[columns], serial[columns])


def test_two_local_workers_give_the_same_records(serial: pd.DataFrame, tmp_path: Path) -> None:
    pd.testing.assert_frame_equal(_run(tmp_path, "local", 2), serial)


def test_ray_gives_the_same_records(serial: pd.DataFrame, tmp_path: Path) -> None:
    pd.testing.assert_frame_equal(_run(tmp_path, "ray", 2), serial)
