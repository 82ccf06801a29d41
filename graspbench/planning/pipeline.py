"""A whole two-step task planned for one grasp: segments, goal configurations, outcome.

Pick-and-place: home → pre-grasp (OMPL) → approach (straight) → close → lift (straight, held) →
transport (OMPL, held) → pre-place → place (straight, held) → release → retreat (straight) →
home (OMPL). Pouring: home → pre-grasp → approach → close → lift → transport to the pouring pose
(OMPL, held) → [tilt further and back (straight, held), optional] → home (OMPL, held).

"Straight" segments interpolate in joint space between IK solutions of nearby hand poses chosen
in the same global configuration; they are checked densely and, should they collide, planned
with OMPL instead. Goal configurations are chosen among the enumerated analytic IK solutions that
are collision-free (nearest, in joint space, to the configuration the arm comes from).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from graspbench import spatial
from graspbench.errors import ConfigError
from graspbench.planning.config import PlannerConfig
from graspbench.planning.ompl import densify, plan
from graspbench.robot.arm import Arm
from graspbench.robot.ik_srs import psi_grid
from graspbench.vocabulary import SEGMENTS, TASKS, failure_reason
from graspbench.world.collision import CollisionChecker

__all__ = ["Outcome", "PlannerConfig", "Segment", "TaskPlanner", "hand_path_length", "home_configuration"]


@dataclass(frozen=True)
class Segment:
    """One planned piece of a task.

    Attributes:
        name: Segment name (:data:`~graspbench.vocabulary.SEGMENTS`: reach, approach, lift, ...).
        path: (n, 7) dense joint path [rad].
        held: Whether the object was held during the segment.
        planned: True if OMPL planned it, False for a straight joint-space interpolation.
        time_s: Wall time spent on it [s].
    """

    name: str
    path: np.ndarray = field(repr=False)
    held: bool
    planned: bool
    time_s: float

    def __post_init__(self) -> None:
        if self.name not in SEGMENTS:
            raise ConfigError(f"unknown segment {self.name!r}; segments are: {', '.join(SEGMENTS)}")


@dataclass(frozen=True)
class Outcome:
    """Result of planning a task for one grasp.

    Attributes:
        success: Every segment has a valid plan.
        failure_reason: "" on success, else e.g. ``no_ik_start``, ``no_ik_goal``,
            ``plan_timeout:transport``, ``invalid_path:reach``.
        hand_disp_m: Path length of the grasp point over the whole task [m] (NaN on failure).
        plan_time_s: Wall time of IK goal choice and planning [s].
        segment_times_s: Time per segment name [s] (including IK choice before it).
        n_checks: Collision checks performed.
        segments: The planned segments (empty on failure).
    """

    success: bool
    failure_reason: str
    hand_disp_m: float
    plan_time_s: float
    segment_times_s: dict[str, float]
    n_checks: int
    segments: tuple[Segment, ...] = field(default=(), repr=False)

    @property
    def path(self) -> np.ndarray:
        """The whole task's joint path (n, 7) [rad]."""
        if not self.segments:
            return np.zeros((0, 7))
        return np.concatenate([s.path for s in self.segments])


class _Fail(Exception):
    """A stage of the task failed; ``reason`` is the stored failure reason (checked by the vocabulary)."""

    def __init__(self, name: str, segment: str | None = None) -> None:
        reason = failure_reason(name, segment)
        super().__init__(reason)
        self.reason = reason


_OMPL_REASONS = {
    "timeout": "plan_timeout",
    "approximate": "plan_timeout",
    "invalid_path": "invalid_path",
    "invalid_start": "invalid_start",
    "invalid_goal": "invalid_goal",
}
"""Failure reason of a segment for each reason :func:`~graspbench.planning.ompl.plan` gives."""


def hand_path_length(arm: Arm, path: npt.ArrayLike) -> float:
    """Length [m] of the polyline of grasp-site positions along a dense joint path."""
    P = np.asarray(path, dtype=float)
    if P.shape[0] < 2:
        return 0.0
    p = arm.fk_analytic(P)[:, :3, 3]
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


class TaskPlanner:
    """Plans the segments of a task for one grasp in one world.

    Args:
        arm: Arm (IK, limits, FK).
        checker: Collision checker of the world (its world is modified while planning: object
            placement, held state; the caller resets it per trial).
        cfg: Planner settings.
        q_home: Home configuration (7,) [rad] where every task starts and ends.
    """

    def __init__(
        self, arm: Arm, checker: CollisionChecker, cfg: PlannerConfig, q_home: npt.ArrayLike
    ) -> None:
        self.arm = arm
        self.checker = checker
        self.world = checker.world
        self.cfg = cfg
        self.q_home = np.asarray(q_home, dtype=float)
        self.psi = psi_grid(np.deg2rad(cfg.psi_step_deg))
        self.bounds = arm.joint_limits
        self._planner_name = cfg.ompl_name
        extent = float(np.linalg.norm(np.diff(self.bounds, axis=1)))
        self._extent = extent
        self._resolution = cfg.resolution

    # ------------------------------------------------------------------ helpers
    @staticmethod
    def _nearest(Q: np.ndarray, q: np.ndarray, k: int) -> np.ndarray:
        if Q.shape[0] == 0:
            return Q
        d = np.max(np.abs(Q - q), axis=1)
        return Q[np.argsort(d, kind="stable")[:k]]

    def _straight_ok(self, qa: np.ndarray, qb: np.ndarray) -> np.ndarray | None:
        path = densify(np.stack([qa, qb]), self.cfg.validate_step_rad)
        return path if bool(np.all(self.checker.free_mask(path))) else None

    def _plan_segment(self, name: str, qa: np.ndarray, qb: np.ndarray, seed: int) -> np.ndarray:
        # OMPL checks motions at its own (coarser) resolution; every path is then re-checked at
        # validate_step_rad. A path that fails that check is planned again with OMPL's motion
        # checks as fine as the re-check, so that what OMPL accepts also passes.
        fine = self.cfg.validate_step_rad / self._extent
        for resolution in (self._resolution, fine) if fine < self._resolution else (self._resolution,):
            res = plan(
                self.checker.is_free,
                qa,
                qb,
                self.bounds,
                planner=self._planner_name,
                time_limit_s=self.cfg.time_limit_s,
                seed=seed,
                resolution=resolution,
                simplify=self.cfg.simplify,
                simplify_time_s=self.cfg.simplify_time_s,
                simplify_checks=self.cfg.simplify_checks,
                validate_step_rad=self.cfg.validate_step_rad,
                free_mask=self.checker.free_mask,
                # PRM and PRMstar search in a second thread and take no check budget.
                max_checks=None if self._planner_name in ("PRM", "PRMstar") else self.cfg.max_checks,
            )
            if res.success or res.reason != "invalid_path":
                break
        if not res.success:
            raise _Fail(_OMPL_REASONS[res.reason], name)
        return res.path

    def _link(self, name: str, qa: np.ndarray, qb: np.ndarray, seed: int) -> tuple[np.ndarray, bool]:
        """A straight segment if free, else an OMPL plan."""
        path = self._straight_ok(qa, qb)
        if path is not None:
            return path, False
        return self._plan_segment(name, qa, qb, seed), True

    def _nearest_free(self, T: np.ndarray, q_ref: np.ndarray, k: int) -> np.ndarray:
        """Up to k collision-free IK solutions of pose T, nearest to q_ref first (checked lazily)."""
        res = self.arm.ik_batch(T, self.psi)
        Q = self._nearest(res.q[0][res.ok[0]], q_ref, res.q.shape[1])
        out: list[np.ndarray] = []
        for start in range(0, Q.shape[0], 2 * k):
            chunk = Q[start : start + 2 * k]
            out.extend(chunk[self.checker.free_mask(chunk)])
            if len(out) >= k:
                break
        return np.asarray(out[:k]).reshape(-1, 7)

    def _near_pose_config(self, T: np.ndarray, q_ref: np.ndarray) -> list[np.ndarray]:
        """Free IK solutions of pose T, nearest to q_ref first (a few)."""
        return list(self._nearest_free(T, q_ref, 3))

    def _straight_to_pose(
        self, q: np.ndarray, poses: list[np.ndarray], into: bool = False
    ) -> np.ndarray | None:
        """The first free straight joint path between ``q`` and an IK solution of one of ``poses``.

        The poses are tried in order (e.g. a stand-off, then shorter ones) and each pose's free
        solutions nearest to ``q`` first. The path runs from ``q`` to the solution, or from the
        solution into ``q`` when ``into`` is set; ``None`` if no pose gives a free one.
        """
        for T in poses:
            for q_other in self._near_pose_config(T, q):
                path = self._straight_ok(q_other, q) if into else self._straight_ok(q, q_other)
                if path is not None:
                    return path
        return None

    # ------------------------------------------------------------------ the task
    def plan_task(
        self,
        task: str,
        T_world_start: npt.ArrayLike,
        T_world_goal: npt.ArrayLike | None,
        T_object_hand: npt.ArrayLike,
        preshape: npt.ArrayLike,
        q_grasp_candidates: npt.ArrayLike,
        seed: int,
    ) -> Outcome:
        """Plan a whole task for one grasp.

        Args:
            task: ``pick_place`` or ``pour``.
            T_world_start: Object pose at the start.
            T_world_goal: Object pose at the goal (placed or pouring pose); ``None`` when the grasp
                has no feasible goal guess (the outcome is then ``no_goal_guess``).
            T_object_hand: The grasp.
            preshape: Finger preshape of the grasp.
            q_grasp_candidates: (k, 7) collision-free IK solutions at the grasp (from m_a).
            seed: Seed of the OMPL segments.
        """
        if task not in TASKS:
            raise ConfigError(f"task must be {' or '.join(TASKS)}, got {task!r}")
        t0 = time.perf_counter()
        times: dict[str, float] = {}
        segments: list[Segment] = []
        n0 = self.checker.n_checks
        w = self.world
        T_s = np.asarray(T_world_start, dtype=float)
        T_oh = np.asarray(T_object_hand, dtype=float)
        w.detach()
        w.set_object_pose(T_s)
        w.set_hand(preshape)
        clock = [time.perf_counter()]

        def lap(name: str) -> float:
            now = time.perf_counter()
            dt = now - clock[0]
            clock[0] = now
            times[name] = times.get(name, 0.0) + dt
            return dt

        def add(name: str, path: np.ndarray, held: bool, planned: bool) -> None:
            segments.append(Segment(name, path, held, planned, lap(name)))

        try:
            if T_world_goal is None:
                raise _Fail("no_goal_guess")
            T_g = np.asarray(T_world_goal, dtype=float)
            ups = [spatial.translation([0.0, 0.0, h]) for h in _fallbacks(self.cfg.lift_height)]
            backs = [spatial.translation([0.0, 0.0, -d]) for d in _fallbacks(self.cfg.pregrasp_distance)]
            T_grasp = T_s @ T_oh
            # --- grasp configuration with a free pre-grasp and approach (shorter stand-off if needed).
            Qg = self._nearest(
                np.asarray(q_grasp_candidates, dtype=float).reshape(-1, 7),
                self.q_home,
                self.cfg.max_goal_configs,
            )
            approach = None
            for back in backs:
                for q_g in Qg:
                    approach = self._straight_to_pose(q_g, [T_grasp @ back], into=True)
                    if approach is not None:
                        break
                if approach is not None:
                    break
            if approach is None:
                raise _Fail("no_ik_start")
            q_pre, q_g = approach[0], approach[-1]
            lap("choose_grasp")
            reach, planned = self._link("reach", self.q_home, q_pre, seed)
            add("reach", reach, False, planned)
            add("approach", approach, False, False)
            # --- close and lift.
            w.attach(T_oh)
            lift_path = self._straight_to_pose(q_g, [up @ T_grasp for up in ups])
            if lift_path is None:
                raise _Fail("no_ik_lift")
            q_lift = lift_path[-1]
            add("lift", lift_path, True, False)
            if task == "pick_place":
                self._place(T_g, T_oh, q_lift, ups, backs, seed, add, lap)
            else:
                self._pour(T_g, T_oh, q_lift, seed, add, lap)
        except _Fail as f:
            w.detach()
            return Outcome(
                success=False,
                failure_reason=f.reason,
                hand_disp_m=float("nan"),
                plan_time_s=time.perf_counter() - t0,
                segment_times_s=times,
                n_checks=self.checker.n_checks - n0,
            )
        w.detach()
        path = np.concatenate([s.path for s in segments])
        return Outcome(
            success=True,
            failure_reason="",
            hand_disp_m=hand_path_length(self.arm, path),
            plan_time_s=time.perf_counter() - t0,
            segment_times_s=times,
            n_checks=self.checker.n_checks - n0,
            segments=tuple(segments),
        )

    def _goal_configs(self, T_hand: np.ndarray, q_from: np.ndarray) -> np.ndarray:
        return self._nearest_free(T_hand, q_from, self.cfg.max_goal_configs)

    def _place(
        self,
        T_g: np.ndarray,
        T_oh: np.ndarray,
        q_lift: np.ndarray,
        ups: list[np.ndarray],
        backs: list[np.ndarray],
        seed: int,
        add: Callable[[str, np.ndarray, bool, bool], None],
        lap: Callable[[str], float],
    ) -> None:
        w = self.world
        T_place = T_g @ T_oh
        chosen: tuple[np.ndarray, np.ndarray] | None = None
        stage = "no_ik_goal"  # the furthest stage reached names the failure
        for q_p in self._goal_configs(T_place, q_lift):
            stage = max(stage, "no_ik_preplace", key=_STAGES.index)
            lower = self._straight_to_pose(q_p, [up @ T_place for up in ups], into=True)
            if lower is None:
                continue
            stage = max(stage, "no_ik_retreat", key=_STAGES.index)
            # Release and check the retreat with the object standing at the goal.
            w.detach()
            w.set_object_pose(T_g)
            retreat = self._straight_to_pose(q_p, [T_place @ back for back in backs])
            w.attach(T_oh)
            if retreat is not None:
                chosen = (lower, retreat)
                break
        if chosen is None:
            raise _Fail(stage)
        lower, retreat = chosen
        q_pp = lower[0]
        lap("choose_goal")
        transport, planned = self._link("transport", q_lift, q_pp, seed + 1)
        add("transport", transport, True, planned)
        add("place", lower, True, False)
        w.detach()
        w.set_object_pose(T_g)
        add("retreat", retreat, False, False)
        if self.cfg.return_home:
            home, planned = self._link("return", retreat[-1], self.q_home, seed + 2)
            add("return", home, False, planned)

    def _pour(
        self,
        T_g: np.ndarray,
        T_oh: np.ndarray,
        q_lift: np.ndarray,
        seed: int,
        add: Callable[[str, np.ndarray, bool, bool], None],
        lap: Callable[[str], float],
    ) -> None:
        T_pour = T_g @ T_oh
        # Tilt further about the horizontal axis through the opening, normal to the main axis.
        opening = T_g[:3, :3] @ np.array([0.0, 0.0, self.world.object_model.height]) + T_g[:3, 3]
        axis = np.cross(T_g[:3, 2], [0.0, 0.0, 1.0])
        n = np.linalg.norm(axis)
        axis = axis / n if n > 1e-9 else T_g[:3, 1]
        a = np.deg2rad(self.cfg.pour_tilt_deg)
        R = _axis_angle(axis, -a)  # lowers the opening
        T_tilt = (
            spatial.translation(opening) @ spatial.make_T(R, [0.0, 0.0, 0.0]) @ spatial.translation(-opening)
        )
        chosen: tuple[np.ndarray, np.ndarray | None] | None = None
        for q_p in self._goal_configs(T_pour, q_lift):
            if a <= 0:
                chosen = (q_p, None)
                break
            tilt = self._straight_to_pose(q_p, [T_tilt @ T_pour])
            if tilt is not None:
                chosen = (q_p, tilt)
                break
        if chosen is None:
            raise _Fail("no_ik_goal")
        q_p, tilt = chosen
        lap("choose_goal")
        transport, planned = self._link("transport", q_lift, q_p, seed + 1)
        add("transport", transport, True, planned)
        if tilt is not None:
            add("tilt", tilt, True, False)
            add("untilt", tilt[::-1].copy(), True, False)
        if self.cfg.return_home:
            home, planned = self._link("return", q_p, self.q_home, seed + 2)
            add("return", home, True, planned)


_STAGES = ("no_ik_goal", "no_ik_preplace", "no_ik_retreat")
"""Goal-side failure reasons of pick-and-place, in the order the stages are tried."""


def _fallbacks(d: float) -> list[float]:
    """A stand-off and, when it is not reachable, a half and a quarter of it [m]."""
    return [d, d / 2, d / 4] if d > 0 else [0.0]


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix about a unit axis by an angle [rad] (Rodrigues)."""
    k = np.asarray(axis, dtype=float)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * (K @ K)


def home_configuration(arm: Arm, checker: CollisionChecker, T_world_ready: npt.ArrayLike) -> np.ndarray:
    """The home configuration: the free IK solution of a ready pose closest to mid-range joints.

    Args:
        arm: The arm.
        checker: Collision checker of an empty world state (no object held or in the way).
        T_world_ready: Hand pose of the ready posture.

    Raises:
        ConfigError: if the ready pose has no collision-free IK solution.
    """
    Q = arm.ik(T_world_ready, psi_step=np.deg2rad(2.0))
    if Q.shape[0]:
        Q = Q[checker.free_mask(Q)]
    if Q.shape[0] == 0:
        raise ConfigError("the ready pose of the scene (planner home) has no collision-free IK solution")
    mid = arm.joint_limits.mean(axis=1)
    half = np.diff(arm.joint_limits, axis=1)[:, 0] / 2
    score = np.max(np.abs(Q - mid) / half, axis=1)
    return Q[int(np.argmin(score))].copy()
