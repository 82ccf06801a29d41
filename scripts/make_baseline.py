"""Regenerate the success-rate baseline of the CI regression check.

Runs the fixed-seed regression study (tests/test_regression.py: REGRESSION_KEYS) serially and writes
results/baseline/regression.csv with the success count per condition and selection.

Usage: .venv/bin/python scripts/make_baseline.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from test_regression import BASELINE, regression_frame  # noqa: E402


def main() -> None:
    t0 = time.perf_counter()
    df = regression_frame()
    out = (
        df.groupby(["task", "object", "receiver", "selection"], dropna=False)["success"]
        .agg(successes="sum", n="count")
        .reset_index()
    )
    out["receiver"] = out["receiver"].fillna("")
    BASELINE.parent.mkdir(parents=True, exist_ok=True)
    out.to_csv(BASELINE, index=False)
    print(out.to_string(index=False))
    print(f"wrote {BASELINE} in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    pd.set_option("display.width", 120)
    main()
