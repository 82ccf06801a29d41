"""Tests of graspbench.report.tables / claims / plots on hand-made records with hand-computed values."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

from graspbench.errors import AssetError, ConfigError
from graspbench.report.claims import Claim, claims, claims_markdown
from graspbench.report.tables import (
    PaperTable,
    latex_escape,
    load_paper_tables,
    paired_tests,
    paper_tables,
    summary,
    table_all,
    table_I,
    table_II,
    table_pour,
    to_latex,
    to_long,
    to_markdown,
    write_report,
)

REPO = Path(__file__).resolve().parents[1]
T, F = True, False


def _row(**kw: Any) -> dict[str, Any]:
    ok = bool(kw.get("success", True))
    row = {
        "task": "pick_place",
        "variant": "on_table",
        "object": "master_chef_can",
        "receiver": None,
        "trial": 0,
        "seed": 1,
        "selection": "start",
        "grasp_id": 0 if ok else -1,
        "success": ok,
        "failure_reason": "" if ok else "no_ik_goal",
        "hand_disp_m": 2.5 if ok else np.nan,
        "plan_time_s": 1.0,
        "rank_time_s": 0.01,
        "m_a_start": 4,
        "m_a_goal": 2,
        "n_grasps": 30,
        "n_feasible": 12,
        "n_checks": 100,
        "segment_times_s": "{}",
        "error": "",
    }
    row.update(kw)
    return row


# Ten trials of one object. avg vs start is built so that b01 = 1 (avg failed, start succeeded: trial 9)
# and b10 = 7 (avg succeeded, start failed: trials 2..8); goal succeeds 8/10.
PATTERN = {
    "start": [T, T, F, F, F, F, F, F, F, T],
    "goal": [T, T, T, T, T, T, T, T, F, F],
    "avg": [T, T, T, T, T, T, T, T, T, F],
}


def _hand_records() -> pd.DataFrame:
    rows = []
    for sel, successes in PATTERN.items():
        for trial, ok in enumerate(successes):
            # Failed trials carry absurd displacement / plan time so averaging them in would show.
            rows.append(
                _row(
                    trial=trial,
                    selection=sel,
                    success=ok,
                    hand_disp_m=2.0 + 0.1 * trial if ok else 100.0,
                    plan_time_s=1.0 + trial if ok else 50.0,
                    failure_reason="" if ok else ("no_ik_goal" if trial % 2 else "plan_timeout:place"),
                )
            )
    return pd.DataFrame(rows)


@pytest.fixture(scope="module")
def paper() -> pd.DataFrame:
    return load_paper_tables()


@pytest.fixture(scope="module")
def hand() -> pd.DataFrame:
    return _hand_records()


# -------------------- paper tables file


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


# -------------------- summary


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
    assert pd.isna(start["receiver"]) or start["receiver"] == ""


def test_summary_missing_column_is_one_line_error(hand: pd.DataFrame) -> None:
    with pytest.raises(ConfigError, match=r"lack columns \['success'\]"):
        summary(hand.drop(columns=["success"]))


# -------------------- paired tests


def test_mcnemar_on_constructed_pairing(hand: pd.DataFrame) -> None:
    tests = paired_tests(hand).set_index(["a", "b"])
    assert set(tests.index) == {("avg", "start"), ("goal", "start"), ("avg", "goal")}  # no worst/random
    row = tests.loc[("avg", "start")]
    assert (row["b01"], row["b10"], row["n_pairs"]) == (1, 7, 10)
    assert row["p_value"] == pytest.approx(0.0703125)
    assert (row["a_successes"], row["b_successes"]) == (9, 3)


def test_paired_tests_pair_on_trial_and_object(hand: pd.DataFrame) -> None:
    other = hand.assign(object="pringles")
    both = pd.concat([hand, other], ignore_index=True)
    per = paired_tests(both)
    assert len(per) == 6 and set(per["object"]) == {"master_chef_can", "pringles"}
    pooled = paired_tests(both, by=("task",)).set_index(["a", "b"]).loc[("avg", "start")]
    assert (pooled["n_pairs"], pooled["b01"], pooled["b10"]) == (20, 2, 14)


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
        _row(object=o, trial=0, selection="avg")
        for o in ("yellow_cone", "pringles", "master_chef_can", "odd_thing")
    ]
    t = table_I(pd.DataFrame(rows), paper)
    assert list(t.cells.index) == ["Master Chef", "Pringles", "Yellow cone", "Odd thing"]
    assert t.cells.loc["Odd thing", ("Success", "Avg")] == "100% [21\u2013100]"  # no published figure


def test_table_II_best_is_avg_and_paper_best(hand: pd.DataFrame, paper: pd.DataFrame) -> None:
    worst = [_row(trial=i, selection="worst", success=i < 3) for i in range(10)]
    t = table_II(pd.concat([hand, pd.DataFrame(worst)], ignore_index=True), paper)
    assert list(t.cells.index) == [("Master Chef", "best (avg)"), ("Master Chef", "worst")]
    assert t.cells.loc[("Master Chef", "best (avg)"), "Success"] == "90% [60\u201398] (96%)"
    assert t.cells.loc[("Master Chef", "worst"), "Success"].endswith("(41%)")
    assert t.cells.loc[("Master Chef", "worst"), "Plan time (s)"] == "1.00 (2.65)"
    assert "goal column" in t.caption and "successful trials" in t.caption


def test_table_pour_counts(paper: pd.DataFrame) -> None:
    rows = []
    for obj, k in (("white_cup", 9), ("pringles", 7)):
        for sel in ("start", "goal"):
            for i in range(10):
                ok = i < (k if sel == "start" else 5)
                rows.append(
                    _row(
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
        _row(trial=i, selection=s, success=(i + j) % 3 > 0)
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
    empty = pd.DataFrame(columns=list(_row().keys()))
    assert summary(empty).empty
    for t in paper_tables(empty, load_paper_tables()):
        assert t.empty
        assert "\\midrule" in to_latex(t)


def test_markdown_header_and_rows(hand: pd.DataFrame, paper: pd.DataFrame) -> None:
    md = to_markdown(table_I(hand, paper)).splitlines()
    assert md[2].startswith("| Object | Success Goal | Success Start | Success Avg | Hand Disp.(m) Goal")
    assert md[3].startswith("|:--|--:|")
    assert md[4].startswith("| Master Chef | 80% [49\u201394] (96%) |")


def test_latex_booktabs_and_escaping(hand: pd.DataFrame, paper: pd.DataFrame) -> None:
    tex = to_latex(table_I(hand, paper))
    for rule in (
        r"\toprule",
        r"\midrule",
        r"\bottomrule",
        r"\multicolumn{3}{c}{Success}",
        r"\cmidrule(lr){2-4}",
    ):
        assert rule in tex
    assert r"80\% [49--94] (96\%)" in tex
    tex2 = to_latex(table_II(hand, paper))
    assert r"m\_ag" in tex2 and "m_ag" not in tex2
    assert latex_escape("a_b & 50% #1 $x$ {y}") == r"a\_b \& 50\% \#1 \$x\$ \{y\}"
    custom = PaperTable(
        "X",
        "odd_caption",
        pd.DataFrame({"col_a": ["v_1"]}, index=pd.Index(["r_1"], name="row_n")),
        to_long([]),
    )
    tex3 = to_latex(custom)
    assert r"odd\_caption" in tex3 and r"row\_n & col\_a \\" in tex3 and r"r\_1 & v\_1 \\" in tex3


def test_table_all_lists_every_selection(hand: pd.DataFrame) -> None:
    extra = pd.DataFrame([_row(trial=i, selection="random", success=i < 5) for i in range(10)])
    t = table_all(pd.concat([hand, extra], ignore_index=True))
    assert list(t.cells.columns) == ["Start", "Goal", "Avg", "Random"]
    assert t.cells.iloc[0]["Random"] == "50% [24\u201376] 5/10"


# -------------------- claims


def _study(pour_start_rate: float | None = None, n: int = 30) -> pd.DataFrame:
    """Two pick-and-place objects: goal = avg = 100%, start 50%, worst 10%, random 50% (same trials as start).

    Hand displacement start 2.6 m vs 2.5 m for goal/avg; plan time goal 1.0 s < avg 1.2 s < start 1.5 s.
    With ``pour_start_rate`` a pouring study is added in which start succeeds that often and goal/avg always.
    """
    rng = np.random.default_rng(7)
    rate = {"start": 0.5, "goal": 1.0, "avg": 1.0, "worst": 0.1, "random": 0.5}
    disp = {"start": 2.6, "goal": 2.5, "avg": 2.5, "worst": 2.8, "random": 2.6}
    time = {"start": 1.5, "goal": 1.0, "avg": 1.2, "worst": 2.0, "random": 1.5}
    rows = []
    groups: list[tuple[str, str, str, str | None, dict[str, float]]] = [
        ("pick_place", "on_table", o, None, rate) for o in ("pringles", "sun_maid")
    ]
    if pour_start_rate is not None:
        prate = {"start": pour_start_rate, "goal": 1.0, "avg": 1.0}
        groups.append(("pour", "pour", "white_cup", "red_cup", prate))
    for task, variant, obj, receiver, r in groups:
        for i in range(n):
            for sel, p in r.items():
                ok = i < round(p * n)
                rows.append(
                    _row(
                        task=task,
                        variant=variant,
                        object=obj,
                        receiver=receiver,
                        trial=i,
                        selection=sel,
                        success=ok,
                        hand_disp_m=disp[sel] + rng.normal(0, 0.01) if ok else np.nan,
                        plan_time_s=time[sel] + rng.normal(0, 0.01),
                    )
                )
    return pd.DataFrame(rows)


def test_claims_supported_and_not_as_constructed() -> None:
    out = claims(_study())
    assert [c.key for c in out] == [f"C{i}" for i in range(1, 10)]
    assert all(isinstance(c, Claim) for c in out)
    verdicts = {c.key: c.supported for c in out}
    assert verdicts == {
        "C1": True,  # avg 100% vs start 50%
        "C2": True,  # goal == avg
        "C3": True,  # start lowest
        "C4": True,  # avg 100% vs worst 10%
        "C5": True,  # disp 2.5 < 2.6
        "C6": None,  # no pouring records
        "C7": None,
        "C8": False,  # start 50% == random 50%
        "C9": True,  # goal plan time lowest
    }
    c1 = out[0]
    assert "avg 100.0%" in c1.evidence and "start 50.0%" in c1.evidence and "b10=30" in c1.evidence
    assert "not enough data" in out[5].evidence
    with pytest.raises(AttributeError):
        c1.supported = False  # type: ignore[misc]


def test_claims_pouring_start_worse_is_not_supported() -> None:
    out = {c.key: c for c in claims(_study(pour_start_rate=0.6))}
    assert out["C6"].supported is False
    assert "Red cup" in out["C6"].evidence
    assert out["C7"].supported is False  # start's hand travels 2.6 m vs 2.5 m
    assert out["C1"].supported is True  # pick-and-place unaffected by the pouring records


def test_claims_reversed_pick_place() -> None:
    df = _study()
    swap = {"start": "avg", "avg": "start"}
    out = {
        c.key: c.supported for c in claims(df.assign(selection=df["selection"].map(lambda s: swap.get(s, s))))
    }
    assert out["C1"] is False and out["C3"] is False and out["C2"] is False  # goal 100% vs avg 50%


def test_claims_too_few_pairs_are_undecided(hand: pd.DataFrame) -> None:
    out = claims(hand.iloc[[0, 1, 10, 11, 20, 21]])
    assert all(c.supported is None for c in out)
    md = claims_markdown(out)
    assert md.count("NOT ENOUGH DATA") == 9


# -------------------- report


def test_write_report_writes_everything(tmp_path: Path, paper: pd.DataFrame) -> None:
    df = _study(pour_start_rate=0.9, n=12)
    meta = {"command": "graspbench +experiment=smoke", "wall time [s]": 12.5}
    written = write_report(df, tmp_path / "out", paper=paper, meta=meta)
    names = {p.name for p in written}
    expected = {
        "tables.md",
        "tables.tex",
        "summary.csv",
        "tables_long.csv",
        "paired_tests.csv",
        "report.md",
        "success_by_object.png",
        "disp_time.png",
    }
    assert names == expected
    out = tmp_path / "out"
    assert sorted(p.name for p in out.iterdir()) == sorted(expected)  # no temporary files left
    for p in written:
        assert p.stat().st_size > 0
    for png in ("success_by_object.png", "disp_time.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    report = (out / "report.md").read_text()
    for c in claims(df):
        assert f"**{c.key} — " in report and c.text in report
    assert (
        "graspbench +experiment=smoke" in report and "![success_by_object](success_by_object.png)" in report
    )
    assert "**Table I.**" in report and "**Table III.**" in report
    tex = (out / "tables.tex").read_text()
    assert tex.count(r"\toprule") == tex.count(r"\bottomrule") >= 3
    long = pd.read_csv(out / "tables_long.csv")
    assert {"ours", "paper", "ours_low", "ours_high", "metric", "table"} <= set(long.columns)
    tests = pd.read_csv(out / "paired_tests.csv")
    assert "all" in set(tests["object"])
    summ = pd.read_csv(out / "summary.csv")
    assert len(summ) == 2 * 5 + 3
