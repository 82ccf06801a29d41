"""The vocabulary: one statement of names, the record schema and failure reasons."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from graspbench import vocabulary as v

README = Path(__file__).resolve().parents[1] / "README.md"


def _block(text: str, tag: str) -> str:
    m = re.search(rf"<!-- {tag}:[^>]*-->\n(.*?)\n<!-- /{tag} -->", text, re.S)
    assert m is not None, f"README has no generated block {tag!r}"
    return m.group(1)


@pytest.mark.parametrize(
    ("tag", "make"),
    [("record-columns", v.record_columns_markdown), ("failure-reasons", v.failure_reasons_markdown)],
)
def test_readme_tables_are_generated_from_the_vocabulary(tag: str, make) -> None:
    assert _block(README.read_text(), tag) == make()


def test_names_are_unique_and_keys_lead_the_record() -> None:
    assert len(set(v.RECORD_COLUMNS)) == len(v.RECORD_COLUMNS)
    assert v.RECORD_COLUMNS[: len(v.KEY_COLUMNS)] == v.KEY_COLUMNS
    assert set(v.TIME_COLUMNS) <= set(v.RECORD_COLUMNS)
    assert len(set(v.FAILURE)) == len(v.FAILURE_REASONS)
    assert set(v.ALL_VARIANTS) == {x for t in v.TASKS for x in v.VARIANTS[t]}
    assert set(v.PAPER_SELECTIONS) <= set(v.SELECTIONS)
    assert v.GOAL_AWARE_SELECTIONS <= set(v.SELECTIONS)
    assert set(v.ROLE_OF_TASK_OBJECT) == set(v.TASKS)
    assert set(v.ROLE_OF_TASK_OBJECT.values()) <= set(v.ROLES)
    assert all(c.dtype in ("str", "int", "Int64", "float", "bool") for c in v.RECORD_SCHEMA)
    assert all(c.name.endswith(("_m", "_s")) for c in v.RECORD_SCHEMA if c.unit in ("m", "s"))


def test_failure_reason_values_are_checked() -> None:
    assert v.failure_reason("no_ik_start") == "no_ik_start"
    assert v.failure_reason("plan_timeout", "transport") == "plan_timeout:transport"
    with pytest.raises(ValueError, match="valid reasons are"):
        v.failure_reason("no_luck")
    with pytest.raises(ValueError, match="needs"):
        v.failure_reason("invalid_path")
    with pytest.raises(ValueError, match="takes no"):
        v.failure_reason("no_ik_start", "reach")
    assert v.is_failure_reason("") and v.is_failure_reason("invalid_path:reach")
    assert not v.is_failure_reason("invalid_path") and not v.is_failure_reason("plan_timeout:nowhere")


def test_committed_records_use_only_the_vocabulary() -> None:
    import pandas as pd

    df = pd.read_parquet(README.parent / "results" / "paper" / "records.parquet")
    assert set(v.RECORD_COLUMNS) <= set(df.columns)
    bad = {r for r in df["failure_reason"].fillna("") if not v.is_failure_reason(r)}
    assert not bad, f"failure reasons outside the vocabulary: {sorted(bad)}"
    assert set(df["selection"].dropna()) <= set(v.SELECTIONS)
    assert set(df["task"]) <= set(v.TASKS) and set(df["variant"]) <= set(v.ALL_VARIANTS)
