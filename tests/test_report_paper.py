"""Tests of graspbench.report.paper: the paper's tables beside the published figures."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from report_data import executed, hand_records, legacy, margined, row

from graspbench.errors import AssetError, ConfigError
from graspbench.report.formats import to_latex, to_long, to_markdown
from graspbench.report.names import user_selections
from graspbench.report.paper import (
    load_paper_tables,
    paper_tables,
    table_all,
    table_borderline,
    table_exec_failures,
    table_I,
    table_II,
    table_pour,
    table_survival,
)
from graspbench.report.records import summary

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def paper() -> pd.DataFrame:
    return load_paper_tables()


@pytest.fixture(scope="module")
def hand() -> pd.DataFrame:
    return hand_records()


def test_load_paper_tables_default_and_shipped_copy(paper: pd.DataFrame) -> None:
    assert len(paper) == 57
    assert set(paper["table"]) == {"I", "II", "III", "IV", "V"}
    assert (paper.loc[paper["task"] == "pick_place", "receiver"] == "").all()
    shipped = load_paper_tables(REPO / "results" / "reference" / "paper_tables.csv")
    pd.testing.assert_frame_equal(shipped, paper)
    # The published table II best rows repeat table I's goal column.
    best = paper[(paper["table"] == "II") & (paper["selection"] == "best")].set_index("object")
    goal = paper[(paper["table"] == "I") & (paper["selection"] == "goal")].set_index("object")
    assert np.allclose(best.loc[goal.index, "success"], goal["success"])


def test_load_paper_tables_falls_back_to_results_copy(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    root = tmp_path / "checkout"
    (root / "assets").mkdir(parents=True)
    ref = root / "results" / "reference"
    ref.mkdir(parents=True)
    text = (REPO / "results" / "reference" / "paper_tables.csv").read_text()
    (ref / "paper_tables.csv").write_text(text.replace("0.96,2.62,1.56", "0.5,2.62,1.56"))
    monkeypatch.setenv("GRASPBENCH_ROOT", str(root))  # no ../shared beside this root
    paper = load_paper_tables()
    sel = (paper["table"] == "I") & (paper["object"] == "master_chef_can") & (paper["selection"] == "goal")
    row = paper[sel]
    assert float(row["success"].iloc[0]) == 0.5


def test_load_paper_tables_missing_file(tmp_path: Path) -> None:
    with pytest.raises(AssetError, match="does not exist"):
        load_paper_tables(tmp_path / "nope.csv")


# -------------------- tables


def test_table_I_cells_and_long(hand: pd.DataFrame, paper: pd.DataFrame) -> None:
    t = table_I(hand, paper)
    assert list(t.cells.index) == ["Master Chef"]
    assert t.cells.loc["Master Chef", ("Success", "Goal")] == "80% [49\u201394] (96%)"
    assert t.cells.loc["Master Chef", ("Hand Disp.(m)", "Goal")] == "2.35 (2.62)"
    assert t.cells.loc["Master Chef", ("Plan time (s)", "Start")] == f"{np.mean([1, 2, 10]):.2f} (1.71)"
    assert [c[1] for c in t.cells.columns[:3]] == ["Goal", "Start", "Avg"]
    long = to_long([t])
    hit = long[(long["selection"] == "goal") & (long["metric"] == "success")].iloc[0]
    assert (hit["ours"], hit["paper"], hit["ours_n"], hit["ours_successes"]) == (0.8, 0.96, 10, 8)
    assert hit["ours_low"] == pytest.approx(0.4902, abs=5e-5)
    disp = long[(long["selection"] == "goal") & (long["metric"] == "hand_disp_m")].iloc[0]
    assert disp["ours"] == pytest.approx(2.35) and disp["paper"] == pytest.approx(2.62)


def test_table_I_paper_object_order(paper: pd.DataFrame) -> None:
    rows = [
        row(object=o, trial=0, selection="avg")
        for o in ("yellow_cone", "pringles", "master_chef_can", "odd_thing")
    ]
    t = table_I(pd.DataFrame(rows), paper)
    assert list(t.cells.index) == ["Master Chef", "Pringles", "Yellow cone", "Odd thing"]
    assert t.cells.loc["Odd thing", ("Success", "Avg")] == "100% [21\u2013100]"  # no published figure


def test_table_II_best_is_avg_and_paper_best(hand: pd.DataFrame, paper: pd.DataFrame) -> None:
    worst = [row(trial=i, selection="worst", success=i < 3) for i in range(10)]
    t = table_II(pd.concat([hand, pd.DataFrame(worst)], ignore_index=True), paper)
    assert list(t.cells.index) == [("Master Chef", "best (avg)"), ("Master Chef", "worst")]
    assert t.cells.loc[("Master Chef", "best (avg)"), "Success"] == "90% [60\u201398] (96%)"
    assert str(t.cells.loc[("Master Chef", "worst"), "Success"]).endswith("(41%)")
    assert t.cells.loc[("Master Chef", "worst"), "Plan time (s)"] == "1.00 (2.65)"
    assert "goal column" in t.caption and "successful trials" in t.caption


def test_table_pour_counts(paper: pd.DataFrame) -> None:
    rows = []
    for obj, k in (("white_cup", 9), ("pringles", 7)):
        for sel in ("start", "goal"):
            for i in range(10):
                ok = i < (k if sel == "start" else 5)
                rows.append(
                    row(
                        task="pour",
                        variant="pour",
                        object=obj,
                        receiver="red_cup",
                        trial=i,
                        selection=sel,
                        success=ok,
                    )
                )
    t = table_pour(pd.DataFrame(rows), paper, "red_cup")
    assert t.key == "III"
    assert list(t.cells.index) == ["Pringles", "White cup"]
    assert [c[1] for c in t.cells.columns[:2]] == ["Goal", "Start"]
    assert t.cells.loc["Pringles", ("Success", "Start")] == "7/10 (250/250)"
    assert t.cells.loc["White cup", ("Success", "Goal")] == "5/10 (230/250)"
    assert table_pour(pd.DataFrame(rows), paper, "red_bowl").empty
    with pytest.raises(ConfigError, match="valid receivers are: red_cup, red_plate, red_bowl"):
        table_pour(pd.DataFrame(rows), paper, "blue_cup")


def test_partial_study_renders(paper: pd.DataFrame) -> None:
    rows = [
        row(trial=i, selection=s, success=(i + j) % 3 > 0)
        for i in range(4)
        for j, s in enumerate(("start", "avg"))
    ]
    tables = paper_tables(pd.DataFrame(rows), paper)
    assert [t.key for t in tables] == ["I", "II", "III", "IV", "V", "S1"]
    t1, t2 = tables[0], tables[1]
    assert [c[1] for c in t1.cells.columns] == ["Start", "Avg"] * 3
    assert list(t2.cells.index) == [("Master Chef", "best (avg)")]
    assert all(t.empty for t in tables[2:5])
    for t in tables:
        md, tex = to_markdown(t), to_latex(t)
        assert md.startswith(f"**Table {t.key}.**")
        assert r"\toprule" in tex and r"\bottomrule" in tex
    assert "No matching records" in to_markdown(tables[2])


def test_empty_records_render() -> None:
    empty = pd.DataFrame(columns=list(row().keys()))
    assert summary(empty).empty
    for t in paper_tables(empty, load_paper_tables()):
        assert t.empty
        assert "\\midrule" in to_latex(t)


def test_table_all_lists_every_selection(hand: pd.DataFrame) -> None:
    extra = pd.DataFrame([row(trial=i, selection="random", success=i < 5) for i in range(10)])
    t = table_all(pd.concat([hand, extra], ignore_index=True))
    assert list(t.cells.columns) == ["Start", "Goal", "Avg", "Random"]
    assert t.cells.iloc[0]["Random"] == "50% [24\u201376] 5/10"


# ------------------------------------------------------------------------------ the executed verdict
FAILS = {
    "avg": {0, 1},
    "goal": {0},
}  # planned avg 9/10 -> executed 7/10, goal 8/10 -> 7/10, start 3/10 -> 3/10


def test_executed_success_stands_beside_planned_and_the_paper(
    hand: pd.DataFrame, paper: pd.DataFrame
) -> None:
    t = table_I(executed(hand, FAILS), paper)
    cell = t.cells.loc["Master Chef", ("Success", "Avg")]
    assert cell == "planned 90% [60\u201398]; executed 70% [40\u201389] (paper 96%)"
    assert t.cells.loc["Master Chef", ("Hand Disp.(m)", "Goal")] == "2.35 (2.62)"  # over planned successes
    assert "executed (the plan run in MuJoCo physics" in t.caption
    long = to_long([t])
    hit = long[(long["selection"] == "avg") & (long["metric"] == "exec_success")].iloc[0]
    assert (hit["ours"], hit["ours_successes"], hit["ours_n"], hit["paper"]) == (0.7, 7, 10, 0.96)
    assert list(long[long["selection"] == "avg"]["metric"]) == [
        "success", "exec_success", "hand_disp_m", "plan_time_s"
    ]  # fmt: skip
    best = table_II(executed(hand, FAILS), paper).cells.loc[("Master Chef", "best (avg)"), "Success"]
    assert best.startswith("planned 90%") and "; executed 70%" in best
    s1 = table_all(executed(hand, FAILS)).cells.iloc[0]["Avg"]
    assert s1 == "planned 90% [60\u201398] 9/10; executed 70% [40\u201389] 7/10"


def test_pour_tables_count_both_verdicts(paper: pd.DataFrame) -> None:
    rows = [
        row(task="pour", variant="pour", object="white_cup", receiver="red_cup", trial=i, selection="start",
            success=i < 9)
        for i in range(10)
    ]  # fmt: skip
    t = table_pour(executed(pd.DataFrame(rows), {"start": {0, 1, 2}}, "exec_spill"), paper, "red_cup")
    assert t.cells.loc["White cup", ("Success", "Start")] == "planned 9/10; executed 6/10 (paper 250/250)"


def test_survival_and_causes_of_execution_failure(hand: pd.DataFrame) -> None:
    ex = executed(hand, FAILS)
    e1 = table_survival(ex)
    assert list(e1.cells.columns) == ["Start", "Goal", "Avg"]
    assert list(e1.cells.index) == [
        ("pick_place", "on_table", "Master Chef", "\u2014"), ("pick_place", "all", "all", "all")
    ]  # fmt: skip
    assert list(e1.cells.iloc[0]) == ["3/3 (100%)", "7/8 (88%)", "7/9 (78%)"]
    assert list(e1.cells.iloc[1]) == list(e1.cells.iloc[0])  # one condition: the pooled row is the same
    e2 = table_exec_failures(ex)
    assert list(e2.cells.index) == [("pick_place", "exec_slip")]
    assert list(e2.cells.columns) == ["Start", "Goal", "Avg", "All"]
    assert list(e2.cells.iloc[0]) == ["0 (0%)", "1 (12%)", "2 (22%)", "3 (15%)"]
    assert table_exec_failures(executed(hand, {})).empty  # nothing failed in execution
    assert table_survival(hand).empty and table_exec_failures(hand).empty  # no executed verdict
    keys = [t.key for t in paper_tables(ex, load_paper_tables())]
    assert keys == ["I", "II", "III", "IV", "V", "S1", "E1", "E2"]
    for t in (e1, e2):
        assert to_markdown(t).startswith(f"**Table {t.key}.**") and r"\bottomrule" in to_latex(t)


def test_a_study_with_an_error_row_gets_its_tables(hand: pd.DataFrame) -> None:
    """A trial that raised is one row without a selection (``failure_reason`` ``error``): every table is
    made, with no column for a missing selection."""
    ex = executed(hand, FAILS)
    err = {**row(trial=10), "selection": None, "plan_success": False, "failure_reason": "error"}
    with_error = pd.concat([ex, pd.DataFrame([err])], ignore_index=True)
    tables = paper_tables(with_error, load_paper_tables())
    assert [t.key for t in tables] == ["I", "II", "III", "IV", "V", "S1", "E1", "E2"]
    e1 = table_survival(with_error)
    assert list(e1.cells.columns) == ["Start", "Goal", "Avg"]
    assert list(e1.cells.iloc[0]) == list(table_survival(ex).cells.iloc[0])
    assert user_selections(set(with_error["selection"])) == []  # no "rule" named nan


def test_borderline_verdicts_per_condition_and_selection(hand: pd.DataFrame) -> None:
    ex = executed(hand, FAILS)
    e3 = table_borderline(margined(ex, {2: 0.1, 3: -0.15, 4: 0.2}))
    assert list(e3.cells.columns) == ["Start", "Goal", "Avg", "All"]
    assert list(e3.cells.index) == [
        ("pick_place", "on_table", "Master Chef", "\u2014"), ("pick_place", "all", "all", "all")
    ]  # fmt: skip
    assert list(e3.cells.iloc[0]) == ["0/3 (0%)", "2/8 (25%)", "2/9 (22%)", "4/20 (20%)"]
    assert "|exec_margin| < 0.2" in e3.caption and to_markdown(e3).startswith("**Table E3.**")
    keys = [t.key for t in paper_tables(margined(ex, {}), load_paper_tables())]
    assert keys == ["I", "II", "III", "IV", "V", "S1", "E1", "E2", "E3"]
    assert table_borderline(ex).empty and table_borderline(hand).empty  # no margins: nothing made up
    assert "E3" not in [t.key for t in paper_tables(ex, load_paper_tables())]


def test_records_without_execution_give_todays_tables(hand: pd.DataFrame, paper: pd.DataFrame) -> None:
    today = paper_tables(hand, paper)
    assert [t.key for t in today] == ["I", "II", "III", "IV", "V", "S1"]
    for a, b in zip(today, paper_tables(legacy(hand), paper), strict=True):
        assert to_markdown(a) == to_markdown(b) and "executed" not in to_markdown(a)
        pd.testing.assert_frame_equal(a.long, b.long)
