"""Tests of graspbench.report.records and .names: normalized records and the summary per condition."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from report_data import hand_records, row

from graspbench.errors import ConfigError
from graspbench.report.names import display_name, group_sort_key, ordered
from graspbench.report.records import Records, prepare_records, summary


@pytest.fixture(scope="module")
def hand() -> pd.DataFrame:
    return hand_records()


def test_summary_rates_wilson_and_means_over_successes(hand: pd.DataFrame) -> None:
    s = summary(hand).set_index("selection")
    assert list(s.index) == ["start", "goal", "avg"]
    goal = s.loc["goal"]
    assert (goal["n"], goal["successes"]) == (10, 8)
    assert goal["success_rate"] == pytest.approx(0.8)
    assert goal["success_low"] == pytest.approx(0.4902, abs=5e-5)
    assert goal["success_high"] == pytest.approx(0.9433, abs=5e-5)
    # Means over successful trials 0..7 only: disp 2.0 + 0.1 * mean(0..7), time 1 + mean(0..7).
    assert goal["hand_disp_m_mean"] == pytest.approx(2.35)
    assert goal["plan_time_s_mean"] == pytest.approx(4.5)
    assert goal["plan_time_s_median"] == pytest.approx(4.5)
    assert goal["plan_time_s_mean_all"] == pytest.approx((sum(range(1, 9)) + 100.0) / 10)
    assert goal["failure_reasons"] == "no_ik_goal (1); plan_timeout:place (1)"
    start = s.loc["start"]
    assert start["hand_disp_m_mean"] == pytest.approx(np.mean([2.0, 2.1, 2.9]))
    assert start["failure_reasons"] == "plan_timeout:place (4); no_ik_goal (3)"
    assert start["receiver"] == ""


def test_summary_missing_column_is_one_line_error(hand: pd.DataFrame) -> None:
    with pytest.raises(ConfigError, match=r"lack columns \['success'\]"):
        summary(hand.drop(columns=["success"]))


def test_prepare_normalizes_once_and_keeps_the_last_duplicate(hand: pd.DataFrame) -> None:
    raw = pd.concat([hand, pd.DataFrame([row(trial=0, selection="start", success=False)])], ignore_index=True)
    rec = prepare_records(raw)
    assert isinstance(rec, Records) and prepare_records(rec) is rec
    assert len(rec) == len(hand)  # the duplicated (trial 0, start) row replaced the first one
    hit = rec.frame[(rec.frame["trial"] == 0) & (rec.frame["selection"] == "start")]
    assert not bool(hit["success"].iloc[0])
    assert rec.frame["receiver"].eq("").all() and rec.frame["success"].dtype == bool
    assert rec.summary is rec.summary  # computed once


def test_prepare_accepts_the_stores_nullable_dtypes(hand: pd.DataFrame) -> None:
    typed = hand.astype({"task": "string", "receiver": "string", "failure_reason": "string"})
    typed.loc[typed["success"], "failure_reason"] = pd.NA
    rec = prepare_records(typed)
    assert all(isinstance(v, str) for v in rec.frame["failure_reason"])
    pd.testing.assert_frame_equal(rec.summary, summary(hand))


def test_select_subsets_records(hand: pd.DataFrame) -> None:
    both = prepare_records(pd.concat([hand, hand.assign(object="pringles")], ignore_index=True))
    part = both.select(object="pringles", selection="avg")
    assert len(part) == 10 and set(part.frame["object"]) == {"pringles"}
    assert both.select(task="pour").empty
    with pytest.raises(ConfigError, match="no column"):
        both.select(colour="red")


def test_names_and_the_papers_order() -> None:
    assert display_name("master_chef_can") == "Master Chef" and display_name("odd_thing") == "Odd thing"
    order = ("start", "goal", "avg", "worst", "random")
    assert ordered(["zeta", "random", "avg", "start", "alpha", "avg"], order) == [
        "start",
        "avg",
        "random",
        "alpha",
        "zeta",
    ]
    keys = [
        ("pour", "pour", "pringles", "red_bowl"),
        ("pour", "pour", "pringles", "red_cup"),
        ("pick_place", "on_box", "master_chef_can", ""),
        ("pick_place", "on_table", "yellow_cone", ""),
        ("pick_place", "on_table", "master_chef_can", ""),
    ]
    assert sorted(keys, key=group_sort_key) == [keys[4], keys[3], keys[2], keys[1], keys[0]]
