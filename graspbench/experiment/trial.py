"""One deterministic trial: sample an instance, rank the grasps, plan each selection's top grasp.

A trial is a pure function of (study settings, task key: task, variant, object, receiver, trial
index, seed). Its randomness comes from one ``np.random.Generator`` seeded from those values, and
every OMPL call is seeded from them and the grasp id, so the records do not depend on the worker
that runs the trial or on the order of trials. Worlds are compiled once per worker and reused.
"""

from __future__ import annotations

import dataclasses
import json
import time
import zlib
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from graspbench import metric, spatial
from graspbench.errors import ConfigError, UnknownNameError
from graspbench.experiment.runner import TrialKey
from graspbench.grasps import Grasp, GraspConfig, generate_grasps
from graspbench.metric_arm import ArmMetric, arm_metric, first_feasible_pose
from graspbench.planning.pipeline import Outcome, PlannerConfig, TaskPlanner, home_configuration
from graspbench.robot.arm import Arm, load_arm
from graspbench.robot.ik_srs import psi_grid
from graspbench.tasks.pick_place import (
    FIXTURE_OF_VARIANT,
    VARIANTS,
    PickPlaceConfig,
    goal_pose_options,
    referential_yaw,
)
from graspbench.tasks.pour import POURED, RECEIVERS, PourConfig, pour_poses
from graspbench.world.collision import CollisionChecker
from graspbench.world.objects import list_objects
from graspbench.world.scene import SceneConfig, World, WorldSpec

TASKS = ("pick_place", "pour")
SELECTIONS = ("start", "goal", "avg", "worst", "random")


@dataclass(frozen=True)
class MetricConfig:
    """Settings of the arm metric.

    Attributes:
        psi_step_deg: Arm-angle grid of m_a [deg].
        exist_psi_step_deg: Grid of the goal guesses' existence test [deg]; a multiple of
            ``psi_step_deg`` so that its grid is a subset of the metric's.
    """

    psi_step_deg: float = 10.0
    exist_psi_step_deg: float = 20.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.psi_step_deg) and 0 < self.psi_step_deg <= 180):
            raise ConfigError(f"metric.psi_step_deg must be in (0, 180], got {self.psi_step_deg}")
        ratio = self.exist_psi_step_deg / self.psi_step_deg
        if not (np.isfinite(ratio) and ratio >= 1 and abs(ratio - round(ratio)) < 1e-9):
            raise ConfigError(
                f"metric.exist_psi_step_deg must be a whole multiple of metric.psi_step_deg, "
                f"got {self.exist_psi_step_deg} and {self.psi_step_deg}"
            )


@dataclass(frozen=True)
class StudySettings:
    """Everything a trial depends on besides its key (plain, picklable values)."""

    robot: str = "lwa4"
    scene: SceneConfig = field(default_factory=SceneConfig)
    pick_place: PickPlaceConfig = field(default_factory=PickPlaceConfig)
    pour: PourConfig = field(default_factory=PourConfig)
    grasps: GraspConfig = field(default_factory=GraspConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    metric: MetricConfig = field(default_factory=MetricConfig)
    selections: tuple[str, ...] = SELECTIONS
    ready_pos: tuple[float, float, float] = (0.30, -0.45, 1.10)

    def __post_init__(self) -> None:
        for s in self.selections:
            if s not in metric.selection_rules():
                raise UnknownNameError("selection", s, metric.selection_rules())
        if not self.selections:
            raise ConfigError("at least one selection rule is needed")
        # A sampling region off the table is refused here, before any world is built.
        centre, half = np.asarray(self.scene.table_center), np.asarray(self.scene.table_size) / 2
        for task, cfg in (("pick_place", self.pick_place), ("pour", self.pour)):
            lo = np.maximum([cfg.region_x[0], cfg.region_y[0]], centre - half + cfg.edge_margin)
            hi = np.minimum([cfg.region_x[1], cfg.region_y[1]], centre + half - cfg.edge_margin)
            if np.any(lo > hi):
                (x0, y0), (x1, y1) = centre - half, centre + half
                raise ConfigError(
                    f"task.{task}.region_x {tuple(cfg.region_x)} / region_y {tuple(cfg.region_y)} lie off "
                    f"the table top (x {x0:.3f}..{x1:.3f}, y {y0:.3f}..{y1:.3f} m, "
                    f"edge margin {cfg.edge_margin} m)"
                )


def validate_key(key: TrialKey) -> None:
    """Check a key's names before any work (raises UnknownNameError / ConfigError)."""
    if key.task not in TASKS:
        raise UnknownNameError("task", key.task, TASKS)
    if key.object not in list_objects():
        raise UnknownNameError("object", key.object, list_objects())
    if key.task == "pick_place" and key.variant not in VARIANTS:
        raise UnknownNameError("pick-and-place variant", key.variant, VARIANTS)
    if key.task == "pour":
        if key.receiver not in RECEIVERS:
            raise UnknownNameError("receiver", key.receiver, RECEIVERS)
        if key.object not in POURED:
            raise UnknownNameError("poured object", key.object, POURED)
    if key.trial < 0:
        raise ConfigError(f"trial index must be non-negative, got {key.trial}")


def trial_rng(key: TrialKey) -> np.random.Generator:
    """The trial's generator, seeded from (seed, task, variant, object, receiver, trial)."""
    tag = zlib.crc32(f"{key.task}/{key.variant}/{key.object}/{key.receiver}".encode())
    return np.random.default_rng([key.seed, tag, key.trial])


# ---------------------------------------------------------------------------- per-worker cache
@dataclass
class _Bench:
    world: World
    checker: CollisionChecker
    grasps: list[Grasp]
    T_oh: np.ndarray
    preshapes: np.ndarray
    m_g: np.ndarray
    planner: TaskPlanner


_ARMS: dict[str, Arm] = {}
_BENCHES: dict[tuple[Any, ...], _Bench] = {}


def _bench(settings: StudySettings, key: TrialKey) -> tuple[Arm, _Bench]:
    if settings.robot not in _ARMS:
        _ARMS[settings.robot] = load_arm(settings.robot)
    arm = _ARMS[settings.robot]
    fixture = _fixture(key.variant) if key.task == "pick_place" else "none"
    receiver = key.receiver if key.task == "pour" else None
    ck = (key.object, fixture, receiver, settings.scene, settings.grasps, settings.planner)
    if ck not in _BENCHES:
        world = World(WorldSpec(object=key.object, fixture=fixture, receiver=receiver, scene=settings.scene))
        checker = CollisionChecker(world)
        gcfg = settings.grasps
        if key.task == "pour":  # a hand over the opening cannot pour
            gcfg = dataclasses.replace(gcfg, top_grasps=False)
        grasps = generate_grasps(world.object_model, gcfg, hand_check=world)
        if not grasps:
            raise ConfigError(f"object {key.object!r} has no candidate grasp for this hand")
        T_oh = np.stack([g.T_object_hand for g in grasps])
        pre = np.stack([g.preshape for g in grasps])
        world.set_hand(pre[0])
        ready = spatial.make_T(np.diag([1.0, -1.0, -1.0]), settings.ready_pos)
        q_home = home_configuration(arm, checker, ready)
        planner = TaskPlanner(arm, checker, settings.planner, q_home)
        _BENCHES[ck] = _Bench(
            world, checker, grasps, T_oh, pre, metric.m_g(T_oh, world.object_model.com), planner
        )
    return arm, _BENCHES[ck]


# ---------------------------------------------------------------------------- sampling
def _upright(xy: np.ndarray, yaw: float, z: float) -> np.ndarray:
    return spatial.make_T(spatial.rot_z(yaw), [xy[0], xy[1], z])


def _sample_xy(
    rng: np.random.Generator,
    region_x: tuple[float, float],
    region_y: tuple[float, float],
    scene: SceneConfig,
    margin: float,
) -> np.ndarray:
    for _ in range(1000):
        xy = np.array([rng.uniform(*region_x), rng.uniform(*region_y)])
        if scene.on_table(xy, margin):
            return xy
    raise ConfigError("the sampling region does not overlap the table (check task.region_x/region_y)")


@dataclass(frozen=True, eq=False)
class Instance:
    """A sampled task instance and the metric values of its grasps.

    Attributes:
        T_world_start: Object start pose.
        T_world_fixture / T_world_receiver: Fixture and receiver poses (None if absent).
        p_goal: Pick-and-place goal position (None for pouring).
        goal_options: (K, 4, 4) goal object poses in the order they are tried.
        start: m_a at the start and its solutions.
        goal_index: (G,) index of each grasp's goal guess in goal_options (-1: none).
        m_a_goal: (G,) m_a at each grasp's goal guess.
        n_resample: Draws rejected before this instance.
        rank_time_start_s / rank_time_goal_s: Wall time of m_a at the start / of the goal guesses [s].
    """

    T_world_start: np.ndarray
    T_world_fixture: np.ndarray | None
    T_world_receiver: np.ndarray | None
    p_goal: np.ndarray | None
    goal_options: np.ndarray
    start: ArmMetric
    goal_index: np.ndarray
    m_a_goal: np.ndarray
    n_resample: int
    rank_time_start_s: float
    rank_time_goal_s: float


def sample_instance(settings: StudySettings, key: TrialKey, arm: Arm, b: _Bench) -> Instance | None:
    """Draw an instance whose start has at least one feasible grasp, and compute the metric."""
    rng = trial_rng(key)
    sc = settings.scene
    w = b.world
    psi = psi_grid(np.deg2rad(settings.metric.psi_step_deg))
    psi_exist = psi_grid(np.deg2rad(settings.metric.exist_psi_step_deg))
    obj = w.object_model
    z_table = sc.table_top_z + sc.clearance
    pp, po = settings.pick_place, settings.pour
    cfg_region = (
        (pp.region_x, pp.region_y, pp.edge_margin)
        if key.task == "pick_place"
        else (po.region_x, po.region_y, po.edge_margin)
    )
    max_draws = pp.max_resample if key.task == "pick_place" else po.max_resample
    for n in range(max_draws):
        w.detach()
        xy_s = _sample_xy(rng, cfg_region[0], cfg_region[1], sc, cfg_region[2] + obj.radius)
        T_s = _upright(xy_s, rng.uniform(-np.pi, np.pi), z_table)
        T_fix = T_rec = None
        p_goal = None
        if key.task == "pick_place":
            fixture_r = {
                "none": 0.0,
                "box": float(np.hypot(*sc.box_half_extents[:2])),
                "open_box": float(np.hypot(*sc.open_box_inner[:2])) + sc.open_box_wall,
            }[_fixture(key.variant)]
            sep = max(pp.min_separation, fixture_r + obj.radius + 0.02)
            xy_g = None
            for _ in range(200):
                cand = _sample_xy(
                    rng, pp.region_x, pp.region_y, sc, pp.edge_margin + max(obj.radius, fixture_r)
                )
                if np.linalg.norm(cand - xy_s) >= sep:
                    xy_g = cand
                    break
            if xy_g is None:
                continue
            fixture = _fixture(key.variant)
            z_goal = z_table
            if fixture == "box":
                T_fix = _upright(xy_g, rng.uniform(-np.pi, np.pi), sc.table_top_z)
                z_goal = sc.table_top_z + 2 * sc.box_half_extents[2] + sc.clearance
            elif fixture == "open_box":
                T_fix = _upright(xy_g, rng.uniform(-np.pi, np.pi), sc.table_top_z)
                z_goal = sc.table_top_z + sc.open_box_wall + sc.clearance
            p_goal = np.array([xy_g[0], xy_g[1], z_goal])
            gamma = referential_yaw(w.shoulder_point, T_s[:3, 3], p_goal)
            options = goal_pose_options(T_s, p_goal, gamma, pp.goal_yaw_steps)
        else:
            rec = w.receiver_model
            assert rec is not None
            sep = max(po.min_separation, rec.radius + obj.radius + 0.05)
            xy_r = None
            for _ in range(200):
                cand = _sample_xy(rng, po.region_x, po.region_y, sc, po.edge_margin + rec.radius)
                if np.linalg.norm(cand - xy_s) >= sep:
                    xy_r = cand
                    break
            if xy_r is None:
                continue
            T_rec = _upright(xy_r, rng.uniform(-np.pi, np.pi), z_table)
            options, _, _ = pour_poses(
                T_rec[:3, 3],
                rec.radius,
                rec.height,
                obj.radius,
                obj.height,
                po.n_guesses,
                po.tilts,
                po.delta,
                po.rolls,
            )
            # Try the guesses on the robot's side of the receiver first (closest to the shoulder).
            d = np.linalg.norm(options[:, :3, 3] - w.shoulder_point, axis=1)
            options = options[np.argsort(d, kind="stable")]
        w.set_fixture_pose(T_fix)
        w.set_receiver_pose(T_rec)
        # Goal poses where the object itself would touch the table, fixture or receiver are void.
        options = options[[not w.object_collides(T) for T in options]]
        if options.shape[0] == 0:
            continue
        w.set_object_pose(T_s)
        t0 = time.perf_counter()
        start = arm_metric(arm, b.checker, T_s, b.T_oh, b.preshapes, psi)
        t_start = time.perf_counter() - t0
        G = start.m_a > 0
        if not np.any(G):
            continue
        t0 = time.perf_counter()
        goal_index = np.full(len(b.grasps), -1, dtype=int)
        m_a_goal = np.zeros(len(b.grasps), dtype=int)
        gi = np.nonzero(G)[0]
        idx, mg = first_feasible_pose(arm, b.checker, options, b.T_oh[gi], b.preshapes[gi], psi, psi_exist)
        goal_index[gi], m_a_goal[gi] = idx, mg
        t_goal = time.perf_counter() - t0
        w.set_object_pose(T_s)
        if not np.any(idx >= 0):
            continue  # the goal is out of reach for every grasp: not a valid instance
        return Instance(T_s, T_fix, T_rec, p_goal, options, start, goal_index, m_a_goal, n, t_start, t_goal)
    return None


def _fixture(variant: str) -> str:
    return FIXTURE_OF_VARIANT[variant]


# ---------------------------------------------------------------------------- the trial
def _base_row(key: TrialKey, n_grasps: int) -> dict[str, Any]:
    row = key.as_dict()
    row.update(
        selection="",
        grasp_id=-1,
        success=False,
        failure_reason="",
        hand_disp_m=float("nan"),
        plan_time_s=0.0,
        rank_time_s=0.0,
        m_a_start=0,
        m_a_goal=0,
        n_grasps=n_grasps,
        n_feasible=0,
        n_checks=0,
        segment_times_s="{}",
        error="",
    )
    return row


def run_trial(settings: StudySettings, key: TrialKey) -> list[dict[str, Any]]:
    """Run one trial and return one record row per selection rule."""
    validate_key(key)
    arm, b = _bench(settings, key)
    inst = sample_instance(settings, key, arm, b)
    rows = []
    if inst is None:
        for sel in settings.selections:
            row = _base_row(key, len(b.grasps))
            row.update(selection=sel, failure_reason="no_feasible_instance")
            rows.append(row)
        return rows
    m_a_s, m_a_g = inst.start.m_a, inst.m_a_goal
    rng = np.random.default_rng([key.seed, zlib.crc32(b"random-selection"), key.trial])
    outcomes: dict[int, Outcome] = {}
    for sel in settings.selections:
        t0 = time.perf_counter()
        g = metric.select(sel, m_a_s, m_a_g, b.m_g, rng=rng)
        rank_extra = time.perf_counter() - t0
        row = _base_row(key, len(b.grasps))
        needs_goal = sel not in ("start", "random")
        row.update(
            selection=sel,
            rank_time_s=inst.rank_time_start_s + (inst.rank_time_goal_s if needs_goal else 0.0) + rank_extra,
            n_feasible=int(np.count_nonzero(m_a_s > 0)),
        )
        if g is None:
            row.update(failure_reason="no_candidate")
            rows.append(row)
            continue
        if g not in outcomes:
            gi = int(inst.goal_index[g])
            T_goal = inst.goal_options[gi] if gi >= 0 else None
            b.world.set_fixture_pose(inst.T_world_fixture)
            b.world.set_receiver_pose(inst.T_world_receiver)
            outcomes[g] = b.planner.plan_task(
                key.task,
                inst.T_world_start,
                T_goal,
                b.T_oh[g],
                b.preshapes[g],
                inst.start.solutions(g),
                seed=int(zlib.crc32(f"{key.seed}/{key.trial}/{g}".encode()) % (2**31 - 16)),
            )
        out = outcomes[g]
        row.update(
            grasp_id=int(g),
            success=bool(out.success),
            failure_reason=out.failure_reason,
            hand_disp_m=float(out.hand_disp_m),
            plan_time_s=float(out.plan_time_s),
            m_a_start=int(m_a_s[g]),
            m_a_goal=int(m_a_g[g]),
            n_checks=int(out.n_checks),
            segment_times_s=json.dumps(
                {k: round(v, 6) for k, v in out.segment_times_s.items()}, sort_keys=True
            ),
        )
        rows.append(row)
    return rows
