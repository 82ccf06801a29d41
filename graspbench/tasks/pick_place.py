"""Pick-and-place tasks: random instances and the paper's goal-pose guesses (Algorithm 1).

The object stands upright at a start pose on the table and must be put down upright at a goal
position: on the table (``on_table``, the paper's table I), on top of a box (``on_box``) or inside
an open box (``in_box``) — the variants of the paper's figure 1. The goal's yaw is free; for each
grasp, Algorithm 1 guesses it: γ is the yaw between shoulder→start and shoulder→goal projected on
the table plane, and the yaw offsets γ·i/N, i = 0..N, are tried from 0 (the least rotation) on,
keeping the first at which the grasp is feasible.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from graspbench import spatial
from graspbench.errors import ConfigError, UnknownNameError
from graspbench.tasks.sampling import SamplingRegion, TaskInstance, upright_pose
from graspbench.vocabulary import VARIANTS
from graspbench.world.scene import SceneConfig

__all__ = [
    "FIXTURE_OF_VARIANT",
    "GOAL_CLEARANCE",
    "PickPlaceConfig",
    "fixture_radius",
    "goal_pose_options",
    "place_goal",
    "referential_yaw",
    "sample_pick_place",
    "yaw_offsets",
]

FIXTURE_OF_VARIANT: dict[str, str] = {"on_table": "none", "on_box": "box", "in_box": "open_box"}
"""The fixture (:data:`~graspbench.world.scene.FIXTURES`) each pick-and-place variant needs in the world."""

GOAL_CLEARANCE = 0.02
"""Gap [m] kept between the object at its start and the footprint of the goal's fixture."""


def referential_yaw(shoulder: npt.ArrayLike, p_start: npt.ArrayLike, p_goal: npt.ArrayLike) -> float:
    """γ [rad]: signed angle from shoulder→start to shoulder→goal, both projected on the xy plane.

    Positive when the goal lies counter-clockwise (seen from above) of the start. 0 when either
    projection vanishes.
    """
    sh = np.asarray(shoulder, dtype=float)
    vs = (np.asarray(p_start, dtype=float) - sh)[:2]
    vg = (np.asarray(p_goal, dtype=float) - sh)[:2]
    if np.linalg.norm(vs) < 1e-12 or np.linalg.norm(vg) < 1e-12:
        return 0.0
    return float(np.arctan2(vs[0] * vg[1] - vs[1] * vg[0], vs @ vg))


def yaw_offsets(gamma: float, n: int) -> np.ndarray:
    """The yaw offsets γ·i/N for i = 0..N [rad], in the order Algorithm 1 tries them."""
    if int(n) != n or n <= 0:
        raise ConfigError(f"number of goal yaw steps N must be a positive integer, got {n}")
    if not np.isfinite(gamma):
        raise ConfigError(f"referential yaw gamma must be finite, got {gamma}")
    return gamma * np.arange(int(n) + 1) / int(n)


def goal_pose_options(
    T_world_start: npt.ArrayLike, p_goal: npt.ArrayLike, gamma: float, n: int
) -> np.ndarray:
    """Candidate goal poses (N+1, 4, 4): ``Rz(γ_i) · R_start`` at the goal position, upright."""
    T_s = spatial.validate_T(T_world_start, "T_world_start")
    p = np.asarray(p_goal, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise ConfigError(f"goal position must be 3 finite numbers [m], got {p_goal!r}")
    out = np.stack([spatial.make_T(spatial.rot_z(g) @ T_s[:3, :3], p) for g in yaw_offsets(gamma, n)])
    return out


@dataclass(frozen=True)
class PickPlaceConfig:
    """Sampling of pick-and-place instances.

    Attributes:
        region: Where start and goal positions are drawn (:class:`~graspbench.tasks.sampling.SamplingRegion`).
        goal_yaw_steps: N of Algorithm 1 (yaw offsets γ·i/N, i = 0..N).
    """

    region: SamplingRegion = field(default_factory=SamplingRegion)
    goal_yaw_steps: int = 8

    def __post_init__(self) -> None:
        if not isinstance(self.region, SamplingRegion):
            raise ConfigError(
                f"task.pick_place.region must be a SamplingRegion, got {type(self.region).__name__}"
            )
        yaw_offsets(0.0, self.goal_yaw_steps)


def fixture_radius(fixture: str, scene: SceneConfig) -> float:
    """Radius [m] of a fixture's footprint about its centre (0 for ``none``).

    Raises:
        UnknownNameError: for a fixture other than none, box, open_box.
    """
    if fixture == "none":
        return 0.0
    if fixture == "box":
        return float(np.hypot(*scene.box_half_extents[:2]))
    if fixture == "open_box":
        return float(np.hypot(*scene.open_box_inner[:2])) + scene.open_box_wall
    raise UnknownNameError("fixture", fixture, ("none", "box", "open_box"))


def place_goal(
    rng: np.random.Generator,
    cfg: PickPlaceConfig,
    fixture: str,
    scene: SceneConfig,
    xy_goal: npt.ArrayLike,
    T_world_start: np.ndarray,
    shoulder: npt.ArrayLike,
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    """The goal of putting an object down at a drawn point: position, fixture pose, Algorithm 1's options.

    Draws the fixture's yaw when there is one (a box, or an open box the object goes into).

    Args:
        rng: The trial's generator.
        cfg: Sampling settings (Algorithm 1's N).
        fixture: ``none``, ``box`` or ``open_box`` (:data:`FIXTURE_OF_VARIANT`).
        scene: The workcell (table top, box sizes).
        xy_goal: The goal point (2,) on the table [m].
        T_world_start: (4, 4) the object's start pose (its yaw is Algorithm 1's first option).
        shoulder: World position (3,) of the arm's shoulder [m] (γ is measured from it).

    Returns:
        ``(p_goal, T_world_fixture, goal_options)``: (3,) goal position [m], (4, 4) fixture pose or
        ``None``, (N+1, 4, 4) upright goal poses from the start's yaw towards γ.
    """
    xy_g = np.asarray(xy_goal, dtype=float)
    T_fix = None
    z_goal = scene.table_top_z + scene.clearance
    if fixture == "box":
        T_fix = upright_pose(xy_g, rng.uniform(-np.pi, np.pi), scene.table_top_z)
        z_goal = scene.table_top_z + 2 * scene.box_half_extents[2] + scene.clearance
    elif fixture == "open_box":
        T_fix = upright_pose(xy_g, rng.uniform(-np.pi, np.pi), scene.table_top_z)
        z_goal = scene.table_top_z + scene.open_box_wall + scene.clearance
    p_goal = np.array([xy_g[0], xy_g[1], z_goal])
    gamma = referential_yaw(shoulder, T_world_start[:3, 3], p_goal)
    return p_goal, T_fix, goal_pose_options(T_world_start, p_goal, gamma, cfg.goal_yaw_steps)


def sample_pick_place(
    rng: np.random.Generator,
    cfg: PickPlaceConfig,
    variant: str,
    scene: SceneConfig,
    object_radius: float,
    shoulder: npt.ArrayLike,
) -> TaskInstance | None:
    """Draw one pick-and-place instance: start pose, goal position, fixture pose, goal options.

    Draws, in this order: the start position and yaw; the goal position, at least the region's
    separation (and the fixture's footprint) away from the start; the fixture's yaw when the
    variant has one. The goal options are Algorithm 1's, from the start's yaw towards γ.

    Args:
        rng: The trial's generator.
        cfg: Sampling settings.
        variant: ``on_table``, ``on_box`` or ``in_box``.
        scene: The workcell (table top, box sizes).
        object_radius: Footprint radius of the object [m].
        shoulder: World position (3,) of the arm's shoulder [m] (γ is measured from it).

    Returns:
        The instance, or ``None`` if no goal position far enough from the start was drawn.

    Raises:
        UnknownNameError: for an unknown variant.
    """
    if variant not in FIXTURE_OF_VARIANT:
        raise UnknownNameError("pick-and-place variant", variant, VARIANTS["pick_place"])
    fixture = FIXTURE_OF_VARIANT[variant]
    region = cfg.region
    z_table = scene.table_top_z + scene.clearance
    xy_s = region.draw_point(rng, scene, object_radius)
    T_s = upright_pose(xy_s, rng.uniform(-np.pi, np.pi), z_table)
    fixture_r = fixture_radius(fixture, scene)
    xy_g = region.draw_apart(
        rng, scene, xy_s, max(object_radius, fixture_r), fixture_r + object_radius + GOAL_CLEARANCE
    )
    if xy_g is None:
        return None
    p_goal, T_fix, options = place_goal(rng, cfg, fixture, scene, xy_g, T_s, shoulder)
    return TaskInstance("pick_place", T_s, options, p_goal=p_goal, T_world_fixture=T_fix)
