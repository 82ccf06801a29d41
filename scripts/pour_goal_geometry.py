"""Where each reading of Algorithm 3 puts the poured object's lip: inside the receiver's inner rim or not.

For the first ``--trials`` instances of every pouring condition of the paper and each goal model
(``object``: the object posed to pour, ours; ``hand``: the paper's printed hand frames), every
grasp's goal pose (the first feasible goal guess of the grasp, as the ranking finds it) is measured:
the lowest point of the opening's rim (the lip the content leaves by), its horizontal distance
from the receiver's axis, against the receiver's inner radius. Prints one line per model and
condition: goal poses with the lip inside the inner rim, and the median of (lip radius − inner
radius) [cm] (negative: inside).

Run::

    .venv/bin/python scripts/pour_goal_geometry.py --trials 6
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

import numpy as np

from graspbench.experiment import StudySettings, TrialKey
from graspbench.experiment.trial import bench, draw_instance
from graspbench.tasks.pour import GOAL_MODELS, PourGeometry

POURED = ("pringles", "white_cup", "soft_scrub")
RECEIVERS = ("red_cup", "red_plate", "red_bowl")


def lip_offsets(settings: StudySettings, poured: str, receiver: str, trials: int) -> np.ndarray:
    """(lip radius − inner radius) [m] of every grasp's goal pose over the first trials of a condition."""
    out: list[float] = []
    for i in range(trials):
        key = TrialKey("pour", "pour", poured, receiver, i, 0)
        b = bench(settings, key)
        drawn = draw_instance(settings, key, b)
        if drawn is None:
            continue
        inst, rank, _ = drawn
        w = b.world
        assert w.receiver_model is not None and inst.T_world_receiver is not None
        g = PourGeometry.of(w.object_model, w.receiver_model)
        c = inst.T_world_receiver[:3, 3]
        for gid in np.nonzero(rank.goal_index >= 0)[0]:
            T = rank.T_world_goal[gid]
            rim = g.rim @ T[:3, :3].T + T[:3, 3]
            lip = rim[np.argmin(rim[:, 2])]
            out.append(float(np.linalg.norm(lip[:2] - c[:2])) - g.receiver_inner_radius)
    return np.asarray(out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=6, help="instances per condition")
    args = ap.parse_args()
    if args.trials <= 0:
        sys.exit("pour_goal_geometry: --trials must be positive")
    base = StudySettings(execute=None)
    for model in GOAL_MODELS:
        settings = dataclasses.replace(base, pour=dataclasses.replace(base.pour, goal_model=model))
        for poured in POURED:
            for receiver in RECEIVERS:
                d = lip_offsets(settings, poured, receiver, args.trials)
                inside = int(np.count_nonzero(d < 0))
                median = f"{100 * float(np.median(d)):+.1f} cm" if d.size else "-"
                print(f"{model:6s} {poured:10s} {receiver:9s} lip inside the inner rim: {inside}/{d.size}"
                      f"  median lip radius - inner radius {median}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
