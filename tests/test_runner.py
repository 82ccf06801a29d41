"""Tests of the study runner: executors agree, studies resume, failures are recorded."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
import zlib
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from graspbench.errors import ConfigError, UnknownNameError
from graspbench.experiment.runner import StudySummary, TrialKey, run_study
from graspbench.experiment.store import RecordStore

SELECTIONS = ("start", "goal", "avg", "worst", "random")
STUDY = {"study": "toy-runner"}
HERE = Path(__file__).resolve().parent
REPO = HERE.parent


@dataclass(frozen=True)
class ToySettings:
    sleep_s: float = 0.0
    fail_trials: tuple[int, ...] = ()
    crash_trials: tuple[int, ...] = ()
    require_init: bool = False
    pid_dir: str | None = None


_initialised_with: ToySettings | None = None


def toy_init(settings: ToySettings) -> None:
    global _initialised_with
    _initialised_with = settings


def toy_trial(settings: ToySettings, key: TrialKey) -> list[dict]:
    """A pure trial: rows drawn from a generator seeded by the key alone."""
    if settings.require_init and _initialised_with != settings:
        raise RuntimeError("init_fn did not run in this worker")
    if settings.pid_dir is not None:
        Path(settings.pid_dir, str(os.getpid())).touch()
    if settings.sleep_s:
        time.sleep(settings.sleep_s)
    if key.trial in settings.fail_trials:
        raise RuntimeError(f"toy failure on trial {key.trial}\nsecond line")
    if key.trial in settings.crash_trials:
        os._exit(7)
    rng = np.random.default_rng([key.seed, key.trial, zlib.crc32(key.object.encode())])
    rows = []
    for sel in SELECTIONS:
        ok = bool(rng.random() < 0.6)
        rows.append(
            {
                "selection": sel,
                "grasp_id": rng.integers(0, 30),
                "plan_success": ok,
                "failure_reason": None if ok else "no_ik_goal",
                "hand_disp_m": rng.random() if ok else float("nan"),
                "plan_time_s": rng.random(),
                "rank_time_s": rng.random() * 1e-3,
                "m_a_start": int(rng.integers(1, 100)),
                "m_a_goal": int(rng.integers(0, 100)),
                "n_grasps": 30,
                "n_feasible": 22,
                "n_checks": int(rng.integers(1000, 9000)),
                "segment_times_s": {"pick": rng.random(), "place": rng.random()},
            }
        )
    return rows


def make_keys(trials: int = 6) -> list[TrialKey]:
    objects = ("mug", "can")
    keys = [TrialKey("pick_place", "on_table", obj, None, i, 11) for obj in objects for i in range(trials)]
    keys += [TrialKey("pour", "default", "bottle", "bowl", i, 11) for i in range(trials // 2)]
    return keys


def run(folder: Path, keys, settings=ToySettings(), **kwargs) -> tuple[StudySummary, pd.DataFrame]:
    store = RecordStore(folder, STUDY)
    try:
        summary = run_study(keys, toy_trial, settings, store, progress=False, **kwargs)
        return summary, store.frame()
    finally:
        store.close()


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> pd.DataFrame:
    """The frame of an uninterrupted serial run of make_keys()."""
    summary, frame = run(tmp_path_factory.mktemp("ref"), make_keys(), executor="serial")
    assert summary.n_run == len(make_keys()) and summary.n_errors == 0
    return frame


def test_serial_and_local_give_identical_frames(tmp_path: Path, reference: pd.DataFrame) -> None:
    settings = ToySettings(require_init=True)
    s1, f1 = run(tmp_path / "w1", make_keys(), settings, executor="local", workers=1, init_fn=toy_init)
    s2, f2 = run(tmp_path / "w2", make_keys()[::-1], settings, executor="local", workers=2, init_fn=toy_init)
    assert s1.n_errors == s2.n_errors == 0
    assert s2 == replace(s2, n_total=15, n_skipped=0, n_run=15)
    assert len(reference) == 15 * 5
    pd.testing.assert_frame_equal(f1, reference)
    pd.testing.assert_frame_equal(f2, reference)


def test_resume_runs_only_what_is_missing(tmp_path: Path, reference: pd.DataFrame, capsys) -> None:
    keys = make_keys()
    first, _ = run(tmp_path, keys[:5], executor="serial")
    assert (first.n_skipped, first.n_run) == (0, 5)
    store = RecordStore(tmp_path, STUDY)
    second = run_study(keys, toy_trial, ToySettings(), store, executor="local", workers=2, progress=True)
    assert (second.n_total, second.n_skipped, second.n_run, second.n_errors) == (15, 5, 10, 0)
    assert "trials" in capsys.readouterr().err  # the progress bar went to stderr
    pd.testing.assert_frame_equal(store.frame(), reference)
    third = run_study(keys, toy_trial, ToySettings(), store, executor="local", progress=False)
    assert (third.n_skipped, third.n_run) == (15, 0)
    assert len((tmp_path / "records.jsonl").read_text().splitlines()) == 15


@pytest.mark.parametrize("executor", ["serial", "local"])
def test_raising_trial_is_recorded_and_study_goes_on(tmp_path: Path, reference, executor: str) -> None:
    summary, frame = run(tmp_path, make_keys(), ToySettings(fail_trials=(3,)), executor=executor, workers=2)
    assert (summary.n_run, summary.n_errors) == (15, 2)  # trial 3 of mug, can (bottle has trials 0-2)
    err = frame[frame["error"].notna()]
    assert list(err["object"]) == ["can", "mug"] and (err["trial"] == 3).all()
    assert (err["error"] == "RuntimeError: toy failure on trial 3").all()
    assert (err["failure_reason"] == "error").all() and not err["plan_success"].any()
    assert err["selection"].isna().all()
    pd.testing.assert_frame_equal(
        frame[frame["error"].isna()].reset_index(drop=True),
        reference[reference["trial"] != 3].reset_index(drop=True),
        check_index_type=False,
    )


def test_error_records_are_retried_by_the_next_run(tmp_path: Path, reference: pd.DataFrame) -> None:
    keys = make_keys()
    first, _ = run(tmp_path, keys, ToySettings(fail_trials=(3,)), executor="serial")
    assert (first.n_run, first.n_errors, first.n_retried) == (15, 2, 0)
    second, frame = run(tmp_path, keys, executor="serial")  # the cause is fixed: the two are run again
    assert (second.n_skipped, second.n_run, second.n_errors, second.n_retried) == (13, 2, 0, 2)
    pd.testing.assert_frame_equal(frame, reference)  # the latest record of each trial counts
    assert len((tmp_path / "records.jsonl").read_text().splitlines()) == 17  # append-only: 15 + 2 retries
    third, _ = run(tmp_path, keys, executor="serial")
    assert (third.n_skipped, third.n_run) == (15, 0)


def test_dead_worker_is_recorded_and_study_goes_on(tmp_path: Path, reference: pd.DataFrame) -> None:
    keys = make_keys()
    summary, frame = run(tmp_path, keys, ToySettings(crash_trials=(4,)), executor="local", workers=2)
    assert (summary.n_run, summary.n_errors) == (15, 2)
    err = frame[frame["error"].notna()]
    assert list(err["object"]) == ["can", "mug"] and (err["trial"] == 4).all()
    assert err["error"].str.startswith("WorkerCrash").all()
    pd.testing.assert_frame_equal(
        frame[frame["error"].isna()].reset_index(drop=True),
        reference[reference["trial"] != 4].reset_index(drop=True),
    )


@dataclass(frozen=True)
class OtherKey:
    """A key class of another module with the same fields (duck-typed keys are accepted)."""

    task: str
    variant: str
    object: str
    receiver: str | None
    trial: int
    seed: int


def test_keys_of_a_structurally_equal_class(tmp_path: Path, reference: pd.DataFrame) -> None:
    keys = [OtherKey(**k.as_dict()) for k in make_keys()]
    summary, frame = run(tmp_path, keys, executor="local", workers=2)
    assert (summary.n_run, summary.n_errors) == (15, 0)
    pd.testing.assert_frame_equal(frame, reference)


def bad_rows_trial(settings: ToySettings, key: TrialKey) -> list[dict]:
    """Trial 0 returns nothing, trial 1 a value no record can hold; the rest are fine."""
    if key.trial == 0:
        return []
    if key.trial == 1:
        return [{"selection": "start", "grasp_id": object()}]
    return toy_trial(settings, key)


def test_rows_the_store_cannot_hold_are_recorded_as_errors(tmp_path: Path) -> None:
    store = RecordStore(tmp_path, STUDY)
    summary = run_study(make_keys(3), bad_rows_trial, ToySettings(), store, executor="serial", progress=False)
    assert (summary.n_run, summary.n_errors) == (7, 5)  # trials 0 and 1 of mug, can; trial 0 of bottle
    errors = store.frame().set_index(["object", "trial"])["error"].dropna()
    assert errors[("mug", 0)].startswith("TypeError: trial function must return a non-empty list")
    assert errors[("mug", 1)].startswith("TypeError: cannot store a value of type object")


CHILD = """
import signal
import sys
sys.path.insert(0, {here!r})
from pathlib import Path
from test_runner import STUDY, ToySettings, make_keys, toy_trial
from graspbench.experiment.runner import run_study
from graspbench.experiment.store import RecordStore

if __name__ == "__main__":
    # A terminal's Ctrl-C: Python's own handler, also when this test runs under a parent that ignores
    # SIGINT (a job started in the background of a non-interactive shell inherits the ignore).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    store = RecordStore(Path({folder!r}), STUDY)
    settings = ToySettings(sleep_s=0.25, pid_dir={pids!r})
    keys = make_keys({trials})
    run_study(keys, toy_trial, settings, store, executor="local", workers=2, progress=False)
"""


def _start_child(tmp_path: Path, trials: int = 6) -> tuple[subprocess.Popen, Path, Path]:
    """Starts a study of make_keys(trials) in a subprocess; returns once 4 trials are recorded."""
    folder, pids = tmp_path / "run", tmp_path / "pids"
    pids.mkdir()
    script = tmp_path / "child.py"
    code = CHILD.format(here=str(HERE), folder=str(folder), pids=str(pids), trials=trials)
    script.write_text(textwrap.dedent(code))
    proc = subprocess.Popen([sys.executable, str(script)], cwd=REPO, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 20.0
    records = folder / "records.jsonl"
    while not (records.exists() and len(records.read_bytes().splitlines()) >= 4):
        assert proc.poll() is None, proc.stderr.read().decode() if proc.stderr else ""
        assert time.monotonic() < deadline, "the study did not start"
        time.sleep(0.05)
    return proc, folder, pids


def _alive(pid: int) -> bool:
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except FileNotFoundError:
        return False
    return "\nState:\tZ" not in status  # a zombie has already exited


def _wait_dead(pids: list[int], timeout_s: float = 5.0) -> list[int]:
    deadline = time.monotonic() + timeout_s
    while (alive := [p for p in pids if _alive(p)]) and time.monotonic() < deadline:
        time.sleep(0.05)
    return alive


def test_killed_study_resumes_to_the_uninterrupted_records(tmp_path: Path, reference: pd.DataFrame) -> None:
    proc, folder, pid_dir = _start_child(tmp_path)
    os.kill(proc.pid, signal.SIGKILL)  # a hard kill of the runner, workers left to notice
    proc.wait(timeout=10)
    workers = [int(p.name) for p in pid_dir.iterdir()]
    assert workers and _wait_dead(workers) == []  # no orphaned worker keeps running
    store = RecordStore(folder, STUDY)
    done_before = len(store)
    assert 4 <= done_before < 15
    summary = run_study(make_keys(), toy_trial, ToySettings(), store, executor="serial", progress=False)
    assert summary.n_skipped == done_before and summary.n_run == 15 - done_before
    pd.testing.assert_frame_equal(store.frame(), reference)
    assert len((folder / "records.jsonl").read_bytes().splitlines()) == 15


def test_ctrl_c_stops_the_study_cleanly(tmp_path: Path) -> None:
    proc, folder, pid_dir = _start_child(tmp_path, trials=40)  # 100 trials: 12 s of work left
    os.kill(proc.pid, signal.SIGINT)
    try:
        proc.wait(timeout=60)  # generous on a loaded machine: whether it finished is judged below
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("the study did not stop within 60 s of Ctrl-C: " + proc.communicate()[1].decode()[-2000:])
    assert proc.returncode != 0  # interrupted, not finished
    assert _wait_dead([int(p.name) for p in pid_dir.iterdir()]) == []
    store = RecordStore(folder, STUDY)
    assert 4 <= len(store) < 50 and not store.frame()["error"].notna().any()
    assert len((folder / "records.jsonl").read_bytes().splitlines()) == len(store)


def test_ray_gives_the_same_frame_as_local(tmp_path: Path, reference: pd.DataFrame) -> None:
    settings = ToySettings(require_init=True, fail_trials=(5,))
    s_ray, f_ray = run(tmp_path / "ray", make_keys(), settings, executor="ray", workers=2, init_fn=toy_init)
    s_loc, f_loc = run(tmp_path / "loc", make_keys(), settings, executor="local", workers=2, init_fn=toy_init)
    assert (s_ray.n_run, s_ray.n_errors) == (s_loc.n_run, s_loc.n_errors) == (15, 2)
    pd.testing.assert_frame_equal(f_ray, f_loc)
    ok = f_ray[f_ray["error"].isna()].reset_index(drop=True)
    pd.testing.assert_frame_equal(ok, reference[reference["trial"] != 5].reset_index(drop=True))


def test_bad_arguments_fail_before_anything_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    store = RecordStore(tmp_path, STUDY)
    keys = make_keys(2)
    with pytest.raises(UnknownNameError, match="valid executors are: local, ray, serial"):
        run_study(keys, toy_trial, ToySettings(), store, executor="threads")
    with pytest.raises(ConfigError, match="workers"):
        run_study(keys, toy_trial, ToySettings(), store, workers=-1)
    with pytest.raises(ConfigError, match="appears twice"):
        run_study([*keys, keys[0]], toy_trial, ToySettings(), store, executor="serial")
    with pytest.raises(ConfigError, match="picklable"):
        run_study(keys, lambda s, k: toy_trial(s, k), ToySettings(), store, executor="local", progress=False)
    monkeypatch.setitem(sys.modules, "ray", None)  # as if ray were not installed
    with pytest.raises(ConfigError, match=r"pip install graspbench\[ray\]"):
        run_study(keys, toy_trial, ToySettings(), store, executor="ray", progress=False)
    assert len(store) == 0


def threads_trial(settings: ToySettings, key: TrialKey) -> list[dict]:
    """A toy trial that records the batch threads a new collision checker of this worker gets."""
    from graspbench.world import collision

    rows = toy_trial(settings, key)
    for row in rows:
        row["n_checks"] = collision.BATCH_THREADS
    return rows


@pytest.mark.parametrize("fills", [True, False])
def test_workers_that_fill_the_cores_batch_on_one_thread(tmp_path: Path, fills: bool) -> None:
    cores = os.cpu_count() or 1
    if not fills and cores < 2:
        pytest.fail("this machine has one core: a pool that leaves a core free cannot be tested")
    store = RecordStore(tmp_path, STUDY)
    try:
        run_study(
            make_keys(2), threads_trial, ToySettings(), store, workers=cores if fills else 1, progress=False
        )
        threads = set(store.frame()["n_checks"].tolist())
    finally:
        store.close()
    assert threads == ({1} if fills else {0})
