"""The cost of a finished study run: wall time, core-seconds per trial and check-equivalents.

Called by ``scripts/run_paper.sh`` after the main job, with the job's wall time; prints one line
and writes it to ``cost.txt`` in the run folder::

    3750 trials in 5400 s on 2 workers: 2.88 core-s per trial = 450,000 check-equivalents
    (one raw check 6.40 µs on the master_chef_can task model; load average 2.1)

Check-equivalents: core-seconds per trial divided by the cost of one raw collision check
(``mj_kinematics`` + ``mj_collision``) measured here and now, so that machines and load cancel.

With ``--split`` (no ``--wall`` needed) it reads the records of a run or results folder instead and
prints where a worker's time went, per task, from the records' own clocks: ranking (m_a and the
goal guesses, once per trial), planning (once per distinct grasp: selections that chose the same
grasp share its plan) and physics execution (once per distinct executed grasp)::

    .venv/bin/python scripts/study_cost.py results/paper --split
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import pandas as pd
from bench_trial import raw_check_us  # scripts/ is on the path when run as a script

TRIAL = ["task", "variant", "object", "receiver", "trial", "seed"]


def split(records: pd.DataFrame) -> pd.DataFrame:
    """Worker-seconds per trial by task and stage, from the records' clocks.

    Args:
        records: One row per trial × selection (``rank_time_s``, ``grasp_id``, ``plan_time_s``,
            and ``exec_wall_s`` where executed).

    Returns:
        One row per task (and ``all``): trials, ranking, planning, execution and total [s per
        trial], and the total worker-hours of the records.
    """
    df = records.fillna({"receiver": ""})
    per_trial = df.groupby(TRIAL, sort=False)
    rank = per_trial["rank_time_s"].max()
    grasps = df[df["grasp_id"] >= 0].drop_duplicates([*TRIAL, "grasp_id"])
    plan = grasps.groupby(TRIAL, sort=False)["plan_time_s"].sum()
    if "exec_wall_s" in grasps.columns:
        execute = grasps.groupby(TRIAL, sort=False)["exec_wall_s"].sum(min_count=1).fillna(0.0)
    else:
        execute = plan * 0.0
    cost = pd.DataFrame({"ranking": rank, "planning": plan, "execution": execute}).fillna(0.0)
    cost["total"] = cost.sum(axis=1)
    rows = []
    for task, g in [*cost.groupby(level="task", sort=False), ("all", cost)]:
        rows.append({"task": task, "trials": len(g), **g.mean().round(3).to_dict(),
                     "worker_h": round(float(g["total"].sum()) / 3600.0, 2)})  # fmt: skip
    return pd.DataFrame(rows).set_index("task")


def print_split(folder: Path) -> int:
    """Print :func:`split` of the records in ``folder`` (one line on an unreadable folder)."""
    from graspbench.errors import GraspbenchError
    from graspbench.experiment.store import read_records

    try:
        records = read_records(folder)
    except GraspbenchError as e:
        print(f"study_cost: {e}", file=sys.stderr)
        return 1
    table = split(records)
    print(f"worker-seconds per trial, from the records' clocks ({folder}):")
    print(table.to_string())
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", type=Path, help="the study's run folder (records.jsonl)")
    ap.add_argument("--wall", type=float, help="the job's wall time [s]")
    ap.add_argument("--workers", type=int, default=0, help="worker processes (0: all cores)")
    ap.add_argument("--split", action="store_true", help="where a worker's time went, from the records")
    args = ap.parse_args()
    if args.split:
        return print_split(args.run_dir)
    if args.wall is None:
        print(
            "study_cost: give the job's --wall time, or --split to read the records' clocks", file=sys.stderr
        )
        return 1
    if not (args.run_dir / "records.jsonl").is_file():
        print(f"study_cost: no records.jsonl in {args.run_dir}", file=sys.stderr)
        return 1
    from graspbench.experiment.store import RecordStore

    n_trials = len(RecordStore(args.run_dir, read_only=True))  # each trial once, retries included
    from graspbench.world.scene import World, WorldSpec

    workers = args.workers or os.cpu_count() or 1
    raw = raw_check_us(World(WorldSpec("master_chef_can")))
    per_trial = args.wall * workers / max(n_trials, 1)
    line = (
        f"{n_trials} trials in {args.wall:.0f} s on {workers} workers: {per_trial:.2f} core-s per trial = "
        f"{1e6 * per_trial / raw:,.0f} check-equivalents (one raw check {raw:.2f} µs on the master_chef_can "
        f"task model; load average {os.getloadavg()[0]:.1f})"
    )
    print(line)
    (args.run_dir / "cost.txt").write_text(line + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
