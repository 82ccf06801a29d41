"""Tests of the report on multi-step records: tables M1.. in the paper's style and questions M1–M4."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from report_data import row

from graspbench.report.claims import multi_step_claims
from graspbench.report.paper import paper_tables, tables_multi_step
from graspbench.report.write import write_report

RATES = {"start": 0.4, "goal_1": 0.5, "goal_2": 0.6, "avg": 0.9, "worst": 0.1, "random": 0.5}


def _records(rates: dict[str, float] = RATES, n: int = 40) -> pd.DataFrame:
    """Two poured objects into one receiver, the selections succeeding at the given rates (nested trials)."""
    rng = np.random.default_rng(3)
    rows = []
    for obj in ("pringles", "white_cup"):
        u = rng.uniform(size=n)  # the same draw for every selection: success is nested by rate
        for sel, rate in rates.items():
            for t in range(n):
                ok = bool(u[t] < rate)
                rows.append(
                    row(
                        task="multi_step",
                        variant="pour+on_table",
                        object=obj,
                        receiver="red_bowl",
                        trial=t,
                        selection=sel,
                        success=ok,
                        failure_reason="" if ok else "no_ik_tilt",
                        hand_disp_m=3.0 if ok else np.nan,
                    )
                )
    return pd.DataFrame(rows)


def test_a_table_per_steps_and_receiver_with_every_selection_in_state_order() -> None:
    (t,) = tables_multi_step(_records())
    assert t.key == "M1" and "pour into the red bowl (goal 1)" in t.caption
    assert list(t.cells.index) == ["Pringles", "White cup"]
    success = [c for c in t.cells.columns if c[0] == "Success"]
    assert [c[1] for c in success] == ["Start", "Goal 1", "Goal 2", "Avg", "Worst", "Random"]
    assert t.cells.loc["Pringles", ("Success", "Avg")].endswith("/40")
    keys = [x.key for x in paper_tables(_records())]
    assert "M1" in keys and keys.index("M1") < keys.index("S1")


def test_no_multi_step_table_without_multi_step_records() -> None:
    assert tables_multi_step(pd.DataFrame([row()])) == []


def test_averaging_over_all_states_is_judged_against_each_single_state() -> None:
    got = {c.key: c.supported for c in multi_step_claims(_records())}
    assert got == {"M1": True, "M2": True, "M3": True, "M4": True}
    # A goal state that ranks better than the average: M2 fails, avg still beats start and worst.
    worse = {**RATES, "goal_2": 1.0, "avg": 0.7}
    got = {c.key: c.supported for c in multi_step_claims(_records(worse))}
    assert got["M2"] is False and got["M1"] is True and got["M3"] is True
    assert all(c.supported is None for c in multi_step_claims(_records(n=3)))


def test_the_report_of_multi_step_records_asks_the_multi_step_questions(tmp_path: Path) -> None:
    write_report(_records(), tmp_path)
    text = (tmp_path / "report.md").read_text()
    assert text.startswith("# graspbench report: grasp selection for multi-step tasks")
    assert "does averaging over all states keep winning" in text and "**M2 — SUPPORTED.**" in text
    assert "The paper's claims" not in text and "**Table M1.**" in text
