"""Benchmark: physics execution on one core — simulated seconds per wall second, cost per trial.

Prints:

1. the machine: cores, load average (other processes share the cores: read the ratios with it);
2. simulated seconds per wall second of the physics scene alone: the arm moving with nothing to
   touch, the can scene, the pouring scene with its content;
3. hand-made executions (IK segments, no planner): the side grasp of master_chef_can lifted,
   held 2 s, put back; white_cup poured into red_cup: simulated / wall seconds, outcome;
4. planned trials (``trial_result`` of the study code): every selection's plan executed in
   physics; per task, simulated seconds per wall second, outcomes, and the cost of execution per
   trial next to the cost of ranking and planning.

Run: ``.venv/bin/python scripts/bench_exec.py [--trials 3] [--cores 1]`` (about a minute).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from collections import Counter
from pathlib import Path

import mujoco
import numpy as np

REPO = Path(__file__).resolve().parent.parent
Q_REF = np.array([0.0, 0.3, 0.0, 1.6, 0.0, 1.2, 0.0])
Z_TABLE = 0.722


def pin_cores(n: int) -> str:
    """Restrict this process to ``n`` cores; returns a description."""
    if hasattr(os, "sched_setaffinity"):
        cpus = sorted(os.sched_getaffinity(0))[: max(1, n)]
        os.sched_setaffinity(0, set(cpus))
        return f"pinned to cpu {','.join(map(str, cpus))}"
    return "not pinned (no sched_setaffinity here)"


def raw_stepping(seconds: float) -> None:
    """Stepping alone (no checks, no Python per step): arm moving free, can scene, pour scene."""
    from graspbench import spatial
    from graspbench.sim.model import build_physics_model, reset
    from graspbench.world.scene import WorldSpec

    print("\n## Raw stepping (mj_step in blocks of one control interval)")
    print(f"{'scene':44s} {'step [µs]':>10s} {'sim s / wall s':>15s}")
    T_obj = spatial.make_T(np.eye(3), [0.60, -0.25, Z_TABLE])
    T_rec = spatial.make_T(np.eye(3), [0.60, -0.45, Z_TABLE])
    cases = (
        ("arm moving, object asleep on the table", WorldSpec("master_chef_can"), None, True),
        ("arm at rest, object awake", WorldSpec("master_chef_can"), None, False),
        (
            "white_cup with 20 particles awake, red_cup",
            WorldSpec("white_cup", receiver="red_cup"),
            T_rec,
            False,
        ),
    )
    for name, world, T_r, move in cases:
        pm = build_physics_model(world)
        m, d = pm.model, pm.data
        reset(pm, Q_REF, np.zeros(6), T_obj, None, T_r)
        mujoco.mj_step(m, d, nstep=round(1.0 / m.opt.timestep))  # settle (and fall asleep)
        if not move:
            m.opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_SLEEP)
        per = round(pm.cfg.time_step_traj / m.opt.timestep)
        n = round(seconds / m.opt.timestep / per)
        t0 = time.perf_counter()
        for k in range(n):
            if move:
                d.ctrl[:7] = Q_REF + 0.3 * np.sin(0.5 * k * per * m.opt.timestep)
            mujoco.mj_step(m, d, nstep=per)
        wall = time.perf_counter() - t0
        sim = n * per * m.opt.timestep
        print(f"{name:44s} {1e6 * wall / (n * per):10.1f} {sim / wall:15.0f}")


def hand_made() -> None:
    """IK-made executions: independent of the planner, the same on every machine."""
    from graspbench import spatial
    from graspbench.grasps import GraspConfig, generate_grasps
    from graspbench.robot.arm import load_arm
    from graspbench.sim.execute import execute
    from graspbench.sim.model import build_physics_model
    from graspbench.sim.scenario import pick_and_lift, pour_over
    from graspbench.world.collision import CollisionChecker
    from graspbench.world.scene import World, WorldSpec

    print("\n## Hand-made executions (IK segments)")
    print(f"{'execution':44s} {'sim [s]':>8s} {'wall [s]':>9s} {'cpu [s]':>8s} {'sim/wall':>9s}  verdict")
    arm = load_arm()
    world = World(WorldSpec("master_chef_can"))
    g = min(
        (g for g in generate_grasps(world.object_model, GraspConfig(), hand_check=world)
         if g.family == "side" and g.T_object_hand[0, 2] > 0.99),
        key=lambda g: abs(g.T_object_hand[2, 3] - 0.07),
    )  # fmt: skip
    T_o = spatial.make_T(np.eye(3), [0.60, -0.25, Z_TABLE])
    sc = pick_and_lift(arm, T_o, g.T_object_hand, g.preshape, Q_REF)
    pm = build_physics_model(WorldSpec("master_chef_can"))
    runs = [("can: lift 10 cm, hold 2 s, put back", pm, sc, {"lift": 2.0})]
    w2 = World(WorldSpec("white_cup", receiver="red_cup"))
    cc = CollisionChecker(w2)
    gc = next(
        g for g in generate_grasps(w2.object_model, GraspConfig(top_grasps=False), hand_check=w2)
        if g.family == "side" and g.T_object_hand[0, 2] > 0.99
    )  # fmt: skip
    T_c = spatial.make_T(np.eye(3), [0.60, -0.20, Z_TABLE])
    T_r = spatial.make_T(np.eye(3), [0.60, -0.40, Z_TABLE])
    w2.set_object_pose(T_c)
    w2.set_receiver_pose(T_r)
    w2.set_hand(gc.preshape)
    obj = w2.object_model
    lip = np.array([0.60, -0.38, Z_TABLE + 0.08 + 0.03 + obj.height])
    sc2 = pour_over(
        arm, T_c, gc.T_object_hand, gc.preshape, Q_REF, lip, [0.0, -obj.radius, obj.height],
        [1.0, 0.0, 0.0], np.deg2rad(-120.0), T_r, free_mask=cc.free_mask,
    )  # fmt: skip
    runs.append(("white_cup poured into red_cup (20 particles)", build_physics_model(w2.spec), sc2, {}))
    for name, model, s, dwell in runs:
        execute(
            model,
            s.segments,
            s.task,
            s.T_world_start,
            s.T_world_goal,
            s.T_object_hand,
            s.preshape,
            T_world_receiver=s.T_world_receiver,
            dwell_s=dwell,
        )  # fmt: skip  (warm-up)
        c0 = time.process_time()
        ex = execute(model, s.segments, s.task, s.T_world_start, s.T_world_goal, s.T_object_hand, s.preshape,
                     T_world_receiver=s.T_world_receiver, dwell_s=dwell)  # fmt: skip
        cpu = time.process_time() - c0
        verdict = "success" if ex.success else ex.failure_reason
        print(f"{name:44s} {ex.exec_sim_s:8.1f} {ex.exec_wall_s:9.2f} {cpu:8.2f} "
              f"{ex.exec_sim_s / ex.exec_wall_s:9.0f}  {verdict}")  # fmt: skip


def planned(trials: int) -> None:
    """Planned trials of the study code, every selection's plan executed in physics."""
    from graspbench.experiment.key import TrialKey
    from graspbench.experiment.settings import StudySettings
    from graspbench.experiment.trial import trial_result
    from graspbench.sim.execute import execute
    from graspbench.sim.model import build_physics_model
    from graspbench.tasks.pick_place import FIXTURE_OF_VARIANT
    from graspbench.world.scene import WorldSpec

    settings = StudySettings()
    print("\n## Planned trials, every selection's plan executed")
    header = (f"{'task':28s} {'plans':>5s} {'sim [s]':>8s} {'wall [s]':>8s} {'sim/wall':>8s} "
              f"{'rank/trial':>10s} {'plan/trial':>10s} {'exec/trial':>10s}  verdicts")  # fmt: skip
    print(header)
    for task, variant, obj, rec in (
        ("pick_place", "on_table", "master_chef_can", None),
        ("pour", "pour", "white_cup", "red_cup"),
    ):
        pm = None
        sim = wall = rank = plan = 0.0
        n_plans = 0
        verdicts: Counter[str] = Counter()
        for trial in range(trials):
            key = TrialKey(task=task, variant=variant, object=obj, receiver=rec, trial=trial, seed=0)
            t0 = time.perf_counter()
            res = trial_result(settings, key)
            t_trial = time.perf_counter() - t0
            done: set[int] = set()
            plan_t = 0.0
            for sel in res.selections:
                if sel.outcome is None or sel.grasp_id is None or sel.grasp_id in done:
                    continue
                done.add(sel.grasp_id)
                plan_t += sel.outcome.plan_time_s
                if not sel.outcome.success or sel.state is None:
                    continue
                st = sel.state
                if pm is None:
                    fixture = FIXTURE_OF_VARIANT[variant] if task == "pick_place" else "none"
                    pm = build_physics_model(WorldSpec(obj, fixture=fixture, receiver=rec))
                ex = execute(pm, sel.outcome.segments, task, st.T_world_start, st.T_world_goal,
                             st.T_object_hand, st.preshape, T_world_fixture=st.T_world_fixture,
                             T_world_receiver=st.T_world_receiver)  # fmt: skip
                sim += ex.exec_sim_s
                wall += ex.exec_wall_s
                n_plans += 1
                verdicts["success" if ex.success else ex.failure_reason] += 1
            plan += plan_t
            rank += max(t_trial - plan_t, 0.0)
        name = f"{task} {obj}" + (f" -> {rec}" if rec else "")
        ratio = sim / wall if wall else float("nan")
        print(f"{name:28s} {n_plans:5d} {sim:8.1f} {wall:8.2f} {ratio:8.0f} {rank / trials:10.2f} "
              f"{plan / trials:10.2f} {wall / trials:10.2f}  {dict(verdicts)}")  # fmt: skip
    print("rank/trial: the trial's wall time outside planning (sampling, m_a, goal guesses); plan/trial: "
          "plan_time_s of its distinct grasps; exec/trial: physics of its successful plans [s].")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=3, help="planned trials per task")
    ap.add_argument("--cores", type=int, default=1, help="cores to pin the process to")
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds of the raw stepping cases")
    args = ap.parse_args()
    sys.path.insert(0, str(REPO))
    pinned = pin_cores(args.cores)
    print(f"# bench_exec: MuJoCo {mujoco.__version__}, Python {platform.python_version()}, "
          f"{os.cpu_count()} cores, {pinned}, load average {os.getloadavg()[0]:.2f}")  # fmt: skip
    from graspbench.sim.config import ExecConfig

    c = ExecConfig()
    print(f"timestep {c.timestep} s, control interval {c.time_step_traj} s, {c.solver} solver "
          f"({c.iterations} it.), {c.cone} cones, impratio {c.impratio}, {c.n_particles} particles of "
          f"r = {c.particle_radius} m")  # fmt: skip
    raw_stepping(args.seconds)
    hand_made()
    planned(args.trials)
    print(f"\nload average at the end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
