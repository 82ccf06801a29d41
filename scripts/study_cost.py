"""The cost of a finished study run: wall time, core-seconds per trial and check-equivalents.

Called by ``scripts/run_paper.sh`` after the main job, with the job's wall time; prints one line
and writes it to ``cost.txt`` in the run folder::

    3750 trials in 5400 s on 2 workers: 2.88 core-s per trial = 450,000 check-equivalents
    (one raw check 6.40 µs on the master_chef_can task model; load average 2.1)

Check-equivalents: core-seconds per trial divided by the cost of one raw collision check
(``mj_kinematics`` + ``mj_collision``) measured here and now, so that machines and load cancel.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from bench_trial import raw_check_us  # scripts/ is on the path when run as a script


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", type=Path, help="the study's run folder (records.jsonl)")
    ap.add_argument("--wall", type=float, required=True, help="the job's wall time [s]")
    ap.add_argument("--workers", type=int, default=0, help="worker processes (0: all cores)")
    args = ap.parse_args()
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
