"""Pick-and-place tasks: random instances and the paper's goal-pose guesses (Algorithm 1).

The object stands upright at a start pose on the table and must be put down upright at a goal
position: on the table (``on_table``, the paper's table I), on top of a box (``on_box``) or inside
an open box (``in_box``) — the variants of the paper's figure 1. The goal's yaw is free; for each
grasp, Algorithm 1 guesses it: γ is the yaw between shoulder→start and shoulder→goal projected on
the table plane, and the yaw offsets γ·i/N, i = 0..N, are tried from 0 (the least rotation) on,
keeping the first at which the grasp is feasible.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from graspbench import spatial
from graspbench.errors import ConfigError, UnknownNameError

VARIANTS = ("on_table", "on_box", "in_box")


def validate_sampling(
    section: str, region_x: tuple[float, float], region_y: tuple[float, float], max_resample: int
) -> None:
    """Check a task's sampling region (min, max) pairs [m] and its resample count.

    Raises:
        ConfigError: naming ``section`` (e.g. ``task.pour``) and the bad key.
    """
    for name, (lo, hi) in (("region_x", region_x), ("region_y", region_y)):
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise ConfigError(f"{section}.{name} must be (min, max) with min < max, got {(lo, hi)}")
    if max_resample <= 0:
        raise ConfigError(f"{section}.max_resample must be positive, got {max_resample}")


FIXTURE_OF_VARIANT = {"on_table": "none", "on_box": "box", "in_box": "open_box"}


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
    """Sampling of pick-and-place instances (lengths [m], angles [rad]).

    Attributes:
        variant: on_table | on_box | in_box.
        region_x: (min, max) world x of start and goal positions.
        region_y: (min, max) world y of start and goal positions.
        min_separation: Minimum horizontal distance between start and goal.
        edge_margin: Minimum distance of an object's centre from the table's edges.
        goal_yaw_steps: N of Algorithm 1.
        max_resample: Draws allowed to find an instance whose start has a feasible grasp.
    """

    variant: str = "on_table"
    region_x: tuple[float, float] = (0.35, 0.80)
    region_y: tuple[float, float] = (-0.70, 0.15)
    min_separation: float = 0.20
    edge_margin: float = 0.08
    goal_yaw_steps: int = 8
    max_resample: int = 50

    def __post_init__(self) -> None:
        if self.variant not in VARIANTS:
            raise UnknownNameError("pick-and-place variant", self.variant, VARIANTS)
        yaw_offsets(0.0, self.goal_yaw_steps)
        validate_sampling("task.pick_place", self.region_x, self.region_y, self.max_resample)
        if not (self.min_separation >= 0 and self.edge_margin >= 0):
            raise ConfigError(
                "task.pick_place.min_separation and task.pick_place.edge_margin must be non-negative"
            )

    @property
    def fixture(self) -> str:
        """The fixture the variant needs in the world."""
        return FIXTURE_OF_VARIANT[self.variant]
