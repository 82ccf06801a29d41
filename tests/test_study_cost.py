"""scripts/study_cost.py: the cost line of a finished run folder."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_cost_line_counts_trials_and_writes_cost_txt(tmp_path: Path) -> None:
    run = tmp_path / "run"
    run.mkdir()
    keys = [
        {
            "task": "pick_place",
            "variant": "on_table",
            "object": "can",
            "receiver": None,
            "trial": t,
            "seed": 0,
        }
        for t in (0, 1, 2, 3)
    ]
    error = [{"selection": "avg", "failure_reason": "error"}]
    done = [{"selection": "avg", "failure_reason": ""}]
    records = [(keys[0], error), *((k, done) for k in keys)]  # trial 0 failed, then was retried: once
    lines = [json.dumps({"key": k, "rows": rows}) for k, rows in records]
    (run / "records.jsonl").write_text("\n".join(lines) + "\n", encoding="utf-8")
    out = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "study_cost.py"), str(run), "--wall", "10", "--workers", "2"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    m = re.match(r"4 trials in 10 s on 2 workers: 5\.00 core-s per trial = ([\d,]+) check-equivalents", out)
    assert m, out
    raw_us = float(re.search(r"one raw check ([\d.]+) µs", out).group(1))  # type: ignore[union-attr]
    assert abs(int(m.group(1).replace(",", "")) - 5e6 / raw_us) <= 1e-3 * 5e6 / raw_us + 1
    assert (run / "cost.txt").read_text(encoding="utf-8").strip() == out.strip()


def test_a_folder_without_records_is_refused_in_one_line(tmp_path: Path) -> None:
    res = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "study_cost.py"), str(tmp_path), "--wall", "1"],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 1
    assert res.stderr.strip().count("\n") == 0 and "records.jsonl" in res.stderr
