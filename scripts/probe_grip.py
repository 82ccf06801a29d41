"""Where a held object's drift in the hand comes from: the grip, phase by phase, under execution settings.

Plans the first ``--trials`` trials of each ``--object``'s task on ``--robot`` (planning only, every
selection's distinct successful plan; ``--plans FILE`` keeps them for the next run), executes each
plan under the robot's execution settings (its joint limits, gripper force and put-down, as a study
takes them; ``--base`` overrides some) and reports, per plan: the verdict; the drift in the hand
(``slip_m``, the judged quantity, measured at the object frame's origin, its bottom) reached by the
end of each phase it is judged in (lift, transport, pour, carry, home); the largest drift of the
object's point that lay at the grasp site when the hand closed; the summed normal and tangential
force of the hand's contacts on the object, the share of them sliding (tangential force at the
friction cone's edge) and the normal force of each finger or jaw while held; the hand's actuators at
their force limit; the held object's largest push on the environment and, in a put-down, its first
touch on the table. Then, over all plans: the drift at each phase's end resolved along gravity,
along the hand's axes (x closing, z approach) and as a turn about them, per verdict; the put-downs
at the first touch (the hand's speed, its height above the plan's end of the put-down, how far the
object sits lower in the hand than at closing, the largest push), for the put-downs that press too
hard and the others. Then executes the same plans under each ``--setting`` (``key=value`` items,
values read as YAML, separated by spaces: one setting per argument) and prints, per setting, the
drift's median, how many plans drift past the threshold and how many within ±20 % of it, and the
verdicts.

Run, e.g. (results/ablation_soft_scrub_slip/, results/ablation_panda_grip/)::

    .venv/bin/python scripts/probe_grip.py --object soft_scrub --trials 8 --slip-mm 5 15 \\
        --setting noslip_iterations=10 --setting impratio=30 --setting pad_friction=[1.0,0.01,0.0001] \\
        --setting "finger_torque_proximal=3.15 finger_torque_distal=2.1"
    .venv/bin/python scripts/probe_grip.py --robot panda --goal-set false --task pick_place \\
        --variant on_table --object pringles sun_maid --trials 20 --setting place_stop=false
"""

from __future__ import annotations

import argparse
import pickle
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any, NoReturn

import mujoco
import numpy as np

from graspbench.errors import ConfigError, GraspbenchError
from graspbench.experiment import StudySettings, TrialKey
from graspbench.experiment.trial import bench, execute_plan, trial_result
from graspbench.planning.config import PlannerConfig
from graspbench.sim.config import ExecConfig, exec_overrides
from graspbench.sim.execute import Execution
from graspbench.sim.model import PhysicsModel, build_physics_model

_HELD = ("lift", "transport", "pour", "carry", "home")  # where the drift is judged (sim.execute)


def _fail(message: str) -> NoReturn:
    """One line ``probe_grip: error: ...`` on stderr, exit status 2 (before anything runs)."""
    print(f"probe_grip: error: {message}", file=sys.stderr)
    raise SystemExit(2)


def parse_setting(text: str) -> dict[str, Any]:
    """``key=value key=value`` (values read as YAML) as ExecConfig overrides; one-line error if bad."""
    try:
        return exec_overrides(text.split())
    except ConfigError as e:
        _fail(f"--setting: {e}")


def _plans(
    settings: StudySettings, task: str, variant: str, obj: str, receivers: list[str | None], trials: int
) -> list[Any]:
    """``(key, outcome, state)`` of every distinct successful plan of the trials (planning only)."""
    out = []
    for rec in receivers:
        for trial in range(trials):
            key = TrialKey(task=task, variant=variant, object=obj, receiver=rec, trial=trial, seed=0)
            done: set[int] = set()
            for s in trial_result(settings, key).selections:
                if s.outcome is None or s.grasp_id is None or s.grasp_id in done or not s.outcome.success:
                    continue
                done.add(s.grasp_id)
                out.append((key, s.outcome, s.state))
    return out


class _Grip:
    """Recorder, per tick, of the object's place in the hand, the hand's contact forces on it, the
    hand's actuators against their force limits and the held object's push on the environment."""

    def __init__(self, pm: PhysicsModel) -> None:
        self.pm = pm
        m = pm.model
        self.robot = np.zeros(m.ngeom, dtype=bool)
        self.robot[pm.robot_geoms] = True
        self.env = np.zeros(m.ngeom, dtype=bool)
        self.env[pm.env_geoms] = True
        self.finger_of = np.full(m.ngeom, -1)
        for k, geoms in enumerate(pm.finger_geoms):
            self.finger_of[geoms] = k
        self.acts = list(pm.hand_ctrl)
        self.names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or str(a) for a in self.acts]
        self.limits = np.abs(m.actuator_forcerange[self.acts, 1])
        self.ticks: list[np.ndarray] = []
        self._f = np.zeros(6)

    def __call__(self, d: mujoco.MjData) -> None:
        m, b, site = self.pm.model, self.pm.object_body, self.pm.grasp_site
        R_hand = d.site_xmat[site].reshape(3, 3)
        p_hand = R_hand.T @ (d.xpos[b] - d.site_xpos[site])
        R_obj = R_hand.T @ d.xmat[b].reshape(3, 3)
        n = t = env = 0.0
        per_finger = np.zeros(len(self.pm.finger_geoms))
        sliding = touching = 0
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            if b not in (m.geom_bodyid[g1], m.geom_bodyid[g2]):
                continue
            other = g2 if m.geom_bodyid[g1] == b else g1
            mujoco.mj_contactForce(m, d, i, self._f)
            if self.env[other]:
                env += float(self._f[0])
            if not self.robot[other]:
                continue
            tangential = float(np.hypot(self._f[1], self._f[2]))
            n, t = n + float(self._f[0]), t + tangential
            if self.finger_of[other] >= 0:
                per_finger[self.finger_of[other]] += float(self._f[0])
            touching += 1
            sliding += tangential >= 0.98 * float(c.friction[0]) * float(self._f[0]) > 0.0
        share = sliding / touching if touching else np.nan
        torque = np.abs(d.actuator_force[self.acts]) / self.limits
        self.ticks.append(
            np.concatenate(
                [
                    [d.time],
                    p_hand,
                    R_obj.ravel(),
                    R_hand.ravel(),
                    [n, t, share, env],
                    per_finger,
                    torque,
                    d.site_xpos[site],
                ]
            )
        )

    def columns(self) -> dict[str, slice]:
        """Where each quantity sits in a tick row."""
        nf, na = len(self.pm.finger_geoms), len(self.acts)
        return {
            "t": slice(0, 1), "p": slice(1, 4), "R": slice(4, 13), "Rh": slice(13, 22), "n": slice(22, 23),
            "f": slice(23, 24), "share": slice(24, 25), "env": slice(25, 26), "fingers": slice(26, 26 + nf),
            "acts": slice(26 + nf, 26 + nf + na), "site": slice(26 + nf + na, 29 + nf + na),
        }  # fmt: skip


def _phase_ends(ex: Execution) -> dict[str, float]:
    """Simulated time [s] at which each phase (its last occurrence) ended."""
    t0, ends = 0.0, {}
    for p in ex.phases:
        t0 += p.sim_s
        ends[p.name] = t0
    return ends


def _rotvec(R: np.ndarray) -> np.ndarray:
    """Rotation vector [rad] of a rotation matrix."""
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R).ravel())
    v = np.zeros(3)
    mujoco.mju_quat2Vel(v, q, 1.0)
    return v


def _planned_site_z(pm: PhysicsModel, outcome: Any) -> float:
    """Height [m] of ``grasp_site`` at the end of the plan's (last) put-down, by MuJoCo's kinematics."""
    place = [seg for seg in outcome.segments if seg.name == "place"]
    if not place:
        return float("nan")
    kin = mujoco.MjData(pm.model)
    kin.qpos[: len(place[-1].path[-1])] = place[-1].path[-1]
    mujoco.mj_kinematics(pm.model, kin)
    return float(kin.site_xpos[pm.grasp_site][2])


def _put_down(ex: Execution, grip: _Grip, z_planned: float) -> tuple[float, ...] | None:
    """The put-down (phase ``place``) at the first tick the held object presses on the environment
    (1 N): the hand's speed down [mm/s], its height above the plan's end of the put-down [mm], how far
    the object has moved along gravity in the hand since closing [mm, - lower]; then the largest push
    of the object on the environment [N] and how far the hand still descended [mm] (``None``: no
    put-down, or no contact in it)."""
    ends = _phase_ends(ex)
    if "place" not in ends or "close" not in ends:
        return None
    ticks = np.array(grip.ticks)
    col = grip.columns()
    t, env, z = ticks[:, 0], ticks[:, col["env"]][:, 0], ticks[:, col["site"]][:, 2]
    dz = np.einsum("kj,kj->k", ticks[:, col["Rh"]].reshape(-1, 3, 3)[:, 2, :], ticks[:, col["p"]])
    start = ends["place"] - next(p.sim_s for p in reversed(ex.phases) if p.name == "place")
    inside = np.nonzero((t > start) & (t <= ends["place"] + 1e-9))[0]
    touching = inside[env[inside] > 1.0]
    if not len(touching):
        return None
    i, i0 = int(touching[0]), max(int(np.searchsorted(t, ends["close"] + 1e-9)) - 1, 0)
    speed = 1000.0 * (z[i - 1] - z[i]) / max(t[i] - t[i - 1], 1e-9)
    above = 1000.0 * (z[i] - z_planned)
    after = 1000.0 * (z[i] - z[inside[inside >= i]].min())
    return speed, above, 1000.0 * (dz[i] - dz[i0]), float(env[inside].max()), after


def _grip_row(ex: Execution, grip: _Grip) -> tuple[str, dict[str, tuple[float, ...]]]:
    """Drift [mm] by the end of each held phase; the grasp point's largest drift; median ΣN, ΣT [N],
    share of sliding contacts, per-finger normal force while held; and, per phase end (the held
    phases and ``place``, before the hand opens), the drift resolved: along gravity [mm, + up], in the
    hand frame (x closing, z approach) [mm] and the turn about the hand's axes [deg]."""
    ticks = np.array(grip.ticks)
    col = grip.columns()
    ends = _phase_ends(ex)
    if "close" not in ends:
        return "(never closed)", {}
    t, p = ticks[:, 0], ticks[:, col["p"]]
    R, Rh = ticks[:, col["R"]].reshape(-1, 3, 3), ticks[:, col["Rh"]].reshape(-1, 3, 3)
    i0 = max(int(np.searchsorted(t, ends["close"] + 1e-9)) - 1, 0)
    ref = p[i0]
    q_grasp = R[i0].T @ -ref  # the object's point at the grasp site when the hand closed (object frame)
    held = np.zeros(len(t), dtype=bool)
    t0, released = 0.0, False
    for ph in ex.phases:
        released = released or ph.name == "open"  # a pick-and-place goes home with an empty hand
        if ph.name in _HELD and not released:
            held |= (t > t0) & (t <= t0 + ph.sim_s + 1e-9)
        t0 += ph.sim_s
    drift = np.where(held, 1000.0 * np.linalg.norm(p - ref, axis=1), 0.0)
    upto = [f"{drift[t <= ends[n] + 1e-9].max():5.1f}" if n in ends else "    -" for n in _HELD]
    resolved: dict[str, tuple[float, ...]] = {}
    released_at = ends.get("place", np.inf)  # pick-and-place: the phases after it hold nothing
    for name in (*_HELD, "place"):
        if name not in ends or (name != "place" and ends[name] > released_at):
            continue
        i = min(max(int(np.searchsorted(t, ends[name] + 1e-9)) - 1, 0), len(t) - 1)
        dh = p[i] - ref  # the drift in the hand frame [m]
        dw = Rh[i] @ dh  # in the world frame
        turn = np.degrees(_rotvec(R[i] @ R[i0].T))  # in the hand frame
        resolved[name] = (1000.0 * dw[2], *(1000.0 * dh), *turn)
    if not held.any():
        return " ".join(upto), resolved
    at_grasp = 1000.0 * np.linalg.norm(p[held] + R[held] @ q_grasp, axis=1).max()
    n, f, share = (float(np.nanmedian(ticks[held, col[k]])) for k in ("n", "f", "share"))
    fingers = " ".join(f"{x:.0f}" for x in np.median(ticks[held, col["fingers"]], axis=0))
    where = f"{1000.0 * np.linalg.norm(q_grasp):.0f} mm from the origin"
    at_limit = np.mean(ticks[held, col["acts"]] >= 0.99, axis=0)
    acts = " ".join(f"{name} {x:.0%}" for name, x in zip(grip.names, at_limit, strict=True) if x >= 0.05)
    row = " ".join(upto) + f" | {at_grasp:5.1f} ({where}) | {n:5.1f} {f:5.1f} {share:4.0%} [{fingers}]"
    return row + f" | {acts or '-'}", resolved


def _load_or_plan(args: argparse.Namespace, study: StudySettings, receivers: list[str | None]) -> list[Any]:
    """The plans of the trials: planned here, or read from ``--plans`` (written there if it is new)."""
    what = (study.robot_description.name, study.planner, args.task, args.variant, tuple(args.object),
            tuple(receivers), args.trials)  # fmt: skip
    if args.plans is not None and args.plans.exists():
        with args.plans.open("rb") as f:
            cached_what, plans = pickle.load(f)
        if cached_what != what:
            _fail(f"--plans {args.plans} holds the plans of {cached_what}, not of {what}")
        return list(plans)
    plans = []
    try:  # a bad task, variant, object or receiver is refused by the first trial, before it runs
        for obj in args.object:
            plans += _plans(study, args.task, args.variant, obj, receivers, args.trials)
    except GraspbenchError as e:
        _fail(str(e).splitlines()[0])
    if args.plans is not None:
        with args.plans.open("wb") as f:
            pickle.dump((what, plans), f)
    return plans


def _resolved_summary(rows: list[tuple[str, dict[str, tuple[float, ...]]]]) -> None:
    """Median and quartiles of the resolved drift at each phase end, per verdict group."""
    print("\ndrift of the object in the hand since closing, at the end of each phase (median [q25, q75]):")
    print("  along gravity [mm, + up] | in the hand frame [mm] along x (closing), y (across the pads),")
    print("  z (approach, + out of the hand) | turn [deg] about x (the jaws' closing axis), y, z")
    groups: dict[str, list[dict[str, tuple[float, ...]]]] = {"all": [r for _, r in rows]}
    for verdict, r in rows:
        groups.setdefault(verdict, []).append(r)
    for g, rs in groups.items():
        print(f"- {g} ({len(rs)} plans)")
        for name in (*_HELD, "place"):
            v = np.array([r[name] for r in rs if name in r])
            if not len(v):
                continue
            q = np.percentile(v, [25, 50, 75], axis=0)
            cells = " | ".join(f"{q[1, k]:5.1f} [{q[0, k]:5.1f}, {q[2, k]:5.1f}]" for k in range(v.shape[1]))
            print(f"  {name:9s} ({len(v):3d}) {cells}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="lwa4", help="a robot of configs/robot/ (e.g. panda)")
    ap.add_argument(
        "--goal-set", choices=("true", "false"), default=None,
        help="planner.goal_set (default: the planner's default)",
    )  # fmt: skip
    ap.add_argument("--task", default="pour")
    ap.add_argument("--variant", default="pour")
    ap.add_argument("--object", nargs="+", default=["soft_scrub"], help="one or more objects")
    ap.add_argument("--receivers", nargs="+", default=["red_cup", "red_plate", "red_bowl"])
    ap.add_argument("--trials", type=int, default=8, help="trials 0..N-1 per receiver")
    ap.add_argument(
        "--plans", type=Path, default=None,
        help="pickle of the plans: read if it exists (same robot, planner, task, trials), else written",
    )  # fmt: skip
    ap.add_argument(
        "--slip-mm", nargs=2, type=float, default=None, metavar=("LO", "HI"),
        help="keep only the plans whose slip_m under the defaults lies in [LO, HI] mm",
    )  # fmt: skip
    ap.add_argument("--setting", action="append", default=[], help="ExecConfig overrides 'key=value ...'")
    ap.add_argument(
        "--base", default="", help="ExecConfig overrides 'key=value ...' of the recorded run (default: none)"
    )
    args = ap.parse_args()
    if args.trials <= 0:
        _fail(f"--trials must be a positive number of trials, got {args.trials}")
    settings = [parse_setting(s) for s in args.setting]
    receivers: list[str | None] = [None] if args.task == "pick_place" else list(args.receivers)
    try:
        planner = (
            PlannerConfig() if args.goal_set is None else PlannerConfig(goal_set=args.goal_set == "true")
        )
        study = StudySettings(robot=args.robot, planner=planner, execute=None)
    except GraspbenchError as e:
        _fail(str(e).splitlines()[0])
    plans = _load_or_plan(args, study, receivers)
    models: dict[Any, PhysicsModel] = {}

    def run(plan: Any, cfg: ExecConfig, grip: bool = False) -> tuple[Execution, _Grip | None]:
        key, outcome, state = plan
        spec = bench(study, key).world.spec
        if (spec, cfg) not in models:
            models[(spec, cfg)] = build_physics_model(spec, cfg)
        pm = models[(spec, cfg)]
        rec = _Grip(pm) if grip else None
        return execute_plan(pm, key.task, outcome, state, cfg, recorder=rec), rec

    robot = study.robot_description
    own: dict[str, Any] = {  # the robot's own limits and grip, as the study's execute node takes them
        "velocity_limits": tuple(robot.velocity_limits),
        "acceleration_limits": tuple(robot.acceleration_limits),
        "place_stop": robot.place_stop,
    }
    if robot.gripper == "three_finger":
        own["finger_torque_proximal"], own["finger_torque_distal"] = robot.gripper_force
    own.update(parse_setting(args.base) if args.base else {})
    base = ExecConfig(**own)
    objects = ", ".join(args.object)
    print(f"{len(plans)} plans of {objects} on {args.robot} ({args.task}, trials 0-{args.trials - 1}):")
    print("object receiver trial verdict / phase | slip mm, deg | drift mm by the end of " + ", ".join(_HELD))
    print("  | the grasp point's largest drift mm | hand contacts (held, median): ΣN, ΣT [N], share sliding,")
    print("  [normal force per finger or jaw, N] | hand actuators at their force limit (share of held ticks)")
    kept: list[Any] = []
    base_slips: list[float] = []
    base_verdicts: Counter[str] = Counter()
    resolved_rows: list[tuple[str, dict[str, tuple[float, ...]]]] = []
    put_downs: list[tuple[Any, ...]] = []
    c0 = time.process_time()
    for plan in plans:
        ex, grip = run(plan, base, grip=True)
        mm = 1000.0 * ex.slip_m
        if args.slip_mm is not None and not args.slip_mm[0] <= mm <= args.slip_mm[1]:
            continue
        kept.append(plan)
        base_slips.append(mm)
        v = ex.failure_reason or "success"
        base_verdicts[v] += 1
        assert grip is not None
        key = plan[0]
        verdict = f"{v} / {ex.failed_phase or '-'}"
        row, resolved = _grip_row(ex, grip)
        resolved_rows.append((f"{v} / {ex.failed_phase or '-'}", resolved))
        env = np.array(grip.ticks)[:, grip.columns()["env"]]
        print(
            f"{key.object} {key.receiver or '-'} {key.trial} {verdict} | {mm:.1f}, {ex.slip_deg:.1f} | ",
            end="",
        )
        pd = _put_down(ex, grip, _planned_site_z(grip.pm, plan[1]))
        if pd is not None:
            put_downs.append((v, ex.failed_phase, *pd))
        where = "-" if pd is None else f"{pd[0]:.0f} mm/s, {pd[1]:.1f} mm above the plan's end, {pd[3]:.0f} N"
        print(row + f" | object on env max {float(env.max()):.0f} N | put-down: {where}")
    for pm in {id(p): p for p in models.values()}.values():
        w = pm.model.body_subtreemass[pm.object_body] * 9.81
        print(f"weight of the object with its content: {w:.1f} N")
    _resolved_summary(resolved_rows)
    if put_downs:
        print("\nput-downs (phase place), at the held object's first touch on the table, median [q25, q75]:")
        names = ("hand speed down [mm/s]", "hand above the plan's end of the put-down [mm]",
                 "object moved along gravity in the hand since closing [mm, - lower]",
                 "largest push on the table [N]", "the hand's descent after the touch [mm]")  # fmt: skip
        for label, sel in (
            ("exec_collision in the put-down", [r for r in put_downs if r[1] == "place"]),
            ("the others", [r for r in put_downs if r[1] != "place"]),
        ):
            if not sel:
                continue
            q = np.percentile(np.array([r[2:] for r in sel]), [25, 50, 75], axis=0)
            print(f"- {label} ({len(sel)} touching):")
            for k, name in enumerate(names):
                print(f"  {name}: {q[1, k]:.1f} [{q[0, k]:.1f}, {q[2, k]:.1f}]")
    thr_mm = 1000.0 * base.held_drift_m
    rows: list[tuple[object, np.ndarray, Counter[str], float, float]] = [
        ("defaults", np.array(base_slips), base_verdicts, time.process_time() - c0, thr_mm)
    ]
    for cfg_kw in settings:
        cfg = ExecConfig(**{**own, **cfg_kw})
        c0 = time.process_time()
        slips: list[float] = []
        verdicts: Counter[str] = Counter()
        for plan in kept:
            ex, _ = run(plan, cfg)
            slips.append(1000.0 * ex.slip_m)
            verdicts[ex.failure_reason or "success"] += 1
        s, thr = np.array(slips), 1000.0 * cfg.held_drift_m
        rows.append((cfg_kw, s, verdicts, time.process_time() - c0, thr))
    print(f"\n{len(kept)} plans; drift in the hand [mm] per setting (threshold {thr_mm:.0f} mm):")
    for name, s, verdicts, cpu, thr in rows:  # the defaults' CPU time includes the plans left out
        near = int(np.sum(np.abs(s - thr) < 0.2 * thr))
        over = int(np.sum(s > thr))
        success = verdicts.get("success", 0)
        print(f"- {name}: median {np.median(s):.1f}, mean {np.mean(s):.1f}; > threshold {over}, ", end="")
        share = 100.0 * success / max(len(s), 1)
        print(f"within ±20 % {near}; success {success}/{len(s)} ({share:.1f} %); ", end="")
        print(f"{dict(sorted(verdicts.items()))}; {cpu:.0f} CPU s")
        print("  " + " ".join(f"{x:.1f}" for x in s))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
