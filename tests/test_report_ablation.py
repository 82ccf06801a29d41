"""Tests of graspbench.report.ablation: a study and its protocol ablations compared on shared trials."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
from report_data import executed, study

from graspbench.cli import report_main
from graspbench.errors import ConfigError
from graspbench.report.ablation import (
    ablations_markdown,
    common_trials,
    compare_claims,
    pair_ablation,
    pair_ablations,
    pooled_success,
)
from graspbench.report.claims import claims
from graspbench.report.write import write_report


def start_best(n: int = 30) -> pd.DataFrame:
    """Pouring in which start always succeeds and goal and avg only in the first third (C6 holds)."""
    df = study(pour_start_rate=1.0, n=n)
    lose = (df["task"] == "pour") & df["selection"].isin(["goal", "avg"]) & (df["trial"] >= n // 3)
    df.loc[lose, "plan_success"] = False
    df.loc[lose, "failure_reason"] = "no_ik_tilt"
    return executed(df, {})


def alike(n: int = 30) -> pd.DataFrame:
    """The same trials with every pouring selection succeeding (C6 does not hold)."""
    return executed(study(pour_start_rate=1.0, n=n), {})


def test_common_trials_keep_the_trials_both_hold() -> None:
    a, b = alike(30), alike(30)
    b = b[b["trial"] < 10]
    ra, rb = common_trials(a, b)
    assert len(ra) == len(rb) == len(b)
    assert set(ra["trial"]) == set(range(10))
    # The receiver's None (pick-and-place) matches itself.
    assert ra["receiver"].isna().sum() == rb["receiver"].isna().sum() > 0


def test_a_claim_that_one_choice_changes_is_named() -> None:
    pair = pair_ablation("one_guess", start_best(), alike())
    assert pair.n_trials == 90 and pair.verdicts == ("planned", "executed")
    changed = {(c.key, c.verdict) for c in compare_claims(pair, claims) if c.changed}
    assert changed == {("C6", "planned"), ("C6", "executed")}
    text = "\n".join(ablations_markdown([pair], claims))
    assert "### `one_guess` (90 shared trials)" in text
    decided = "Decided by `one_guess`: C6 on planned success (SUPPORTED here, NOT SUPPORTED with `one_guess`)"
    assert decided in text
    assert "| C6 | SUPPORTED | NOT SUPPORTED (changed) | SUPPORTED | NOT SUPPORTED (changed) |" in text


def test_pooled_success_is_per_task_verdict_and_setting() -> None:
    table = pooled_success(pair_ablation("x", start_best(), alike()))
    pour = table[(table["task"] == "pour") & (table["verdict"] == "executed")].set_index("setting")
    assert pour.loc["study", "start"] == 1.0
    assert pour.loc["study", "goal"] == pytest.approx(1 / 3)
    assert pour.loc["x", "goal"] == 1.0
    assert list(table.columns[3:]) == ["start", "goal", "avg", "worst", "random"]


def test_an_ablation_that_changes_nothing_says_so() -> None:
    text = "\n".join(ablations_markdown(pair_ablations(alike(), {"same": alike(20)}), claims))
    assert "No claim's decision depends on `same` on these trials." in text
    assert "(changed)" not in text


def test_an_ablation_without_shared_trials_is_refused() -> None:
    other = alike().assign(seed=99)
    with pytest.raises(ConfigError, match="ablation 'b': its records share no trial"):
        pair_ablation("b", alike(), other)


def test_the_report_has_the_section(tmp_path: Path) -> None:
    write_report(start_best(), tmp_path, ablations={"one_guess": alike(15)})
    text = (tmp_path / "report.md").read_text()
    assert "## Protocol choices" in text and "### `one_guess` (45 shared trials)" in text
    write_report(start_best(), tmp_path / "plain")
    assert "## Protocol choices" not in (tmp_path / "plain" / "report.md").read_text()


def _records_folder(path: Path, df: pd.DataFrame) -> Path:
    path.mkdir(parents=True)
    df.to_parquet(path / "records.parquet")
    return path


def test_the_cli_reads_ablations_and_refuses_bad_ones(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = _records_folder(tmp_path / "study", start_best())
    abl = _records_folder(tmp_path / "one_guess", alike(24))
    foreign = _records_folder(tmp_path / "foreign", alike().assign(seed=99))
    for bad, message in (
        ("one_guess", "expected NAME=DIR"),
        (f"x={foreign}", "ablation 'x': its records share no trial"),
    ):
        out = tmp_path / f"out_{len(message)}"
        with pytest.raises(SystemExit) as exc:
            report_main([str(run), "--out", str(out), "--ablation", bad])
        assert exc.value.code == 2
        err = capsys.readouterr().err.strip()
        assert message in err and len(err.splitlines()) == 1
        assert not out.exists()
    out = tmp_path / "out"
    report_main([str(run), "--out", str(out), "--ablation", f"one_guess={abl}"])
    assert "Decided by `one_guess`: C6" in (out / "report.md").read_text()
