"""The regression study of CI: a small fixed-seed study whose success counts are committed.

A trial is a pure function of its settings and key (planning budgets are counts of validity checks,
not clocks; an execution resets its physics scene), so every condition × selection of this study
must succeed exactly as often as the committed baseline ``results/baseline/regression.csv`` says,
planned and executed; any difference is a change of behaviour. ``tests/test_regression.py``
compares the two; ``scripts/make_baseline.py`` rewrites the baseline after an intended change.

Which conditions are executed in physics is chosen explicitly (:data:`EXECUTED_CONDITIONS`): the
pick-and-place one. Executing the pouring conditions too (their content particles make an
execution ~10× dearer) would take the study from ~15 s to ~90 s on two cores; their plans are
still counted.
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
from graspbench.sim.config import ExecConfig

__all__ = [
    "BASELINE_PATH",
    "CONDITIONS",
    "COUNT_COLUMNS",
    "EXECUTED_CONDITIONS",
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
    ("multi_step", "pour+on_table", "white_cup", "red_bowl"),
)
"""(task, variant, object, receiver) of each condition: one pick-and-place, one pouring, one
multi-step (pour, then put down on the table; ``goal`` is its first goal state, ``avg`` averages
over all three states)."""

EXECUTED_CONDITIONS: tuple[tuple[str, str, str, str | None], ...] = CONDITIONS[:1]
"""The conditions whose plans are also executed in physics (default execution settings)."""

GROUP_COLUMNS: tuple[str, ...] = ("task", "object", "receiver", "selection")
COUNT_COLUMNS: tuple[str, ...] = (*GROUP_COLUMNS, "successes", "exec_successes", "n")
"""Columns of the baseline: a condition, a selection, its planned and executed success counts and
its number of trials (``exec_successes`` is empty for a condition that is not executed)."""


def regression_keys() -> tuple[TrialKey, ...]:
    """The trials of the regression study, condition by condition."""
    return tuple(
        TrialKey(task, variant, obj, receiver, i, SEED)
        for task, variant, obj, receiver in CONDITIONS
        for i in range(N_TRIALS)
    )


def regression_records(workers: int = 0, execute: bool = True) -> pd.DataFrame:
    """Runs the regression study with the default settings and returns its records.

    The trials run through :func:`~graspbench.experiment.runner.run_study` into a temporary run folder,
    as a study of the command line would; the records do not depend on the number of workers.

    Args:
        workers: Worker processes; 0 means one per CPU, 1 runs the trials in this process.
        execute: Execute the plans of :data:`EXECUTED_CONDITIONS` in physics (``execute=physics``
            with its defaults); the other conditions, or all with ``False``, are planned only
            (``execute=none``).

    Returns:
        One row per trial × selection (plus one error row per trial that raised).
    """
    executed = set(EXECUTED_CONDITIONS) if execute else set()
    keys = regression_keys()
    parts = [
        (StudySettings(execute=ExecConfig()), [k for k in keys if _condition(k) in executed]),
        (StudySettings(execute=None), [k for k in keys if _condition(k) not in executed]),
    ]
    with tempfile.TemporaryDirectory(prefix="graspbench-regression-") as folder:
        store = RecordStore(folder, settings={"study": "regression", "seed": SEED})
        for settings, part in parts:
            if part:
                run_study(
                    part,
                    run_trial,
                    settings,
                    store,
                    executor="serial" if workers == 1 else "local",
                    workers=0 if workers == 1 else workers,
                    progress=False,
                )
        frame = store.frame()
        store.close()
    return frame


def _condition(key: TrialKey) -> tuple[str, str, str, str | None]:
    return (key.task, key.variant, key.object, key.receiver)


def success_counts(records: pd.DataFrame) -> pd.DataFrame:
    """Planned and executed success counts and number of trials per condition × selection.

    Args:
        records: Record rows; error rows (no selection) are left out.

    Returns:
        Columns :data:`COUNT_COLUMNS`, sorted by the group columns; ``receiver`` is ``""`` when none,
        ``exec_successes`` missing (``<NA>``) for a condition whose plans were not executed.
    """
    df = records[records["selection"].notna()].copy()
    df["receiver"] = df["receiver"].astype(object).fillna("")
    df["plan_success"] = df["plan_success"].astype(bool)
    exec_ok = (
        df["exec_success"].astype("boolean") if "exec_success" in df else pd.Series(pd.NA, index=df.index)
    )
    df["exec_ok"] = exec_ok.fillna(False).astype(int)
    df["executed"] = exec_ok.notna()
    out = (
        df.groupby(list(GROUP_COLUMNS))
        .agg(
            successes=("plan_success", "sum"),
            exec_successes=("exec_ok", "sum"),
            executed=("executed", "any"),
            n=("plan_success", "count"),
        )
        .reset_index()
    )
    out["successes"] = out["successes"].astype(int)
    out["exec_successes"] = out["exec_successes"].astype("Int64").mask(~out["executed"].astype(bool))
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
        One line per difference, e.g. ``pick_place/pringles/-/goal: 15/20 successes, baseline 18/20``
        or ``... executed: 12/20 successes, baseline 14/20`` (an executed count missing on one side
        reads ``not executed``); a condition × selection present in one table only is a difference
        too.
    """

    def table(counts: pd.DataFrame) -> dict[tuple[str, ...], tuple[int, int | None, int]]:
        out: dict[tuple[str, ...], tuple[int, int | None, int]] = {}
        for row in counts.to_dict("records"):
            receiver, ex = row["receiver"], row.get("exec_successes")
            name = (str(row["task"]), str(row["object"]), "" if pd.isna(receiver) else str(receiver))
            executed = None if ex is None or pd.isna(ex) or ex == "" else int(ex)
            out[(*name, str(row["selection"]))] = (int(row["successes"]), executed, int(row["n"]))
        return out

    def count(k: int | None, n: int, unit: str = "") -> str:
        return "not executed" if k is None else f"{k}/{n}{unit}"

    ours, theirs = table(observed), table(baseline)
    lines = []
    for key in sorted(set(ours) | set(theirs)):
        task, obj, receiver, selection = key
        name = f"{task}/{obj}/{receiver or '-'}/{selection}"
        if key not in theirs:
            lines.append(f"{name}: {ours[key][0]}/{ours[key][2]} successes, not in the baseline")
            continue
        if key not in ours:
            lines.append(f"{name}: in the baseline ({theirs[key][0]}/{theirs[key][2]}), not run")
            continue
        (k, ke, n), (k0, ke0, n0) = ours[key], theirs[key]
        if (k, n) != (k0, n0):
            lines.append(f"{name}: {k}/{n} successes, baseline {k0}/{n0}")
        if ke != ke0:
            lines.append(f"{name} executed: {count(ke, n, ' successes')}, baseline {count(ke0, n0)}")
    return lines


def error_messages(records: pd.DataFrame) -> Sequence[str]:
    """The distinct error messages of a run's error rows (trials that raised)."""
    errors = records.loc[records["failure_reason"].astype(object).fillna("").eq("error"), "error"]
    return sorted({str(e) for e in errors.dropna()})
