"""Tests of graspbench.report.paired: McNemar tests on trials paired by their key."""

from __future__ import annotations

import pandas as pd
import pytest
from report_data import executed, hand_records

from graspbench.errors import ConfigError
from graspbench.report.paired import paired_tests, paired_tests_report


@pytest.fixture(scope="module")
def hand() -> pd.DataFrame:
    return hand_records()


def test_mcnemar_on_constructed_pairing(hand: pd.DataFrame) -> None:
    tests = paired_tests(hand).set_index(["a", "b"])
    assert set(tests.index) == {("avg", "start"), ("goal", "start"), ("avg", "goal")}  # no worst/random
    row = tests.loc[[("avg", "start")]].iloc[0]
    assert (row["b01"], row["b10"], row["n_pairs"]) == (1, 7, 10)
    assert row["p_value"] == pytest.approx(0.0703125)
    assert (row["a_successes"], row["b_successes"]) == (9, 3)


def test_paired_tests_pair_on_trial_and_object(hand: pd.DataFrame) -> None:
    other = hand.assign(object="pringles")
    both = pd.concat([hand, other], ignore_index=True)
    per = paired_tests(both)
    assert len(per) == 6 and set(per["object"]) == {"master_chef_can", "pringles"}
    pooled = paired_tests(both, by=("task",)).set_index(["a", "b"]).loc[[("avg", "start")]].iloc[0]
    assert (pooled["n_pairs"], pooled["b01"], pooled["b10"]) == (20, 2, 14)
    everything = paired_tests(both, pairs=[("avg", "start")], by=())
    assert list(everything.columns[:2]) == ["a", "b"] and int(everything["n_pairs"].iloc[0]) == 20


def test_report_appends_the_pooled_rows(hand: pd.DataFrame) -> None:
    out = paired_tests_report(hand)
    assert len(out) == 6
    assert (out.iloc[3:][["variant", "object", "receiver"]] == "all").all().all()


def test_bad_grouping_names_the_keys(hand: pd.DataFrame) -> None:
    with pytest.raises(ConfigError, match="valid keys are: task, variant, object, receiver"):
        paired_tests(hand, by=("trial",))


def test_paired_tests_on_executed_success(hand: pd.DataFrame) -> None:
    ex = executed(hand, {"avg": {0, 1}, "goal": {0}})
    on_exec = paired_tests(ex, verdict="executed").set_index(["a", "b"])
    assert (on_exec.loc[("avg", "goal"), "a_successes"], on_exec.loc[("avg", "goal"), "b_successes"]) == (
        7,
        7,
    )
    assert paired_tests(ex).set_index(["a", "b"]).loc[("avg", "goal"), "a_successes"] == 9
    report = paired_tests_report(ex)
    assert report.columns[0] == "verdict"
    assert list(dict.fromkeys(report["verdict"])) == ["planned", "executed"]
    assert "verdict" not in paired_tests_report(hand).columns  # records without execution: as before
    with pytest.raises(ConfigError, match="no executed verdict"):
        paired_tests(hand, verdict="executed")
