"""Cost and yield of the collision pre-filter against MuJoCo's batched check.

For a few objects at their start pose, the arm metric's candidates (IK solutions of every grasp,
ψ every 5°, each at its grasp's preshape) are checked three ways: MuJoCo alone
(``CollisionChecker.free_mask``), the prefilter alone (``CollisionPrefilter.provably_free``), and
the two in sequence (prefilter, then MuJoCo on the rows it leaves unknown), whose answers must
equal MuJoCo's. Random configurations within the joint limits are timed too. Prints µs per
configuration (best of ``--repeat``), the share proven free and the load average.

    .venv/bin/python scripts/bench_prefilter.py [--objects master_chef_can mustard ...] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

import numpy as np

from graspbench import spatial
from graspbench.grasps import generate_grasps
from graspbench.robot.arm import load_arm
from graspbench.robot.ik_srs import psi_grid
from graspbench.world.collision import CollisionChecker
from graspbench.world.prefilter import CollisionPrefilter
from graspbench.world.scene import SceneConfig, World, WorldSpec


def best_us(fn: Callable[[], object], n: int, repeat: int) -> float:
    """Best time of ``repeat`` calls, in µs per configuration."""
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times) / n * 1e6


def both(pf: CollisionPrefilter, checker: CollisionChecker, Q: np.ndarray, H: np.ndarray) -> np.ndarray:
    """The prefilter, then MuJoCo on the rows it leaves unknown: MuJoCo's answers."""
    out = pf.provably_free(Q, H)
    rest = np.nonzero(~out)[0]
    if rest.size:
        out[rest] = checker.free_mask(Q[rest], H[rest] if H.ndim == 2 else H)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    objects = ["master_chef_can", "mustard", "yellow_cone", "green_plushie"]
    ap.add_argument("--objects", nargs="+", default=objects)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    sc = SceneConfig()
    arm = load_arm("lwa4")
    T_start = spatial.make_T(np.eye(3), [0.55, -0.35, sc.table_top_z + sc.clearance])
    print(f"load average at start: {os.getloadavg()[0]:.2f} ({os.cpu_count()} cores)")
    head = f"{'set':28s} {'N':>6s} {'free':>6s} {'proven':>7s} {'MuJoCo':>8s} {'prefilter':>9s}"
    head += f" {'both':>8s} {'ratio':>6s}"
    print(head)
    print("-" * len(head))
    for obj in args.objects:
        w = World(WorldSpec(object=obj))
        w.set_object_pose(T_start)
        grasps = generate_grasps(w.object_model, hand_check=w)
        if not grasps:
            print(f"{obj:28s} (no grasps)")
            continue
        T_oh = np.stack([g.T_object_hand for g in grasps])
        pre = np.stack([g.preshape for g in grasps])
        ik = arm.ik_batch(T_start @ T_oh, psi_grid(np.deg2rad(5.0)))
        gi, ci = np.nonzero(ik.ok)
        lim = w.joint_limits
        rng = np.random.default_rng(0)
        sets = {
            f"{obj} m_a candidates": (ik.q[gi, ci], pre[gi]),
            f"{obj} random": (rng.uniform(lim[:, 0], lim[:, 1], (10_000, 7)), pre[0]),
        }
        for label, (Q, H) in sets.items():
            checker, pf = CollisionChecker(w), CollisionPrefilter(w)
            pf.provably_free(Q[:8], H[:8] if H.ndim == 2 else H)  # build and warm up
            free = checker.free_mask(Q, H)
            proven = pf.provably_free(Q, H)
            assert not np.any(proven & ~free), "a colliding configuration was called free"
            assert np.array_equal(both(pf, checker, Q, H), free)
            n = len(Q)
            t_mj = best_us(lambda: checker.free_mask(Q, H), n, args.repeat)  # noqa: B023 (called at once)
            t_pf = best_us(lambda: pf.provably_free(Q, H), n, args.repeat)  # noqa: B023
            t_both = best_us(lambda: both(pf, checker, Q, H), n, args.repeat)  # noqa: B023
            print(
                f"{label:28s} {n:6d} {free.mean():6.1%} {proven.sum() / max(free.sum(), 1):7.1%}"
                f" {t_mj:7.2f}µ {t_pf:8.2f}µ {t_both:7.2f}µ {t_mj / t_both:5.2f}x"
            )
    print("free: share MuJoCo finds free; proven: share of those the prefilter proves; µ: µs per")
    print("configuration; both: prefilter then MuJoCo on the rest (same answers); ratio: MuJoCo / both")
    print(f"load average at end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
