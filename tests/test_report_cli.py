"""The input contract of ``graspbench-report``: it reads JSONL or Parquet records from a folder it never
writes to; bad input stops with one line ``graspbench-report: error: ...``, exit status 2, and no output
folder created."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
from report_data import study

from graspbench import provenance
from graspbench.cli import report_main
from graspbench.experiment.store import RecordStore, read_records

REPO = Path(__file__).resolve().parents[1]
COMMITTED = REPO / "results" / "paper"
TABLE_FILES = ("tables.md", "tables.tex", "tables_long.csv", "summary.csv", "paired_tests.csv")


def _listing(folder: Path) -> list[tuple[str, int, int]]:
    return sorted(
        (str(p.relative_to(folder)), p.stat().st_size, p.stat().st_mtime_ns) for p in folder.rglob("*")
    )


def _fails(argv: list[str], needle: str, capsys: pytest.CaptureFixture[str]) -> str:
    with pytest.raises(SystemExit) as exit_:
        report_main(argv)
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("graspbench-report: error: "), err
    assert needle in lines[0], lines[0]
    return lines[0]


def _run_folder(path: Path, frame: pd.DataFrame, settings: dict | None = None) -> Path:
    """A run folder as a study leaves it: meta.json, records.jsonl (one line per trial), .lock."""
    store = RecordStore(path, settings=settings or {"name": "test"})
    keys = ["task", "variant", "object", "receiver", "trial", "seed"]
    for key, rows in frame.groupby(keys, sort=False, dropna=False):
        k = dict(zip(keys, key, strict=True))
        k["receiver"] = None if pd.isna(k["receiver"]) else k["receiver"]
        store.append(
            k, [{str(c): v for c, v in r.items()} for r in rows.drop(columns=keys).to_dict("records")]
        )
    store.close()
    return path


@pytest.fixture(scope="module")
def frame() -> pd.DataFrame:
    return study(pour_start_rate=0.9, n=12)


@pytest.fixture
def run_dir(tmp_path: Path, frame: pd.DataFrame) -> Path:
    return _run_folder(tmp_path / "run", frame)


# ----------------------------------------------------------------------------------------- what works
def test_committed_results_rebuild_to_the_committed_tables(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    before = _listing(COMMITTED)
    out = tmp_path / "rebuilt"
    report_main([str(COMMITTED), "--out", str(out)])
    printed = capsys.readouterr()
    assert "18746 records" in printed.out and printed.err == ""  # one environment: no warning
    manifest = json.loads((COMMITTED / "manifest.json").read_text())
    assert f"- **{manifest['manifest_id']}** (18746 records): graspbench " in (out / "report.md").read_text()
    for name in TABLE_FILES:
        assert (out / name).read_bytes() == (COMMITTED / name).read_bytes(), name
    assert _listing(COMMITTED) == before  # nothing written, no lock taken


def test_jsonl_folder_is_only_read(run_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (run_dir / ".lock").unlink()
    before = _listing(run_dir)
    report_main([str(run_dir), "--out", str(tmp_path / "out")])
    assert _listing(run_dir) == before
    assert (tmp_path / "out" / "report.md").is_file()
    assert "graspbench-report: " in capsys.readouterr().out


def test_jsonl_and_parquet_give_the_same_report(run_dir: Path, tmp_path: Path) -> None:
    exported = tmp_path / "exported"
    RecordStore(run_dir, settings=None, read_only=True).export(exported)
    (exported / "records.csv").unlink()
    pd.testing.assert_frame_equal(read_records(exported), read_records(run_dir))
    report_main([str(run_dir), "--out", str(tmp_path / "a")])
    report_main([str(exported), "--out", str(tmp_path / "b")])
    for name in TABLE_FILES:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


def test_default_output_is_the_report_folder_of_the_run(run_dir: Path) -> None:
    report_main([str(run_dir)])
    assert (run_dir / "report" / "tables.md").is_file()


# ----------------------------------------------------------------------------------------- bad input
def test_usage_error_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    _fails([], "required: run_dir", capsys)


def test_missing_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _fails([str(tmp_path / "nope"), "--out", str(tmp_path / "out")], "does not exist", capsys)
    assert not (tmp_path / "out").exists()


def test_folder_without_records(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "run").mkdir()
    _fails(
        [str(tmp_path / "run"), "--out", str(tmp_path / "out")],
        "expected records.jsonl or records.parquet",
        capsys,
    )
    assert not (tmp_path / "out").exists() and list((tmp_path / "run").iterdir()) == []


@pytest.mark.parametrize(
    "content", [b"", b"\n", b'{"key": {"task": "pick'], ids=["empty", "blank", "half_line"]
)
def test_empty_jsonl(tmp_path: Path, content: bytes, capsys: pytest.CaptureFixture[str]) -> None:
    run = tmp_path / "run"
    run.mkdir()
    (run / "records.jsonl").write_bytes(content)
    _fails([str(run)], "holds no records", capsys)
    assert sorted(p.name for p in run.iterdir()) == ["records.jsonl"]  # no report/ folder, no lock


def test_empty_parquet(tmp_path: Path, frame: pd.DataFrame, capsys: pytest.CaptureFixture[str]) -> None:
    run = tmp_path / "run"
    run.mkdir()
    frame.iloc[:0].to_parquet(run / "records.parquet")
    _fails([str(run), "--out", str(tmp_path / "out")], "holds no records", capsys)
    assert not (tmp_path / "out").exists()


def test_corrupt_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = tmp_path / "run"
    run.mkdir()
    (run / "records.parquet").write_bytes(b"not parquet at all")
    _fails([str(run), "--out", str(tmp_path / "out")], "cannot read", capsys)
    (run / "records.jsonl").write_text("{not json}\n")
    _fails([str(run), "--out", str(tmp_path / "out")], "line 1 is corrupt", capsys)
    assert not (tmp_path / "out").exists()


def test_records_without_a_required_column(
    tmp_path: Path, frame: pd.DataFrame, capsys: pytest.CaptureFixture[str]
) -> None:
    run = tmp_path / "run"
    run.mkdir()
    frame.drop(columns=["plan_success"]).to_parquet(run / "records.parquet")
    _fails([str(run), "--out", str(tmp_path / "out")], "lack columns ['plan_success']", capsys)
    assert not (tmp_path / "out").exists()


def test_unwritable_output(run_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    _fails([str(run_dir), "--out", str(blocker / "out")], "report folder", capsys)
    assert blocker.read_text() == "not a folder"


def test_unwritable_default_output_names_the_way_out(
    run_dir: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (run_dir / "report").write_text("a file where the default report folder would go")
    line = _fails([str(run_dir)], "not writable", capsys)
    assert "pass --out DIR" in line


def test_an_incomplete_last_record_is_one_warning_and_the_whole_trials_are_reported(
    run_dir: Path, tmp_path: Path, frame: pd.DataFrame, capsys: pytest.CaptureFixture[str]
) -> None:
    """A run killed in the middle of a write leaves a partial last line: the report reads the trials
    before it, says in one line that the last one is cut off and which trial it was, and counts trials."""
    records = run_dir / "records.jsonl"
    lines = records.read_bytes().splitlines(keepends=True)
    n_trials = len(lines)
    cut = json.loads(lines[-1])["key"]
    records.write_bytes(b"".join(lines[:-1]) + lines[-1][: len(lines[-1]) // 2])
    report_main([str(run_dir), "--out", str(tmp_path / "out")])
    out, err = capsys.readouterr()
    warning = err.strip().splitlines()
    assert len(warning) == 1, err
    assert warning[0].startswith(f"graspbench-report: warning: {records} ends with an incomplete record of ")
    assert f"#{cut['trial']}, seed {cut['seed']}" in warning[0]
    assert f"only the {n_trials - 1} whole trials before it" in warning[0]
    n_rows = len(frame) - len(json.loads(lines[-1])["rows"])
    assert f"{n_rows} records of {n_trials - 1} trials -> " in out
    assert (tmp_path / "out" / "report.md").is_file()
    assert records.read_bytes().endswith(lines[-1][: len(lines[-1]) // 2])  # the folder is only read


@pytest.mark.parametrize(
    "out", ["/proc/graspbench_test/out", "/sys/graspbench_test/out"], ids=["proc", "sys"]
)
def test_an_output_folder_that_cannot_be_created_is_refused(
    run_dir: Path, out: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """Permission bits say yes to root on /proc and /sys; the probe tries to create an entry there."""
    _fails(
        [str(run_dir), "--out", out], f"report folder {out} is not writable: cannot create anything", capsys
    )
    _fails([str(run_dir), "--ompl-log", out], f"OMPL log folder {out} is not writable", capsys)
    assert not Path(out).exists() and not (run_dir / "report").exists()


# ----------------------------------------------------------------------------------------- provenance
def test_one_environment_is_printed_and_raises_no_warning(
    run_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    here = provenance.current_manifest()
    report_main([str(run_dir), "--out", str(tmp_path / "out")])
    assert capsys.readouterr().err == ""
    report = (tmp_path / "out" / "report.md").read_text()
    assert f"- **{here['manifest_id']}** (" in report and "numeric versions: mujoco " in report
    assert provenance.read_manifests(tmp_path / "out") == {here["manifest_id"]: here}


def test_records_from_two_environments_warn_in_one_line(
    tmp_path: Path, frame: pd.DataFrame, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    here = provenance.current_manifest()
    early, late = frame[frame["trial"] < 6], frame[frame["trial"] >= 6]
    run = _run_folder(tmp_path / "run", early)
    other = provenance.collect_manifest({**provenance.installed_versions(), "mujoco": "0.0.1"})
    monkeypatch.setattr(provenance, "current_manifest", lambda: other)  # resumed in another environment
    _run_folder(run, late)
    monkeypatch.undo()
    capsys.readouterr()
    report_main([str(run), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    ids = sorted([here["manifest_id"], other["manifest_id"]])
    assert len(err) == 1, err
    assert err[0].startswith(
        f"graspbench-report: warning: records come from 2 environments (ids {ids[0]}, {ids[1]}; "
    )
    manifests = {here["manifest_id"]: here, other["manifest_id"]: other}
    counts = {here["manifest_id"]: len(early), other["manifest_id"]: len(late)}
    assert f"; {counts[ids[0]]}, {counts[ids[1]]} records): " in err[0]
    versions = " / ".join(manifests[i]["packages"]["mujoco"] for i in ids)
    assert f"they differ in mujoco {versions}" in err[0]
    report = (tmp_path / "out" / "report.md").read_text()
    for i in ids:
        assert f"- **{i}** ({counts[i]} records): graspbench " in report
    assert "**Warning**: records come from 2 environments" in report
    assert set(provenance.read_manifests(tmp_path / "out")) == set(ids)


def test_committed_records_report_their_environment_as_not_recorded(
    tmp_path: Path, frame: pd.DataFrame, capsys: pytest.CaptureFixture[str]
) -> None:
    committed = tmp_path / "committed"  # a results folder as committed before manifests existed
    committed.mkdir()
    frame.to_parquet(committed / "records.parquet")
    report_main([str(committed), "--out", str(tmp_path / "out")])
    assert capsys.readouterr().err == ""
    report = (tmp_path / "out" / "report.md").read_text()
    assert f"- **environment not recorded** ({len(frame)} records carry no `manifest_id`)" in report
    assert not (tmp_path / "out" / "manifest.json").exists()


# ------------------------------------------------------------------------ folders of other results
def _curated(path: Path, frame: pd.DataFrame) -> Path:
    """A folder like the committed results/paper/: exported records beside a README."""
    path.mkdir(parents=True)
    frame.to_parquet(path / "records.parquet")
    (path / "README.md").write_text("# described by hand\n")
    return path


def test_the_default_report_of_a_results_folder_is_refused(
    tmp_path: Path, frame: pd.DataFrame, capsys: pytest.CaptureFixture[str]
) -> None:
    """``graspbench-report results/paper`` would add results/paper/report/ to committed results."""
    folder = _curated(tmp_path / "paper", frame)
    before = _listing(folder)
    line = _fails([str(folder)], f"report folder {folder / 'report'} would be made inside {folder}", capsys)
    assert "write the report there anyway with --overwrite" in line and "--out DIR" in line
    _fails([str(folder), "--out", str(folder)], f"report folder {folder} holds a README.md", capsys)
    assert _listing(folder) == before


def test_a_results_folder_is_rewritten_with_overwrite(tmp_path: Path, frame: pd.DataFrame) -> None:
    folder = _curated(tmp_path / "paper", frame)
    report_main([str(folder), "--out", str(folder), "--overwrite"])
    assert (folder / "tables.md").is_file() and (folder / "report.json").is_file()
    assert (folder / "README.md").read_text() == "# described by hand\n"


def test_a_report_folder_takes_its_study_again_and_no_other(
    run_dir: Path, tmp_path: Path, frame: pd.DataFrame, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    report_main([str(run_dir), "--out", str(out)])
    report_main([str(run_dir), "--out", str(out)])  # the same study again: its own report folder
    assert capsys.readouterr().out.count(f"-> {out}") == 2
    other = _run_folder(tmp_path / "other", frame, settings={"name": "another study"})
    before = _listing(out)
    _fails([str(other), "--out", str(out)], f"report folder {out} holds the report of another study", capsys)
    _fails([str(other), "--out", str(run_dir)], "holds the records of another study", capsys)
    assert _listing(out) == before


def test_a_rebuilt_report_states_the_wall_time_given_and_its_manifests_machine(
    run_dir: Path, tmp_path: Path
) -> None:
    """``--wall-time-s``: a report rebuilt from records (a run resumed in segments) gets the Run section's
    wall time and the machine of the records' one manifest, which ``scripts/study_cost.py`` reads."""
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
    from study_cost import recorded_run

    here = provenance.current_manifest()
    report_main([str(run_dir), "--out", str(tmp_path / "out"), "--wall-time-s", "12382"])
    report = (tmp_path / "out" / "report.md").read_text()
    assert "- **wall_time_s**: 12382.0" in report
    assert recorded_run(tmp_path / "out") == (12382.0, here["cpu"]["cores"], here["cpu"]["cores"])


@pytest.mark.parametrize(("value", "needle"), [("0", "positive number"), ("nan", "positive number")])
def test_a_bad_wall_time_is_refused_before_any_output(
    run_dir: Path, tmp_path: Path, value: str, needle: str, capsys: pytest.CaptureFixture[str]
) -> None:
    _fails([str(run_dir), "--out", str(tmp_path / "out"), "--wall-time-s", value], needle, capsys)
    assert not (tmp_path / "out").exists()
