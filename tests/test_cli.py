"""End-to-end tests of the console scripts ``graspbench``, ``graspbench-report`` and ``graspbench-render``.

Each study run is a subprocess of a few seconds, so the runs are module-scoped fixtures shared by the
tests that read them. Everything runs in a temporary working folder.
"""

from __future__ import annotations

import os
import struct
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from graspbench.experiment.store import RecordStore

BIN = Path(sys.executable).parent
TIMING_COLUMNS = ["plan_time_s", "rank_time_s", "segment_times_s"]
SMOKE = ["+experiment=smoke", "trials=2"]
# OMPL's path simplifier stops on a wall-clock budget, so its output depends on machine load; without it
# a trial is a pure function of its key and the records must not depend on the executor.
UNTIMED = ["planner.simplify=false"]
N_ROWS = 2 * 2 * 5  # trials x conditions (one pick-and-place, one pour) x selections


def _script(name: str) -> list[str]:
    exe = BIN / name
    if exe.is_file():
        return [str(exe)]
    module = {"graspbench": "main", "graspbench-report": "report_main", "graspbench-render": "render_main"}
    return [sys.executable, "-c", f"import graspbench.cli as c; c.{module[name]}()"]


def _run(name: str, *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    env["MUJOCO_GL"] = "egl"
    return subprocess.run(
        [*_script(name), *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=300, check=False
    )


def _study(root: Path, tag: str, *overrides: str) -> tuple[subprocess.CompletedProcess[str], Path, Path]:
    run_dir, report_dir = root / tag / "run", root / tag / "rep"
    outputs = [f"output.run_dir={run_dir}", f"output.report_dir={report_dir}"]
    return _run("graspbench", *SMOKE, *overrides, *outputs, cwd=root), run_dir, report_dir


def _frame(run_dir: Path) -> pd.DataFrame:
    return RecordStore(run_dir, settings=None, read_only=True).frame()


def _ok(proc: subprocess.CompletedProcess[str]) -> None:
    assert proc.returncode == 0, f"exit {proc.returncode}\nstdout:\n{proc.stdout}\nstderr:\n{proc.stderr}"


@pytest.fixture(scope="module")
def root(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("cli")


@pytest.fixture(scope="module")
def serial_run(root):
    """The smoke study run serially, then its records as they were right after the run."""
    proc, run_dir, report_dir = _study(root, "serial", *UNTIMED, "executor=serial")
    _ok(proc)
    return proc, run_dir, report_dir, _frame(run_dir), (run_dir / "records.jsonl").read_bytes()


@pytest.fixture(scope="module")
def resumed(root, serial_run):
    """The same command again, in the same run folder."""
    proc, run_dir, _ = _study(root, "serial", *UNTIMED, "executor=serial")
    return proc, run_dir


@pytest.fixture(scope="module")
def parallel_run(root):
    proc, run_dir, _ = _study(root, "local2", *UNTIMED, "executor=local", "executor.workers=2")
    _ok(proc)
    return proc, run_dir


# ----------------------------------------------------------------------------------------- a study
def test_smoke_study_runs_end_to_end(serial_run):
    proc, run_dir, report_dir, frame, _ = serial_run
    assert "4 trials run" in proc.stdout
    assert (run_dir / "records.jsonl").is_file()
    assert len(frame) == N_ROWS
    assert frame["error"].fillna("").eq("").all() and frame["selection"].notna().all()  # no error row
    assert set(frame["selection"]) == {"start", "goal", "avg", "worst", "random"}
    conditions = set(frame[["task", "object", "receiver"]].astype(object).itertuples(index=False, name=None))
    assert conditions == {("pick_place", "master_chef_can", pd.NA), ("pour", "pringles", "red_bowl")}
    assert sorted(frame["trial"].unique()) == [0, 1]
    assert frame.groupby(["task", "trial"]).size().eq(5).all()
    for name in ("report.md", "tables.md"):
        assert (report_dir / name).is_file() and (report_dir / name).stat().st_size > 0
    assert (run_dir / "records.csv").is_file()


def test_rerun_resumes_without_running_trials(serial_run, resumed):
    _, run_dir, _, frame_before, bytes_before = serial_run
    proc, _ = resumed
    _ok(proc)
    assert "0 trials run" in proc.stdout and "4 resumed" in proc.stdout
    assert (run_dir / "records.jsonl").read_bytes() == bytes_before
    pd.testing.assert_frame_equal(_frame(run_dir), frame_before)


def test_worker_count_does_not_change_the_records(serial_run, parallel_run):
    _, _, _, serial, _ = serial_run
    _, run_dir = parallel_run
    parallel = _frame(run_dir)
    assert len(parallel) == N_ROWS
    pd.testing.assert_frame_equal(parallel.drop(columns=TIMING_COLUMNS), serial.drop(columns=TIMING_COLUMNS))


def test_report_rebuilds_tables_from_records(root, serial_run):
    _, run_dir, report_dir, _, records = serial_run
    out = root / "rebuilt"
    proc = _run("graspbench-report", str(run_dir), "--out", str(out), cwd=root)
    _ok(proc)
    assert f"{N_ROWS} records" in proc.stdout
    assert (run_dir / "records.jsonl").read_bytes() == records  # no trial ran
    for name in ("tables.md", "summary.csv"):
        assert (out / name).read_text() == (report_dir / name).read_text()
    assert (out / "report.md").is_file()


def test_report_without_records_fails_in_one_line(root):
    empty = root / "empty_run"
    empty.mkdir()
    proc = _run("graspbench-report", str(empty), "--out", str(root / "empty_rep"), cwd=root)
    assert proc.returncode != 0
    _assert_one_line_error(proc, "no records")


def test_render_writes_a_png(root):
    out = root / "scene.png"
    proc = _run("graspbench-render", "--out", str(out), cwd=root)
    _ok(proc)
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])  # the IHDR chunk comes first
    assert width >= 64 and height >= 64


# ---------------------------------------------------------------------------------------- bad input
def _assert_one_line_error(proc: subprocess.CompletedProcess[str], needle: str) -> None:
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert lines, f"nothing on stderr; stdout:\n{proc.stdout}"
    assert "Traceback" not in proc.stderr, proc.stderr
    assert lines[-1].startswith("graspbench: error:"), proc.stderr
    assert needle in lines[-1], lines[-1]


@pytest.mark.parametrize(
    ("overrides", "needle"),
    [
        (["trials=0"], "trials"),
        (["studies=[{task:pick_place,variant:on_table,objects:[teapot],receivers:[]}]"], "master_chef_can"),
        (["foo=1"], "foo"),
        (["trials=abc"], "trials"),
        (["+experiment=nope"], "paper_pour"),
    ],
    ids=["trials0", "unknown_object", "unknown_key", "wrong_type", "unknown_experiment"],
)
def test_bad_input_fails_in_one_line_and_records_nothing(tmp_path, overrides, needle):
    run_dir = tmp_path / "run"
    args = ["+experiment=smoke", *overrides] if "+experiment=nope" not in overrides else overrides
    outputs = [f"output.run_dir={run_dir}", f"output.report_dir={tmp_path / 'rep'}"]
    proc = _run("graspbench", *args, *outputs, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    _assert_one_line_error(proc, needle)
    assert not list(tmp_path.rglob("records.jsonl"))


def test_unwritable_run_folder_fails_in_one_line(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    run_dir = blocker / "run"
    outputs = [f"output.run_dir={run_dir}", f"output.report_dir={tmp_path / 'rep'}"]
    proc = _run("graspbench", *SMOKE, *outputs, cwd=tmp_path)  # Hydra's own folder defaults to the run folder
    assert proc.returncode != 0
    _assert_one_line_error(proc, str(run_dir))
    assert not list(tmp_path.rglob("records.jsonl"))


def test_unwritable_report_folder_fails_before_any_trial(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    run_dir, report_dir = tmp_path / "run", blocker / "rep"
    proc = _run(
        "graspbench",
        *SMOKE,
        f"output.run_dir={run_dir}",
        f"output.report_dir={report_dir}",
        f"hydra.run.dir={tmp_path / 'hydra'}",
        cwd=tmp_path,
    )
    assert proc.returncode != 0
    _assert_one_line_error(proc, "report folder")
    assert not (run_dir / "records.jsonl").exists()
