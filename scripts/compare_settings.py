"""A change of a planning or metric setting as an experiment: both settings on the same trials.

Runs the main job's studies twice on the same trial keys — once with the ``--a`` overrides (the
current default, usually none) and once with the ``--b`` overrides (the candidate) — and prints,
side by side, per task, object and selection: success with its Wilson 95 % interval, the mean
hand displacement and plan time over successful trials, the mean collision checks of a plan;
then every claim of the paper (``graspbench.report.claims``) under both settings. It ends with
the rule of the performance issue: the candidate may become the default only if every claim
keeps its verdict and every success rate of B lies within A's Wilson interval; when every claim
reads NOT ENOUGH DATA under both settings it says there is not enough data to decide.

Both runs keep their records under ``--out`` (``a/`` and ``b/``, resumable); the comparison
is written to ``--out/comparison.md`` as well.

Run, e.g.::

    .venv/bin/python scripts/compare_settings.py --trials 50 --b planner.max_checks=20000 \\
        --out results/ablation_max_checks

Planning only (``execute=none``) unless the overrides choose ``execute=...``. ``--verdict executed``
judges both by the physics verdict (``exec_success``) instead of the planned one: the comparison of
an execution setting, e.g. against the committed study, whose trials the current code reproduces::

    .venv/bin/python scripts/compare_settings.py --verdict executed --a-records results/paper \
        --b-records runs/ablation_particles_10 --out results/ablation_particles_10

Two studies already run (their record folders, e.g. committed results) are compared without
running anything, on the trials both hold::

    .venv/bin/python scripts/compare_settings.py --a-records results/paper \
        --b-records results/ablation_pour_hand_goal --out results/ablation_pour_hand_goal
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from check_records import run_records  # scripts/ is on the path when run as a script

from graspbench.errors import GraspbenchError
from graspbench.experiment.store import read_records
from graspbench.report.ablation import common_trials
from graspbench.report.claims import Claim, claims, verdict
from graspbench.report.formats import frame_markdown
from graspbench.report.records import PAIR_KEYS, VERDICTS
from graspbench.report.stats import wilson_interval


def run(name: str, trials: int, workers: int, overrides: list[str], out: Path) -> tuple[pd.DataFrame, float]:
    """Run the main job's studies with ``overrides`` into ``out/name``; its records and wall time."""
    t0 = time.perf_counter()
    records = run_records(trials, workers, [f"name=compare_{name}", *overrides], out / name)
    return records, time.perf_counter() - t0


TRIAL_KEY = list(PAIR_KEYS)


def side_by_side(a: pd.DataFrame, b: pd.DataFrame, success: str = "plan_success") -> tuple[pd.DataFrame, int]:
    """Per condition and selection, both settings' figures; and how many B rates leave A's interval.

    ``success``: the record column judged (``plan_success`` or ``exec_success``).
    """
    keys = ["task", "object", "receiver", "selection"]
    rows, outside = [], 0
    for (task, obj, rec, sel), ga in a.fillna({"receiver": ""}).groupby(keys, sort=True):
        gb = b.fillna({"receiver": ""})
        gb = gb[(gb.task == task) & (gb.object == obj) & (gb.receiver == rec) & (gb.selection == sel)]
        row = {"task": task, "object": obj, "receiver": rec, "selection": sel}
        for tag, g in (("A", ga), ("B", gb)):
            ok = g[success].fillna(False).astype(bool)
            n, k = len(g), int(ok.sum())
            lo, hi = wilson_interval(k, n)
            row[f"{tag} success"] = f"{k / n:.0%} [{float(lo):.0%}-{float(hi):.0%}]" if n else "-"
            row[f"{tag} disp m"] = float(g.loc[ok, "hand_disp_m"].mean()) if k else np.nan
            row[f"{tag} plan s"] = float(g.loc[ok, "plan_time_s"].mean()) if k else np.nan
            row[f"{tag} checks"] = float(g["n_checks"].mean())
            row[f"_{tag}"] = (k, n, float(lo), float(hi))
        (kb, nb, _, _), (_, _, lo_a, hi_a) = row["_B"], row["_A"]
        inside = nb == 0 or lo_a - 1e-12 <= kb / nb <= hi_a + 1e-12
        outside += not inside
        row["B in A's interval"] = "yes" if inside else "NO"
        rows.append(row)
    table = pd.DataFrame(rows).drop(columns=["_A", "_B"])
    return table, outside


def markdown(table: pd.DataFrame) -> str:
    """A plain markdown table (floats with 3 decimals)."""
    return frame_markdown(table)


def conclusion(ca: Sequence[Claim], cb: Sequence[Claim], outside: int, n_rates: int) -> str:
    """The comparison's last sentence: whether B may become the default.

    B may only if every claim keeps its verdict and no success rate of B leaves A's Wilson interval.
    When no claim could be decided under either setting (every one NOT ENOUGH DATA: too few paired
    trials), nothing is known of the claims, and the sentence says so instead of a verdict.

    Args:
        ca: The claims under setting A.
        cb: The same claims under setting B, in the same order.
        outside: Success rates of B outside A's Wilson interval.
        n_rates: Success rates compared.
    """
    changed = sum(verdict(x) != verdict(y) for x, y in zip(ca, cb, strict=True))
    rates = f"success rates of B outside A's Wilson interval: {outside} of {n_rates}"
    if all(x.supported is None for x in (*ca, *cb)):
        return (
            f"Every claim reads NOT ENOUGH DATA under both settings; {rates}. Not enough data to decide "
            "on B as the default: run more trials per condition (--trials)."
        )
    may = "may" if changed == 0 and outside == 0 else "may not"
    return f"Claims with a changed verdict: {changed}; {rates}. B {may} become the default."


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=50, help="trials per condition (the same keys for A and B)")
    ap.add_argument("--workers", type=int, default=0, help="worker processes (0: all cores)")
    ap.add_argument("--a", nargs="*", default=[], help="overrides of setting A (default: the defaults)")
    ap.add_argument("--b", nargs="+", default=[], help="overrides of setting B (the candidate)")
    ap.add_argument("--a-records", type=Path, help="records of A, already run (then nothing is run)")
    ap.add_argument("--b-records", type=Path, help="records of B, already run")
    ap.add_argument("--out", type=Path, required=True, help="folder for both runs and comparison.md")
    ap.add_argument("--verdict", default="planned", help=f"success judged: {' or '.join(VERDICTS)}")
    args = ap.parse_args(argv)
    if args.verdict not in VERDICTS:
        sys.exit(f"compare_settings: unknown --verdict {args.verdict!r}; valid: {', '.join(VERDICTS)}")
    if args.trials <= 0:
        sys.exit("compare_settings: --trials must be positive")
    given = (args.a_records is not None) + (args.b_records is not None)
    if given == 1 or (given == 0 and not args.b):
        sys.exit("compare_settings: give --b overrides to run, or both --a-records and --b-records")
    args.out.mkdir(parents=True, exist_ok=True)
    if given:
        try:
            a, b = common_trials(read_records(args.a_records), read_records(args.b_records))
        except GraspbenchError as e:
            sys.exit(f"compare_settings: {e}")
        if a.empty:
            sys.exit("compare_settings: the two record folders share no trial")
        args.a, args.b = [str(args.a_records)], [str(args.b_records)]
        args.trials = int(a.groupby(TRIAL_KEY[:4], dropna=False)["trial"].nunique().min())
        wall_a = wall_b = float("nan")
    else:
        a, wall_a = run("a", args.trials, args.workers, args.a, args.out.resolve())
        b, wall_b = run("b", args.trials, args.workers, args.b, args.out.resolve())
    column = VERDICTS[args.verdict]
    for tag, df in (("A", a), ("B", b)):
        if column not in df.columns or df[column].isna().all():
            sys.exit(f"compare_settings: the records of {tag} have no {args.verdict} verdict ({column})")
    table, outside = side_by_side(a, b, column)
    ca, cb = claims(a, verdict=args.verdict), claims(b, verdict=args.verdict)
    ratio = b["n_checks"].mean() / a["n_checks"].mean()
    lines = [
        f"# Setting comparison: A = {' '.join(args.a) or '(defaults)'}; B = {' '.join(args.b)}",
        "",
        f"{args.trials} trials per condition, the same keys for both; {args.verdict} success. "
        + (f"Wall time A {wall_a:.0f} s, B {wall_b:.0f} s; " if not given else "Records read, not run; ")
        + f"mean checks per plan A {a['n_checks'].mean():.0f}, B {b['n_checks'].mean():.0f} "
        f"(B/A {ratio:.2f}).",
        "",
        markdown(table),
        "",
        "| claim | A | B | same |",
        "|:--|:--|:--|:--|",
    ]
    for x, y in zip(ca, cb, strict=True):
        same = verdict(x) == verdict(y)
        lines.append(f"| {x.key}: {x.text} | {verdict(x)} | {verdict(y)} | {'yes' if same else 'NO'} |")
    lines += ["", conclusion(ca, cb, outside, len(table))]
    text = "\n".join(lines) + "\n"
    (args.out / "comparison.md").write_text(text, encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
