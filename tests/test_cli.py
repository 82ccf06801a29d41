"""End-to-end tests of the console scripts ``graspbench``, ``graspbench-report`` and ``graspbench-render``.

Each study run is a subprocess of a few seconds, so the runs are module-scoped fixtures shared by the
tests that read them. Everything runs in a temporary working folder. The README's commands run in a
clean clone in test_readme_commands.py.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
from cli_run import run_main

from graspbench.experiment.store import RecordStore
from graspbench.vocabulary import (
    EXEC_COLUMNS,
    EXEC_FAILURE_REASONS,
    PROVENANCE_COLUMNS,
    TIME_COLUMNS,
    is_failure_reason,
)

BIN = Path(sys.executable).parent
REPO = Path(__file__).resolve().parents[1]
TIMING_COLUMNS = [*TIME_COLUMNS, *PROVENANCE_COLUMNS]  # clocks, and the environment id (names the commit)
# The mechanics of the command (resume, workers, errors) are tested without physics, which would
# cost seconds per pour; test_smoke_study_executes_in_physics runs the default execute=physics.
SMOKE = ["+experiment=smoke", "trials=2", "execute=none"]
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
    return _run_study_args(root, tag, *SMOKE, *overrides)


def _run_study_args(root: Path, tag: str, *args: str) -> tuple[subprocess.CompletedProcess[str], Path, Path]:
    run_dir, report_dir = root / tag / "run", root / tag / "rep"
    outputs = [f"output.run_dir={run_dir}", f"output.report_dir={report_dir}"]
    return _run("graspbench", *args, *outputs, cwd=root), run_dir, report_dir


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
    assert conditions == {("pick_place", "yellow_cone", pd.NA), ("pour", "pringles", "red_bowl")}
    assert sorted(frame["trial"].unique()) == [0, 1]
    assert frame.groupby(["task", "trial"]).size().eq(5).all()
    for name in ("report.md", "tables.md"):
        assert (report_dir / name).is_file() and (report_dir / name).stat().st_size > 0
    assert (run_dir / "records.csv").is_file()


def test_without_execution_the_executed_columns_are_missing(serial_run):
    _, _, report_dir, frame, _ = serial_run
    assert frame["exec_success"].dtype == "boolean" and frame["exec_success"].isna().all()
    assert frame[list(EXEC_COLUMNS)].isna().all().all()
    tables = (report_dir / "tables.md").read_text()
    assert "executed" not in tables and "Table E1" not in tables


@pytest.fixture(scope="module")
def physics_run(root):
    """The smoke study at one trial per condition, executed in physics (the default, stated)."""
    proc, run_dir, report_dir = _run_study_args(
        root, "physics", "+experiment=smoke", "trials=1", "execute=physics", "executor=serial"
    )
    _ok(proc)
    return proc, _frame(run_dir), report_dir


def test_smoke_study_executes_in_physics(physics_run):
    proc, frame, report_dir = physics_run
    assert "2 trials run" in proc.stdout and "; executed: " in proc.stdout
    assert len(frame) == 2 * 5 and frame["exec_success"].notna().all()
    planned = frame[frame["plan_success"]]
    assert not planned.empty
    for _, r in planned.iterrows():  # every successful plan was executed and measured
        assert r["exec_failure_reason"] in ("", *EXEC_FAILURE_REASONS)
        assert bool(r["exec_success"]) == (r["exec_failure_reason"] == "")
        assert r["exec_sim_s"] > 1.0 and 0.0 < r["exec_wall_s"] < 300.0
        assert r["slip_m"] >= 0.0 and r["exec_contact_force_n"] >= 0.0 and r["exec_tracking_error_rad"] >= 0.0
        if r["exec_success"]:
            assert r["exec_failed_phase"] == ""
        if r["task"] == "pour":
            assert 0.0 <= r["poured_fraction"] <= 1.0 and 0.0 <= r["spilled_fraction"] <= 1.0
            assert r["poured_fraction"] + r["spilled_fraction"] <= 1.0 + 1e-9
        elif r["exec_success"]:
            assert r["place_error_m"] <= 0.02 and r["tilt_deg"] <= 10.0
    failed = frame[~frame["plan_success"]]
    assert not failed["exec_success"].any()
    assert (failed["exec_failure_reason"] == failed["failure_reason"]).all()
    assert all(is_failure_reason(v) for v in frame["exec_failure_reason"])
    tables = (report_dir / "tables.md").read_text()
    assert "; executed " in tables and "**Table E1.**" in tables
    report = (report_dir / "report.md").read_text()
    assert "### On planned success" in report and "### On executed success" in report


def test_a_run_folders_identity_leaves_out_perturbations_that_are_off() -> None:
    """Folders made before verdict stability existed (no execute.perturb in meta.json) still resume."""
    from hydra import compose, initialize_config_dir

    from graspbench.cli.study import _identity
    from graspbench.config import register_schema
    from graspbench.paths import configs_dir

    register_schema()
    with initialize_config_dir(config_dir=str(configs_dir()), version_base="1.3"):
        off = _identity(compose("config", overrides=["+experiment=smoke"]))
        on = _identity(compose("config", overrides=["+experiment=smoke", "execute.perturb.k=2"]))
        none = _identity(compose("config", overrides=["+experiment=smoke", "execute=none"]))
    assert "perturb" not in off["execute"] and "place_error_m" in off["execute"]
    assert (
        on["execute"]["perturb"]["k"] == 2
        and {k: v for k, v in on["execute"].items() if k != "perturb"} == (off["execute"])
    )
    assert "execute" not in none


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


# ---------------------------------------------------------------------------------------- bad input
def _assert_one_line_error(proc: subprocess.CompletedProcess[str], needle: str) -> None:
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, f"expected one line on stderr, got:\n{proc.stderr}"
    assert lines[0].startswith("graspbench: error:"), proc.stderr
    assert needle in lines[0], lines[0]


def _assert_refused(proc: subprocess.CompletedProcess[str], needle: str, cwd: Path) -> None:
    """Exit 2, one line naming ``needle``, and nothing created in the working folder."""
    assert proc.returncode == 2, f"exit {proc.returncode}\n{proc.stderr}"
    _assert_one_line_error(proc, needle)
    assert not proc.stdout.strip(), proc.stdout
    assert sorted(p.name for p in cwd.iterdir()) == [], "the refused command created files"


SWEEP = ["--multirun", "+experiment=smoke"]


_main_in_process = run_main


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["+experiment=smoke", "trials=0"], "trials must be a positive integer"),
        (
            ["studies=[{task:pick_place,variant:on_table,objects:[teapot],receivers:[]}]"],
            "master_chef_can",
        ),
        (["+experiment=smoke", "trials=abc"], "trials"),
        (["+experiment=nope"], "paper_pour"),
        # an unknown key, with and without Hydra's '+' (its own hint for a new key): one line, named
        (["+experiment=smoke", "foo=1"], "unknown key foo; top-level keys:"),
        (["+experiment=smoke", "+foo=1"], "unknown key foo; '+' adds a config group"),
        (["+experiment=smoke", "+planner.time_limt_s=0.5"], "did you mean planner.time_limit_s?"),
        (["+experiment=smoke", "planner.time_limt_s=0.5"], "keys of planner: "),
        # hydra.* overrides go to Hydra, and the rest is still checked
        (["hydra.job.chdir=false", "+experiment=smoke", "trials=0"], "trials must be a positive integer"),
        (["+experiment=smoke", "hydra.run.dir=runs/x", "planner=nope"], "Could not find 'planner/nope'"),
        # every job of a sweep is checked before the first runs
        ([*SWEEP, "planner=rrt,nope"], "sweep job #1 (+experiment=smoke planner=nope)"),
        ([*SWEEP, "trials=1,0"], "sweep job #1 (+experiment=smoke trials=0): trials must be"),
        ([*SWEEP, "+foo=1,2"], "sweep job #0 (+experiment=smoke +foo=1): unknown key foo"),
        (
            [*SWEEP, "hydra/launcher=joblib", "hydra.launcher.n_jobs=2", "seed=0,-1"],
            "sweep job #1 (+experiment=smoke hydra/launcher=joblib hydra.launcher.n_jobs=2 seed=-1)",
        ),
        ([*SWEEP, "hydra.launcher.n_jobs=2"], "n_jobs"),  # no joblib launcher chosen
        ([*SWEEP, "seed=interval(0,1)"], "the basic sweeper expands lists"),
        ([*SWEEP, "output.run_dir=runs/same", "seed=0,1"], "sweep jobs #0 and #1 would share the run folder"),
        ([*SWEEP, "output.report_dir=rep", "seed=0,1"], "sweep jobs #0 and #1 would share the report folder"),
        (["hydra.mode=MULTIRUN", "+experiment=smoke", "planner=nope,rrt"], "sweep job #0"),
        (["+experiment=smoke", "~trials"], "key trials is missing (removed with ~trials?)"),
        (["+experiment=smoke", "execute=none", "execute.tilt_deg=5"], "cannot be set with execute=none"),
        (["+experiment=smoke", "execute=fast"], "Available options in 'execute': none, physics"),
        (["+experiment=smoke", "execute.timestep=0.5"], "execute.timestep must be at most 0.01 s"),
        (["+experiment=smoke", "execute.tilt_dg=5"], "keys of execute: "),
        (["--no-such-flag"], "unrecognized arguments: --no-such-flag"),
        (["+experiment=smoke", "robot=ur5"], "Available options in 'robot': iiwa14, lwa4"),
        (["+experiment=smoke", "robot.gripper=suction"], "valid: three_finger, parallel_jaw"),
        (["+experiment=smoke", "robot.ik=ikfast"], "valid: srs, panda, numeric"),
        (
            ["+experiment=smoke", "robot.arm_joints=[joint1,joint2,joint3,joint4,joint5,joint6,wrist]"],
            "model lacks arm joint(s) wrist (arm_joints); its joints: joint1",
        ),
        (
            ["+experiment=smoke", "robot.grasp_site=tcp"],
            "grasp_site 'tcp' is not a site of its model; its sites:",
        ),
        (["+experiment=smoke", "robot.mjcf=nowhere.xml"], "mjcf file not found"),
        (["+experiment=smoke", "robot.velocity_limits=[1,1]"], "velocity_limits must be 7 positive finite"),
        (["+experiment=smoke", "robot.ik=numeric"], "does not enumerate the solutions m_a counts"),
        (["+experiment=smoke", "robot.ik=panda"], "arm model is not the Panda's chain"),
    ],
    ids=[
        "trials0",
        "unknown_object",
        "wrong_type",
        "unknown_experiment",
        "unknown_key",
        "plus_unknown_key",
        "plus_misspelt_key",
        "misspelt_key",
        "hydra_override_then_bad_value",
        "hydra_override_then_bad_group",
        "sweep_bad_second_job",
        "sweep_bad_value",
        "sweep_plus_key",
        "sweep_joblib_bad_seed",
        "sweep_bad_hydra_key",
        "sweep_not_expandable",
        "sweep_shared_folder",
        "sweep_shared_report_folder",
        "multirun_by_config",
        "deleted_key",
        "execute_none_with_a_key",
        "unknown_execute_option",
        "bad_execute_value",
        "misspelt_execute_key",
        "unknown_flag",
        "unknown_robot",
        "unknown_gripper_kind",
        "unknown_ik",
        "joint_not_in_mjcf",
        "site_not_in_mjcf",
        "missing_mjcf",
        "malformed_limits",
        "numeric_ik_for_a_study",
        "ik_not_the_arms",
    ],
)
def test_bad_input_fails_in_one_line_and_creates_nothing(tmp_path, monkeypatch, capsys, args, needle) -> None:
    _assert_refused(_main_in_process(args, tmp_path, monkeypatch, capsys), needle, tmp_path)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["+experiment=smoke", "+foo=1"], "unknown key foo"),
        ([*SWEEP, "planner=rrt,nope"], "sweep job #1 (+experiment=smoke planner=nope)"),
    ],
    ids=["plus_unknown_key", "sweep_bad_second_job"],
)
def test_bad_input_of_the_console_script(tmp_path: Path, args: list[str], needle: str) -> None:
    """The same contract through the installed ``graspbench`` script, in a process of its own."""
    _assert_refused(_run("graspbench", *args, cwd=tmp_path), needle, tmp_path)


def _blocked(tmp_path: Path) -> Path:
    """A path below a file: it cannot be created (whoever runs the test, root included)."""
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    return blocker / "sub"


def _only_blocker(cwd: Path) -> None:
    assert sorted(p.name for p in cwd.iterdir()) == ["a_file"], "the refused command created files"


def test_unwritable_run_folder_fails_in_one_line(tmp_path: Path) -> None:
    run_dir = _blocked(tmp_path)
    proc = _run("graspbench", *SMOKE, f"output.run_dir={run_dir}", cwd=tmp_path)
    assert proc.returncode == 2
    _assert_one_line_error(proc, f"run folder {run_dir} is not writable: {run_dir.parent} is not a folder")
    _only_blocker(tmp_path)


@pytest.mark.parametrize("hydra_dir", [False, True], ids=["default", "hydra_run_dir_elsewhere"])
def test_unwritable_report_folder_creates_no_run_folder(tmp_path: Path, hydra_dir: bool) -> None:
    report_dir = _blocked(tmp_path)
    extra = [f"hydra.run.dir={tmp_path / 'hydra'}"] if hydra_dir else []
    proc = _run("graspbench", *SMOKE, f"output.report_dir={report_dir}", *extra, cwd=tmp_path)
    assert proc.returncode == 2
    _assert_one_line_error(proc, f"report folder {report_dir} is not writable")
    _only_blocker(tmp_path)  # neither runs/smoke nor Hydra's folder


def test_unwritable_sweep_folder_fails_before_the_first_job(tmp_path: Path) -> None:
    sweep_dir = _blocked(tmp_path)
    proc = _run("graspbench", *SWEEP, "trials=1", f"hydra.sweep.dir={sweep_dir}", "seed=0,1", cwd=tmp_path)
    assert proc.returncode == 2
    _assert_one_line_error(proc, "sweep job #0")
    _only_blocker(tmp_path)


def test_run_folder_of_another_study_is_refused_before_anything_runs(tmp_path: Path) -> None:
    run_dir = tmp_path / "runs" / "smoke"
    RecordStore(run_dir, settings={"another": "study"}).close()
    before = sorted(p.name for p in run_dir.iterdir())
    proc = _run("graspbench", *SMOKE, cwd=tmp_path)
    assert proc.returncode == 2
    _assert_one_line_error(proc, "run folder runs/smoke holds the records of a different study")
    assert "--resume" not in proc.stderr
    assert sorted(p.name for p in run_dir.iterdir()) == before  # no Hydra folder, no report
    assert not (tmp_path / "results").exists()


@pytest.mark.parametrize("base", ["/proc/graspbench_test", "/sys/graspbench_test"], ids=["proc", "sys"])
@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["output.run_dir={p}"], "run folder {p} is not writable: cannot create anything in"),
        (["output.report_dir={p}"], "report folder {p} is not writable: cannot create anything in"),
        (["hydra.run.dir={p}"], "Hydra output folder (hydra.run.dir / hydra.sweep.dir) {p} is not writable"),
        (["--multirun", "seed=0,1", "hydra.sweep.dir={p}"], "sweep job #0 (+experiment=smoke"),
    ],
    ids=["run_dir", "report_dir", "hydra_dir", "sweep_dir"],
)
def test_a_folder_that_cannot_be_created_stops_before_any_trial(
    tmp_path, monkeypatch, capsys, base: str, args: list[str], needle: str
) -> None:
    """Permission bits say yes to root on /proc and /sys; each folder is probed by creating an entry."""
    flags = [a for a in args if a.startswith("--")]
    overrides = [a.format(p=base) for a in args if not a.startswith("--")]
    proc = _main_in_process([*flags, *SMOKE, *overrides], tmp_path, monkeypatch, capsys)
    _assert_refused(proc, needle.format(p=base), tmp_path)
    assert base in proc.stderr and "is not writable: cannot create anything in" in proc.stderr
    assert not Path(base).exists()


def _results_folder(path: Path) -> Path:
    """A folder like a committed results/<name>/: a README beside exported records and a report."""
    path.mkdir(parents=True)
    for name, text in {"README.md": "# by hand\n", "records.parquet": "PAR1", "report.md": "# r\n"}.items():
        (path / name).write_text(text)
    return path


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["output.report_dir=results/paper"], "report folder results/paper holds a README.md"),
        (["output.report_dir=results/paper/more"], "would be made inside results/paper, whose results are"),
        (["output.run_dir=results/paper"], "run folder results/paper holds results that are not a run's"),
        (["output.report_dir=."], "report folder . holds a README.md"),
    ],
    ids=["report_dir", "inside", "run_dir", "working_folder"],
)
def test_a_folder_of_other_results_is_refused_before_any_trial(
    tmp_path, monkeypatch, capsys, args: list[str], needle: str
) -> None:
    folder = _results_folder(tmp_path / "results" / "paper")
    (tmp_path / "README.md").write_text("# a project\n")
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    proc = _main_in_process([*SMOKE, *args], tmp_path, monkeypatch, capsys)
    assert proc.returncode == 2, proc.stderr
    _assert_one_line_error(proc, needle)
    if "report_dir" in args[0] or args[0].endswith("=."):
        assert "output.overwrite_report=true" in proc.stderr
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before  # nothing created
    assert (folder / "report.md").read_text() == "# r\n"


def test_the_same_study_rewrites_its_report_and_another_is_refused(
    root, serial_run, resumed, monkeypatch, capsys
) -> None:
    """A study is its settings: the smoke study's rerun rewrote its report; seed=1 may not, unless told."""
    from graspbench.cli import precheck
    from graspbench.config import register_schema

    _, run_dir, report_dir, _, _ = serial_run
    _ok(resumed[0])  # the same command again wrote its report into the same folder
    owner = json.loads((report_dir / "report.json").read_text())["owner"]
    assert owner == {"settings": json.loads((run_dir / "meta.json").read_text())["settings"]}
    before = sorted((p.name, p.stat().st_mtime_ns) for p in report_dir.iterdir())
    other = [*SMOKE, "seed=1", f"output.run_dir={root / 'seed1'}", f"output.report_dir={report_dir}"]
    proc = _main_in_process(other, root, monkeypatch, capsys)
    assert proc.returncode == 2
    _assert_one_line_error(proc, f"report folder {report_dir} holds the report of another study")
    assert "output.overwrite_report=true" in proc.stderr
    assert not (root / "seed1").exists()
    assert sorted((p.name, p.stat().st_mtime_ns) for p in report_dir.iterdir()) == before
    register_schema()
    monkeypatch.chdir(root)
    assert len(precheck([*other, "output.overwrite_report=true"])) == 1  # allowed when told


# ------------------------------------------------------------------------------------- Ray
@pytest.mark.parametrize("multirun", [False, True], ids=["run", "sweep"])
def test_a_failed_ray_connection_leaves_nothing_behind(tmp_path, monkeypatch, capsys, multirun: bool) -> None:
    """Ray is joined before any folder is made. The address has no port, which Ray refuses at once (as it
    refuses ``auto`` with no cluster running, but without depending on what else runs on the machine)."""
    sweep = ["--multirun", "seed=0,1"] if multirun else []
    kept = tmp_path / "runs" / "smoke" / "kept.txt"  # a run folder that exists: its content stays
    kept.parent.mkdir(parents=True)
    kept.write_text("mine")
    args = [*sweep, *SMOKE, "executor=ray", "executor.address=localhost"]
    proc = _main_in_process(args, tmp_path, monkeypatch, capsys)
    assert proc.returncode == 2
    _assert_one_line_error(proc, "executor=ray: cannot start or join the Ray cluster at localhost")
    assert sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*")) == [
        "runs",
        "runs/smoke",
        "runs/smoke/kept.txt",
    ]


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--help"], "== Configuration groups =="),
        (["--cfg", "job", "+experiment=smoke"], "name: smoke"),
        (["--info", "searchpath"], "file://"),
    ],
    ids=["help", "cfg", "info"],
)
def test_display_flags_still_work_and_create_nothing(tmp_path: Path, args: list[str], needle: str) -> None:
    proc = _run("graspbench", *args, cwd=tmp_path)
    _ok(proc)
    assert needle in proc.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def _compose(*overrides: str):
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from graspbench.config import register_schema
    from graspbench.paths import configs_dir

    register_schema()
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(configs_dir()), version_base="1.3"):
            return compose("config", overrides=list(overrides))
    finally:
        GlobalHydra.instance().clear()


def test_run_from_config_refuses_an_added_key_too(tmp_path: Path, capsys) -> None:
    """Called without the pre-check (as a library), a config with an added key is still refused."""
    from graspbench.cli import run_from_config

    cfg = _compose(
        *SMOKE, "+foo=1", f"output.run_dir={tmp_path / 'run'}", f"output.report_dir={tmp_path / 'rep'}"
    )
    assert run_from_config(cfg) == 2
    _assert_one_line_error(subprocess.CompletedProcess([], 2, "", capsys.readouterr().err), "unknown key foo")
    assert sorted(tmp_path.iterdir()) == []


def test_sweep_jobs_with_unfinished_trials_are_found(tmp_path: Path) -> None:
    from graspbench.cli.study import _Job, _unfinished
    from graspbench.experiment.store import KEY_COLUMNS

    key = ("pick_place", "on_table", "mug", None, 0, 0)
    rows: dict[str, list[dict[str, Any]]] = {
        "good": [{"selection": "start", "plan_success": True}],
        "bad": [{"selection": None, "plan_success": False, "failure_reason": "error", "error": "E: x"}],
    }
    for name, r in rows.items():
        store = RecordStore(tmp_path / name, settings={"study": 1})
        store.append(dict(zip(KEY_COLUMNS, key, strict=True)), r)
        store.close()
    (tmp_path / "empty").mkdir()
    jobs = [_Job(tmp_path / n, frozenset({key})) for n in ("good", "bad", "empty", "elsewhere")]
    assert _unfinished(jobs) == [tmp_path / "bad", tmp_path / "empty"]  # a folder not here is not judged


# ---------------------------------------------------------------------------- trials that raise
def test_trials_that_raise_exit_1_with_a_summary_and_are_retried(tmp_path, monkeypatch, capsys) -> None:
    """Mixed outcomes exit 1 with one summary line; after the cause is gone, a rerun retries exactly them."""
    import graspbench.experiment.trial as trial_module
    from graspbench.cli import run_from_config

    cfg = _compose(
        *SMOKE,
        "executor=serial",
        f"output.run_dir={tmp_path / 'run'}",
        f"output.report_dir={tmp_path / 'rep'}",
    )
    real = trial_module.run_trial

    def flaky(settings, key):
        if key.trial == 1:
            raise RuntimeError("flaky on trial 1")
        return real(settings, key)

    monkeypatch.setattr(trial_module, "run_trial", flaky)
    assert run_from_config(cfg.copy()) == 1
    out, err = capsys.readouterr()
    assert "4 trials run, 0 resumed, 2 errors" in out
    _assert_one_line_error(
        subprocess.CompletedProcess([], 1, out, err),
        "2 of 4 trials raised an error (first: RuntimeError: flaky on trial 1)",
    )
    assert "rerun the same command to retry them" in err
    monkeypatch.setattr(trial_module, "run_trial", real)
    assert run_from_config(cfg.copy()) == 0
    out, err = capsys.readouterr()
    assert "2 trials run (2 retried after an error), 2 resumed, 0 errors" in out and not err.strip()
    frame = _frame(tmp_path / "run")
    assert len(frame) == N_ROWS and frame["selection"].notna().all()
    assert frame["error"].fillna("").eq("").all()


def test_a_finished_run_leaves_its_folder_unlocked(tmp_path) -> None:
    """The writer lock ends with the run, not when the garbage collector gets to its store: with
    collection off, another writer can lock the folder as soon as run_from_config returns."""
    import fcntl
    import gc

    from graspbench.cli import run_from_config
    from graspbench.experiment.store import LOCK_FILE

    cfg = _compose(
        *SMOKE,
        "executor=serial",
        f"output.run_dir={tmp_path / 'run'}",
        f"output.report_dir={tmp_path / 'rep'}",
    )
    gc.disable()
    try:
        assert run_from_config(cfg.copy()) == 0
        fd = os.open(tmp_path / "run" / LOCK_FILE, os.O_RDWR)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # raises if the run still holds it
        finally:
            os.close(fd)
    finally:
        gc.enable()


def test_a_record_cut_off_mid_write_is_said_in_one_line_and_its_trial_runs_again(tmp_path, capsys) -> None:
    """A run killed in the middle of writing a record leaves a partial last line; the next run says
    so in one line, cuts it off and runs that trial again, and the records end whole."""
    import json

    from graspbench.cli import run_from_config

    cfg = _compose(
        *SMOKE,
        "executor=serial",
        f"output.run_dir={tmp_path / 'run'}",
        f"output.report_dir={tmp_path / 'rep'}",
    )
    assert run_from_config(cfg.copy()) == 0
    capsys.readouterr()
    records = tmp_path / "run" / "records.jsonl"
    lines = records.read_bytes().splitlines(keepends=True)
    cut = json.loads(lines[-1])["key"]
    records.write_bytes(b"".join(lines[:-1]) + lines[-1][:100])
    assert run_from_config(cfg.copy()) == 0
    out, err = capsys.readouterr()
    said = [ln for ln in err.splitlines() if ln.strip()]
    assert len(said) == 1 and said[0].startswith(
        f"graspbench: warning: {records} ends with an incomplete record"
    )
    assert f"#{cut['trial']}, seed {cut['seed']}" in said[0] and "its trial runs again" in said[0]
    assert f"1 trials run, {len(lines) - 1} resumed, 0 errors" in out
    again = records.read_bytes().splitlines(keepends=True)
    assert len(again) == len(lines) and all(ln.endswith(b"\n") for ln in again)
    assert json.loads(again[-1])["key"] == cut


# ------------------------------------------------------------------------ objects of object_dirs
def _user_objects(root: Path) -> Path:
    """Folders of user objects under ``root``: ``mine/`` (a can), ``twin/`` (a second pringles.yaml)
    and ``wide/`` (a tin 0.5 m across)."""
    can = (REPO / "configs" / "object" / "master_chef_can.yaml").read_text()
    pringles = (REPO / "configs" / "object" / "pringles.yaml").read_text()
    for folder, name, text in (
        ("mine", "my_can", can.replace("name: master_chef_can", "name: my_can")),
        ("twin", "pringles", pringles),
        (
            "wide",
            "wide_tin",
            "name: wide_tin\nshape: cylinder\nsize: {diameter: 0.5, height: 0.25}\nmass: 0.3\n",
        ),
    ):
        (root / folder).mkdir(parents=True, exist_ok=True)
        (root / folder / f"{name}.yaml").write_text(text)
    return root


PICK_STUDY = "studies=[{task: pick_place, variant: on_table, objects: [%s]}]"


def test_object_chooses_an_object_of_object_dirs(tmp_path: Path) -> None:
    """object=NAME takes an object of object_dirs, in --cfg and in a run, whose records hold it."""
    objs = _user_objects(tmp_path / "objs")
    work = tmp_path / "work"
    work.mkdir()
    args = [f"object_dirs=[{objs / 'mine'}]", "object=my_can", PICK_STUDY % "my_can, pringles"]
    shown = _run("graspbench", *args, "--cfg", "job", cwd=work)
    _ok(shown)
    assert "object:\n  name: my_can\n" in shown.stdout and list(work.iterdir()) == []
    proc, run_dir, _ = _run_study_args(
        work, "mine", *args, "trials=1", "execute=none", "output.progress=false"
    )
    _ok(proc)
    assert set(_frame(run_dir)["object"]) == {"my_can"}


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["object_dirs=[{objs}/twin]", "object=pringles"], "object 'pringles' is defined twice: "),
        (["object_dirs=[{objs}/twin]", PICK_STUDY % "master_chef_can"], "object 'pringles' is defined twice"),
        (["object_dirs=[{objs}/wide]", PICK_STUDY % "wide_tin"],
         "object 'wide_tin' ({objs}/wide/wide_tin.yaml) has no candidate grasp for this hand"),
        (["object_dirs=[{objs}/wide]", "object=wide_tin", PICK_STUDY % "wide_tin"], "has no candidate grasp"),
        (["object=my_can"], "Could not find 'object/my_can'"),
    ],
)  # fmt: skip
def test_bad_user_objects_are_refused_before_anything_runs(
    tmp_path: Path, args: list[str], needle: str
) -> None:
    objs = _user_objects(tmp_path / "objs")
    work = tmp_path / "work"
    work.mkdir()
    proc = _run("graspbench", *(a.replace("{objs}", str(objs)) for a in args), "trials=1", cwd=work)
    _assert_refused(proc, needle.replace("{objs}", str(objs)), work)
    if "twin" in args[0]:  # both files named
        assert str(objs / "twin" / "pringles.yaml") in proc.stderr
        assert "configs/object/pringles.yaml" in proc.stderr
