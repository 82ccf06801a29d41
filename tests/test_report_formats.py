"""Tests of graspbench.report.formats: Markdown, LaTeX and long-CSV renderings of the tables."""

from __future__ import annotations

import pandas as pd
import pytest
from report_data import hand_records

from graspbench.report.formats import latex_escape, to_latex, to_long, to_markdown
from graspbench.report.paper import PaperTable, load_paper_tables, table_I, table_II


@pytest.fixture(scope="module")
def paper() -> pd.DataFrame:
    return load_paper_tables()


@pytest.fixture(scope="module")
def hand() -> pd.DataFrame:
    return hand_records()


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
