"""Benchmark: how the cost of ranking grows with the candidate grasps, the ψ grid and the goal guesses.

For a fixed set of drawn instances (pick-and-place of pringles on the table: m_a at the start
over all candidate grasps, then Algorithm 1's goal guesses for the grasps feasible there), the
ranking (:func:`graspbench.experiment.trial.rank_instance`) is timed on one core while one factor
changes at a time:

- the number of candidate grasps (every k-th grasp of the object's candidates),
- the ψ grid of m_a (``metric.psi_step_deg``, with the existence grid at twice the step),
- the number of goal guesses (the first N options of each instance, in their order).

Every figure is printed in milliseconds of CPU and in check-equivalents (CPU time divided by
the cost of one raw check, ``mj_kinematics`` + ``mj_collision`` on the same model, measured in
the same run), with the MuJoCo checks run, so that machines and load cancel; a least-squares
line through the grasp counts gives the cost per grasp.

Run: ``.venv/bin/python scripts/bench_scaling.py [--instances 8] [--cores 1]`` (about a minute).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from typing import Any

import numpy as np
from bench_trial import pin_cores, raw_check_us  # scripts/ is on the path when run as a script


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instances", type=int, default=8, help="drawn instances ranked per setting")
    ap.add_argument("--cores", type=int, default=1, help="cores to pin the process to")
    args = ap.parse_args()
    if args.instances <= 0:
        sys.exit("--instances must be positive")
    pinned = pin_cores(args.cores)

    from graspbench.experiment.key import TrialKey
    from graspbench.experiment.settings import StudySettings
    from graspbench.experiment.trial import bench, rank_instance, sample_task, trial_rng

    settings = StudySettings(execute=None)
    key0 = TrialKey("pick_place", "on_table", "pringles", None, 0, 0)
    b = bench(settings, key0)
    raw_us = raw_check_us(b.world)
    instances = []
    trial = 0
    while len(instances) < args.instances:
        key = dataclasses.replace(key0, trial=trial)
        drawn = sample_task(settings, key, b, trial_rng(key))
        trial += 1
        if drawn is not None and rank_instance(settings, b, drawn) is not None:
            instances.append(drawn)

    def run(bb: Any, s: StudySettings, options: int | None = None) -> tuple[float, float]:
        """CPU [ms] and MuJoCo checks per instance of ranking every instance (best of 2)."""
        best = (np.inf, 0.0)
        for _ in range(2):
            m0 = bb.checker.n_mujoco
            c0 = time.process_time()
            for inst in instances:
                use = (
                    inst
                    if options is None
                    else dataclasses.replace(inst, goal_options=inst.goal_options[:options])
                )
                rank_instance(s, bb, use)
            cpu = 1e3 * (time.process_time() - c0) / len(instances)
            best = min(best, (cpu, (bb.checker.n_mujoco - m0) / len(instances)))
        return best

    def line(label: str, cpu: float, checks: float) -> None:
        print(f"{label:<28}{cpu:>10.1f}{1e3 * cpu / raw_us:>10.0f}{checks:>10.0f}")

    print(f"cores {os.cpu_count()} present, {pinned}; load average {os.getloadavg()[0]:.2f} (1 min)")
    print(f"one raw check: {raw_us:.2f} µs CPU; {len(instances)} instances of pringles on the table")
    head = f"{'setting':<28}{'CPU [ms]':>10}{'eq':>10}{'MuJoCo':>10}"

    print("\n== candidate grasps (every k-th), ψ step 10°, all goal guesses")
    print(head)
    G = len(b.grasps)
    xs, ys = [], []
    for k in (8, 4, 2, 1):
        idx = np.arange(0, G, k)
        bb = dataclasses.replace(
            b,
            grasps=tuple(b.grasps[i] for i in idx),
            T_object_hand=b.T_object_hand[idx],
            preshapes=b.preshapes[idx],
            m_g=b.m_g[idx],
        )
        cpu, checks = run(bb, settings)
        line(f"{idx.size} grasps", cpu, checks)
        xs.append(idx.size)
        ys.append(cpu)
    slope, icpt = np.polyfit(xs, ys, 1)
    print(
        f"least squares: {icpt:.1f} ms + {slope:.2f} ms per grasp ({1e3 * slope / raw_us:.0f} eq per grasp)"
    )

    print(f"\n== ψ step of m_a (existence grid at twice the step), {G} grasps")
    print(head)
    for step in (20.0, 10.0, 5.0):
        metric = dataclasses.replace(settings.metric, psi_step_deg=step, exist_psi_step_deg=2 * step)
        cpu, checks = run(b, dataclasses.replace(settings, metric=metric))
        line(f"psi step {step:g}°", cpu, checks)

    print(f"\n== goal guesses (the first N options), {G} grasps")
    print(head)
    n_opt = min(len(inst.goal_options) for inst in instances)
    for n in sorted({max(1, n_opt // 8), max(1, n_opt // 4), max(1, n_opt // 2), n_opt}):
        cpu, checks = run(b, settings, options=n)
        line(f"{n} options", cpu, checks)


if __name__ == "__main__":
    main()
