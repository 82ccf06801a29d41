"""Rewrite the success-count baseline of the CI regression check after an intended change.

Runs the fixed-seed regression study (:mod:`graspbench.experiment.regression`; the conditions of
``EXECUTED_CONDITIONS`` executed in physics), prints how its planned and executed success counts
differ from the committed ``results/baseline/regression.csv``, and writes the new counts there.
Commit the file together with the change that moved the counts.

Usage: .venv/bin/python scripts/make_baseline.py [--workers N]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import pandas as pd

from graspbench.experiment.regression import (
    BASELINE_PATH,
    count_differences,
    error_messages,
    regression_records,
    success_counts,
)

BASELINE = Path(__file__).resolve().parents[1] / BASELINE_PATH


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=0, help="worker processes (0: one per CPU)")
    args = ap.parse_args()
    t0 = time.perf_counter()
    records = regression_records(workers=args.workers, execute=True)
    errors = error_messages(records)
    if errors:
        raise SystemExit(f"make_baseline: trials raised, baseline not written: {'; '.join(errors)}")
    counts = success_counts(records)
    if BASELINE.is_file():
        old = pd.read_csv(BASELINE, keep_default_na=False, dtype={"receiver": str})
        changes = count_differences(counts, old)
        print("changes from the committed baseline:" if changes else "same counts as the committed baseline")
        for line in changes:
            print(f"  {line}")
    BASELINE.parent.mkdir(parents=True, exist_ok=True)
    counts.to_csv(BASELINE, index=False)
    print(counts.to_string(index=False))
    print(f"wrote {BASELINE} in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    pd.set_option("display.width", 120)
    main()
