"""Tests of graspbench.report.claims: the paper's conclusions on studies built to (not) support them."""

from __future__ import annotations

import pandas as pd
import pytest
from report_data import executed, hand_records, study

from graspbench.errors import ConfigError
from graspbench.report.claims import Claim, claims, claims_markdown


@pytest.fixture(scope="module")
def hand() -> pd.DataFrame:
    return hand_records()


def test_claims_supported_and_not_as_constructed() -> None:
    out = claims(study())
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
    out = {c.key: c for c in claims(study(pour_start_rate=0.6))}
    assert out["C6"].supported is False
    assert "Red cup" in out["C6"].evidence
    assert out["C7"].supported is False  # start's hand travels 2.6 m vs 2.5 m
    assert out["C1"].supported is True  # pick-and-place unaffected by the pouring records


def test_claims_reversed_pick_place() -> None:
    df = study()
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


def test_claims_are_retested_on_executed_success() -> None:
    """Planned, avg beats start (30 vs 15 of 30 per object); executed, 25 of avg's 30 slip: start wins."""
    df = executed(study(), {"avg": set(range(25))})
    planned = {c.key: c.supported for c in claims(df)}
    on_exec = claims(df, verdict="executed")
    assert all(c.verdict == "executed" for c in on_exec) and all(c.verdict == "planned" for c in claims(df))
    assert planned["C1"] is True and on_exec[0].supported is False
    assert "avg 16.7%" in on_exec[0].evidence and "start 50.0%" in on_exec[0].evidence
    assert {c.key: c.supported for c in on_exec}["C9"] is not None  # means over executed successes
    with pytest.raises(ConfigError, match="no executed verdict"):
        claims(study(), verdict="executed")
