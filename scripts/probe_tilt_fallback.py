"""How many `no_ik_tilt` pouring plans a later goal guess of the same grasp would save.

For the first ``--trials`` pouring trials of each poured object into ``--receiver``, every selected
grasp whose plan failed with ``no_ik_tilt`` (no straight IK path tilts the container into the
grasp's first feasible pouring guess) is planned again at each later guess at which it is feasible,
in the ranking's order, until one plans. Prints how many such grasps one of their later guesses
saves and how many guesses were planned. Planning only; the records of a study are not touched.

Run::

    .venv/bin/python scripts/probe_tilt_fallback.py --trials 8 --receiver red_cup
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from graspbench.experiment import StudySettings, TrialKey
from graspbench.experiment.trial import bench, plan_seed, trial_result
from graspbench.metric_arm import first_feasible_pose
from graspbench.robot.ik_srs import psi_grid


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=8)
    ap.add_argument("--receiver", default="red_cup")
    ap.add_argument("--objects", nargs="+", default=["pringles", "white_cup"])
    args = ap.parse_args()
    if args.trials <= 0:
        sys.exit("probe_tilt_fallback: --trials must be positive")
    s = StudySettings(execute=None)
    psi = psi_grid(np.deg2rad(s.metric.psi_step_deg))
    failed = saved = planned = 0
    t0 = time.perf_counter()
    for obj in args.objects:
        for i in range(args.trials):
            key = TrialKey("pour", "pour", obj, args.receiver, i, 0)
            r = trial_result(s, key)
            if r.instance is None or r.ranking is None:
                continue
            b, inst, rank = bench(s, key), r.instance, r.ranking
            seen: set[int] = set()
            for sel in r.selections:
                g = sel.grasp_id
                out0 = sel.outcome
                if out0 is None or out0.failure_reason != "no_ik_tilt" or g is None or g in seen:
                    continue
                seen.add(g)
                failed += 1
                for k in range(int(rank.goal_index[g]) + 1, inst.goal_options.shape[0]):
                    b.world.set_fixture_pose(inst.T_world_fixture)
                    b.world.set_receiver_pose(inst.T_world_receiver)
                    T_k = inst.goal_options[k : k + 1]
                    idx, _ = first_feasible_pose(b.arm, b.checker, T_k, b.T_object_hand[g : g + 1],
                                                 b.preshapes[g : g + 1], psi)  # fmt: skip
                    if idx[0] < 0:
                        continue
                    planned += 1
                    b.world.set_object_pose(inst.T_world_start)
                    q_grasp = rank.start.solutions(g)
                    out = b.planner.plan_task("pour", inst.T_world_start, T_k[0], b.T_object_hand[g],
                                              b.preshapes[g], q_grasp, seed=plan_seed(key, g))  # fmt: skip
                    if out.success:
                        saved += 1
                        break
    print(f"no_ik_tilt grasps: {failed}; saved by a later feasible guess: {saved}; guesses planned: "
          f"{planned}; {time.perf_counter() - t0:.0f} s")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
