"""Records prepared once for the report: canonical dtypes, and a summary per condition × selection.

A record row is one trial × selection (:data:`graspbench.vocabulary.RECORD_SCHEMA`). The report needs
only the columns of :data:`REQUIRED_COLUMNS`. :func:`prepare_records` checks and normalizes them into
a :class:`Records` value, which every table, test, claim and plot takes, so a report prepares its
records exactly once.

Hand displacement and plan time are averaged over SUCCESSFUL trials only (a failed trial has no
complete path); ``plan_time_s_mean_all`` in the summary averages plan time over all trials.
"""

from __future__ import annotations

from functools import cached_property
from typing import Any

import numpy as np
import pandas as pd

from graspbench.errors import ConfigError
from graspbench.report.names import group_sort_key
from graspbench.report.stats import wilson_interval
from graspbench.vocabulary import KEY_COLUMNS

PAIR_KEYS: tuple[str, ...] = KEY_COLUMNS
"""Columns identifying one trial: rows of two selections with equal values are paired."""

GROUP_KEYS: tuple[str, ...] = tuple(c for c in KEY_COLUMNS if c not in ("trial", "seed"))
"""Columns identifying one condition (task, variant, object, receiver)."""

REQUIRED_COLUMNS: tuple[str, ...] = (
    *KEY_COLUMNS,
    "selection",
    "success",
    "failure_reason",
    "hand_disp_m",
    "plan_time_s",
    "rank_time_s",
)
"""Record columns the report reads."""

SUMMARY_COLUMNS: tuple[str, ...] = (
    *GROUP_KEYS,
    "selection",
    "n",
    "successes",
    "success_rate",
    "success_low",
    "success_high",
    "hand_disp_m_mean",
    "plan_time_s_mean",
    "plan_time_s_median",
    "plan_time_s_mean_all",
    "rank_time_s_mean",
    "n_errors",
    "failure_reasons",
)
"""Columns of :attr:`Records.summary`."""

_NAME_COLUMNS = ("task", "variant", "object", "selection")
_FLOAT_COLUMNS = ("hand_disp_m", "plan_time_s", "rank_time_s")


def _text(column: pd.Series) -> pd.Series:
    """A string column with missing values as ``""``."""
    return column.astype(object).where(column.notna(), "").astype(str)


def _normalize(records: pd.DataFrame) -> pd.DataFrame:
    missing = [c for c in REQUIRED_COLUMNS if c not in records.columns]
    if missing:
        raise ConfigError(f"records lack columns {missing}; required: {', '.join(REQUIRED_COLUMNS)}")
    df = records.copy()
    for col in _NAME_COLUMNS:
        df[col] = df[col].astype(str)
    df["receiver"] = _text(df["receiver"])
    df["success"] = df["success"].fillna(False).astype(bool)
    df["failure_reason"] = _text(df["failure_reason"])
    for col in _FLOAT_COLUMNS:
        df[col] = pd.to_numeric(df[col], errors="coerce").astype(float)
    df = df.drop_duplicates(subset=[*PAIR_KEYS, "selection"], keep="last")
    return df.reset_index(drop=True)


def _reason_counts(reasons: pd.Series, top: int = 3) -> str:
    """The ``top`` most frequent non-empty reasons with their counts (ties in name order)."""
    counts = reasons[reasons != ""].value_counts().sort_index()
    counts = counts.sort_values(ascending=False, kind="stable")
    parts = [f"{reason} ({count})" for reason, count in counts.head(top).items()]
    if len(counts) > top:
        parts.append(f"+{int(counts.iloc[top:].sum())} other")
    return "; ".join(parts)


def _summarize(df: pd.DataFrame) -> pd.DataFrame:
    rows: list[dict[str, Any]] = []
    for key, g in df.groupby([*GROUP_KEYS, "selection"], sort=False):
        ok = g["success"].to_numpy()
        won = g[ok]
        errors = g["error"].fillna("").astype(str) if "error" in g.columns else pd.Series([], dtype=str)
        rows.append(
            {
                **dict(zip((*GROUP_KEYS, "selection"), key, strict=True)),
                "n": len(g),
                "successes": int(ok.sum()),
                "hand_disp_m_mean": float(won["hand_disp_m"].mean()) if len(won) else np.nan,
                "plan_time_s_mean": float(won["plan_time_s"].mean()) if len(won) else np.nan,
                "plan_time_s_median": float(won["plan_time_s"].median()) if len(won) else np.nan,
                "plan_time_s_mean_all": float(g["plan_time_s"].mean()),
                "rank_time_s_mean": float(g["rank_time_s"].mean()),
                "n_errors": int((errors != "").sum()),
                "failure_reasons": _reason_counts(g.loc[~ok, "failure_reason"]),
            }
        )
    if not rows:
        return pd.DataFrame(columns=list(SUMMARY_COLUMNS))
    rows.sort(key=lambda r: group_sort_key([r[k] for k in (*GROUP_KEYS, "selection")]))
    out = pd.DataFrame(rows)
    n = out["n"].to_numpy()
    k = out["successes"].to_numpy()
    low, high = wilson_interval(k, n)
    out["success_rate"] = k / n
    out["success_low"] = low
    out["success_high"] = high
    return out[list(SUMMARY_COLUMNS)]


class Records:
    """Records checked and normalized for the report, with their summary computed once on demand.

    Build it with :func:`prepare_records`; the constructor trusts that ``frame`` is normalized.

    Attributes:
        frame: One row per trial × selection: the name columns are ``str`` (``receiver`` is ``""``
            for pick-and-place), ``success`` is bool, ``failure_reason`` a string (``""`` on
            success), times and displacement float; a (trial × selection) appears once.
    """

    def __init__(self, frame: pd.DataFrame) -> None:
        self.frame = frame

    def __len__(self) -> int:
        return len(self.frame)

    @property
    def empty(self) -> bool:
        """Whether there is no record."""
        return self.frame.empty

    @cached_property
    def summary(self) -> pd.DataFrame:
        """Per (task, variant, object, receiver, selection): success, its Wilson 95% interval, and means.

        Columns :data:`SUMMARY_COLUMNS`: n, successes, success_rate, success_low, success_high,
        hand_disp_m_mean [m] and plan_time_s_mean / plan_time_s_median [s] over successful trials,
        plan_time_s_mean_all [s] over all trials, rank_time_s_mean [s], n_errors, failure_reasons
        (the top reasons with counts). Rows in the paper's order of groups, then of selections.
        """
        return _summarize(self.frame)

    def select(self, **equal: str) -> Records:
        """The records whose columns equal the given values, e.g. ``select(task="pour")``.

        Raises:
            ConfigError: A name is not a column of the records.
        """
        unknown = [c for c in equal if c not in self.frame.columns]
        if unknown:
            raise ConfigError(
                f"records have no column {unknown}; columns are: {', '.join(self.frame.columns)}"
            )
        mask = np.ones(len(self.frame), dtype=bool)
        for column, value in equal.items():
            mask &= (self.frame[column] == value).to_numpy(dtype=bool)
        return Records(self.frame[mask])


def prepare_records(records: pd.DataFrame | Records) -> Records:
    """Check and normalize records once for the report.

    Args:
        records: One row per trial × selection with at least :data:`REQUIRED_COLUMNS` (other
            columns are kept); an already prepared :class:`Records` is returned as it is.

    Returns:
        The normalized records; a duplicated (trial × selection) row keeps its last occurrence.

    Raises:
        ConfigError: A required column is missing.
    """
    if isinstance(records, Records):
        return records
    return Records(_normalize(records))


def summary(records: pd.DataFrame | Records) -> pd.DataFrame:
    """The summary per condition × selection of :attr:`Records.summary`.

    Args:
        records: Raw or prepared records.

    Returns:
        One row per (task, variant, object, receiver, selection); columns :data:`SUMMARY_COLUMNS`.
    """
    return prepare_records(records).summary
