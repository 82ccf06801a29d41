"""CI regression check on success rates: a fixed-seed small study against a committed baseline.

The study (20 trials each of one pick-and-place and one pouring condition, all selection rules)
is rerun and every selection's success count is compared with ``results/baseline/regression.csv``
by a one-sided exact binomial test at alpha = 0.01: a real drop fails, noise does not. Regenerate
the baseline with ``scripts/make_baseline.py`` after an intended change of behaviour.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from graspbench.experiment.runner import TrialKey
from graspbench.experiment.trial import StudySettings, run_trial
from graspbench.report.stats import binomial_regression_check

BASELINE = Path(__file__).resolve().parents[1] / "results" / "baseline" / "regression.csv"
N_TRIALS = 20
SEED = 7
CONDITIONS = (
    ("pick_place", "on_table", "pringles", None),
    ("pour", "pour", "soft_scrub", "red_cup"),
)
REGRESSION_KEYS = tuple(
    TrialKey(task, variant, obj, rec, i, SEED)
    for task, variant, obj, rec in CONDITIONS
    for i in range(N_TRIALS)
)


def regression_frame() -> pd.DataFrame:
    """The records of the regression study (serial, default settings)."""
    settings = StudySettings()
    rows = [row for key in REGRESSION_KEYS for row in run_trial(settings, key)]
    return pd.DataFrame(rows)


@pytest.fixture(scope="module")
def observed() -> pd.DataFrame:
    df = regression_frame()
    df["receiver"] = df["receiver"].fillna("")
    return (
        df.groupby(["task", "object", "receiver", "selection"])["success"].agg(["sum", "count"]).reset_index()
    )


def test_baseline_covers_the_study(observed: pd.DataFrame) -> None:
    base = pd.read_csv(BASELINE, keep_default_na=False)
    assert len(base) == len(observed) == len(CONDITIONS) * 5
    assert set(base["n"]) == {N_TRIALS}


def test_success_rates_have_not_dropped(observed: pd.DataFrame) -> None:
    base = pd.read_csv(BASELINE, keep_default_na=False)
    merged = observed.merge(base, on=["task", "object", "receiver", "selection"], how="inner")
    assert len(merged) == len(base)
    drops = []
    for r in merged.itertuples():
        rate = r.successes / r.n
        if not binomial_regression_check(int(r.sum), int(r.count), rate, alpha=0.01):
            name = f"{r.task}/{r.object}/{r.receiver}/{r.selection}"
            drops.append(f"{name}: {r.sum}/{r.count} vs baseline {r.successes}/{r.n}")
    assert not drops, "success dropped significantly: " + "; ".join(drops)


def test_regression_check_detects_a_real_drop() -> None:
    base = pd.read_csv(BASELINE, keep_default_na=False)
    best = base.sort_values("successes").iloc[-1]
    rate = best.successes / best.n
    assert rate > 0.5
    # Half the baseline successes is a drop the check must flag.
    assert not binomial_regression_check(int(best.successes) // 2, int(best.n), rate, alpha=0.01)
