"""The regression study of CI: a small fixed-seed study whose success counts are committed.

A trial is a pure function of its settings and key (planning budgets are counts of validity checks,
not clocks), so every condition × selection of this study must succeed exactly as often as the
committed baseline ``results/baseline/regression.csv`` says; any difference is a change of
behaviour. ``tests/test_regression.py`` compares the two; ``scripts/make_baseline.py`` rewrites the
baseline after an intended change.
"""

from __future__ import annotations

import tempfile
from collections.abc import Sequence

import pandas as pd

from graspbench.experiment.key import TrialKey
from graspbench.experiment.runner import run_study
from graspbench.experiment.settings import StudySettings
from graspbench.experiment.store import RecordStore
from graspbench.experiment.trial import run_trial

__all__ = [
    "BASELINE_PATH",
    "CONDITIONS",
    "COUNT_COLUMNS",
    "GROUP_COLUMNS",
    "N_TRIALS",
    "SEED",
    "count_differences",
    "error_messages",
    "regression_keys",
    "regression_records",
    "success_counts",
]

BASELINE_PATH = "results/baseline/regression.csv"
"""The committed baseline, relative to the repository's root."""

N_TRIALS = 20
"""Trials per condition."""

SEED = 7
"""Seed of the study."""

CONDITIONS: tuple[tuple[str, str, str, str | None], ...] = (
    ("pick_place", "on_table", "pringles", None),
    ("pour", "pour", "soft_scrub", "red_cup"),
)
"""(task, variant, object, receiver) of each condition: one pick-and-place, one pouring."""

GROUP_COLUMNS: tuple[str, ...] = ("task", "object", "receiver", "selection")
COUNT_COLUMNS: tuple[str, ...] = (*GROUP_COLUMNS, "successes", "n")
"""Columns of the baseline: a condition, a selection, its success count and its number of trials."""


def regression_keys() -> tuple[TrialKey, ...]:
    """The trials of the regression study, condition by condition."""
    return tuple(
        TrialKey(task, variant, obj, receiver, i, SEED)
        for task, variant, obj, receiver in CONDITIONS
        for i in range(N_TRIALS)
    )


def regression_records(workers: int = 0) -> pd.DataFrame:
    """Runs the regression study with the default settings and returns its records.

    The trials run through :func:`~graspbench.experiment.runner.run_study` into a temporary run folder,
    as a study of the command line would; the records do not depend on the number of workers.

    Args:
        workers: Worker processes; 0 means one per CPU, 1 runs the trials in this process.

    Returns:
        One row per trial × selection (plus one error row per trial that raised).
    """
    with tempfile.TemporaryDirectory(prefix="graspbench-regression-") as folder:
        store = RecordStore(folder, settings={"study": "regression", "seed": SEED})
        run_study(
            regression_keys(),
            run_trial,
            StudySettings(),
            store,
            executor="serial" if workers == 1 else "local",
            workers=0 if workers == 1 else workers,
            progress=False,
        )
        frame = store.frame()
        store.close()
    return frame


def success_counts(records: pd.DataFrame) -> pd.DataFrame:
    """Success count and number of trials per condition × selection.

    Args:
        records: Record rows; error rows (no selection) are left out.

    Returns:
        Columns :data:`COUNT_COLUMNS`, sorted by the group columns; ``receiver`` is ``""`` when none.
    """
    df = records[records["selection"].notna()].copy()
    df["receiver"] = df["receiver"].astype(object).fillna("")
    df["success"] = df["success"].astype(bool)
    out = df.groupby(list(GROUP_COLUMNS))["success"].agg(successes="sum", n="count").reset_index()
    out["successes"] = out["successes"].astype(int)
    out["n"] = out["n"].astype(int)
    for c in ("task", "object", "receiver", "selection"):
        out[c] = out[c].astype(str)
    return out.sort_values(list(GROUP_COLUMNS)).reset_index(drop=True)[list(COUNT_COLUMNS)]


def count_differences(observed: pd.DataFrame, baseline: pd.DataFrame) -> list[str]:
    """Every condition × selection whose counts differ between two count tables.

    Args:
        observed: Counts of a run (:func:`success_counts`).
        baseline: The committed counts (same columns).

    Returns:
        One line per difference, e.g. ``pick_place/pringles/-/goal: 15/20 successes, baseline 18/20``;
        a condition × selection present in one table only is a difference too.
    """

    def table(counts: pd.DataFrame) -> dict[tuple[str, ...], tuple[int, int]]:
        out: dict[tuple[str, ...], tuple[int, int]] = {}
        for row in counts.to_dict("records"):
            receiver = row["receiver"]
            name = (str(row["task"]), str(row["object"]), "" if pd.isna(receiver) else str(receiver))
            out[(*name, str(row["selection"]))] = (int(row["successes"]), int(row["n"]))
        return out

    ours, theirs = table(observed), table(baseline)
    lines = []
    for key in sorted(set(ours) | set(theirs)):
        task, obj, receiver, selection = key
        name = f"{task}/{obj}/{receiver or '-'}/{selection}"
        if key not in theirs:
            lines.append(f"{name}: {ours[key][0]}/{ours[key][1]} successes, not in the baseline")
        elif key not in ours:
            lines.append(f"{name}: in the baseline ({theirs[key][0]}/{theirs[key][1]}), not run")
        elif ours[key] != theirs[key]:
            lines.append(
                f"{name}: {ours[key][0]}/{ours[key][1]} successes, baseline {theirs[key][0]}/{theirs[key][1]}"
            )
    return lines


def error_messages(records: pd.DataFrame) -> Sequence[str]:
    """The distinct error messages of a run's error rows (trials that raised)."""
    errors = records.loc[records["failure_reason"].astype(object).fillna("").eq("error"), "error"]
    return sorted({str(e) for e in errors.dropna()})
