"""Random task instances on the table: the sampling region both tasks share, and the instance.

Both tasks draw their objects the same way: a first point of the region that lies far enough
inside the table top for the object standing there, then a second point (the pick-and-place goal
or the pouring receiver) at least a separation away from the first. :class:`SamplingRegion` holds
those settings once; each task turns the points into a :class:`TaskInstance` (poses only).

In configs the region's fields keep their flat task keys (``task.pick_place.region_x``, ...):
see :data:`REGION_KEYS`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
import numpy.typing as npt

from graspbench import spatial
from graspbench.errors import ConfigError
from graspbench.world.scene import SceneConfig

__all__ = ["REGION_KEYS", "SamplingRegion", "TaskInstance", "upright_pose"]

REGION_KEYS: MappingProxyType[str, str] = MappingProxyType(
    {
        "region_x": "x",
        "region_y": "y",
        "min_separation": "min_separation",
        "edge_margin": "edge_margin",
        "max_resample": "max_resample",
    }
)
"""Config key of each :class:`SamplingRegion` field (a task section's flat keys) → field name."""

_POINT_DRAWS = 1000
"""Draws of one point before the region is declared off the table."""
_APART_DRAWS = 200
"""Draws of a second point before an instance draw is given up (the trial draws again)."""


@dataclass(frozen=True)
class SamplingRegion:
    """Where a task's objects are drawn on the table (lengths [m]).

    Attributes:
        x: (min, max) world x of the drawn positions [m].
        y: (min, max) world y of the drawn positions [m].
        min_separation: Least horizontal distance between the two points of an instance [m].
        edge_margin: Least distance [m] between the table's edges and the footprint of an object
            drawn there (its radius around the point).
        max_resample: Instances drawn at most before a trial gives up (``no_feasible_instance``).
    """

    x: tuple[float, float] = (0.35, 0.80)
    y: tuple[float, float] = (-0.70, 0.15)
    min_separation: float = 0.20
    edge_margin: float = 0.08
    max_resample: int = 50

    def __post_init__(self) -> None:
        for key, (lo, hi) in (("region_x", self.x), ("region_y", self.y)):
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                raise ConfigError(f"{key} must be (min, max) with min < max, got {(lo, hi)}")
        for key in ("min_separation", "edge_margin"):
            v = getattr(self, key)
            if not (np.isfinite(v) and v >= 0):
                raise ConfigError(f"{key} must be non-negative, got {v}")
        if self.max_resample <= 0:
            raise ConfigError(f"max_resample must be positive, got {self.max_resample}")

    # ------------------------------------------------------------------ config keys
    @classmethod
    def from_flat(cls, values: Mapping[str, Any], section: str) -> SamplingRegion:
        """The region of a task's flat config section (keys of :data:`REGION_KEYS`, others ignored).

        Args:
            values: The section, e.g. the mapping at ``task.pick_place``.
            section: Its dotted name, prefixed to error messages (``task.pick_place``).

        Raises:
            ConfigError: naming ``<section>.<key>``.
        """
        kwargs = {f: values[k] for k, f in REGION_KEYS.items() if k in values}
        for f in ("x", "y"):
            if f in kwargs:
                kwargs[f] = tuple(kwargs[f])
        try:
            return cls(**kwargs)
        except ConfigError as e:
            raise ConfigError(f"{section}.{e}") from None

    def to_flat(self) -> dict[str, Any]:
        """The region as flat config keys (:data:`REGION_KEYS`)."""
        return {k: getattr(self, f) for k, f in REGION_KEYS.items()}

    def check_on_table(self, scene: SceneConfig, section: str) -> None:
        """Refuse a region with no point on the table top at ``edge_margin`` from its edges.

        Args:
            scene: The workcell (table centre and size).
            section: Dotted config name of the task (``task.pour``), named in the message.

        Raises:
            ConfigError: one line giving the region and the table's extent.
        """
        centre, half = np.asarray(scene.table_center), np.asarray(scene.table_size) / 2
        lo = np.maximum([self.x[0], self.y[0]], centre - half + self.edge_margin)
        hi = np.minimum([self.x[1], self.y[1]], centre + half - self.edge_margin)
        if np.any(lo > hi):
            (x0, y0), (x1, y1) = centre - half, centre + half
            raise ConfigError(
                f"{section}.region_x {tuple(self.x)} / region_y {tuple(self.y)} lie off "
                f"the table top (x {x0:.3f}..{x1:.3f}, y {y0:.3f}..{y1:.3f} m, "
                f"edge margin {self.edge_margin} m)"
            )

    # ------------------------------------------------------------------ drawing
    def draw_point(self, rng: np.random.Generator, scene: SceneConfig, radius: float) -> np.ndarray:
        """A uniform point (2,) [m] of the region whose disc of ``radius`` keeps ``edge_margin`` to the edges.

        Draws x, then y, until the point lies on the table.

        Args:
            rng: The trial's generator.
            scene: The workcell (table top).
            radius: Footprint radius of the object standing at the point [m].

        Raises:
            ConfigError: if no draw lies on the table (the region is too close to its edge).
        """
        margin = self.edge_margin + radius
        for _ in range(_POINT_DRAWS):
            xy = np.array([rng.uniform(*self.x), rng.uniform(*self.y)])
            if scene.on_table(xy, margin):
                return xy
        raise ConfigError(
            f"no point of the sampling region x {tuple(self.x)}, y {tuple(self.y)} lies {margin:.3f} m "
            f"inside the table's edges (check task.*.region_x / region_y / edge_margin)"
        )

    def draw_apart(
        self,
        rng: np.random.Generator,
        scene: SceneConfig,
        anchor: npt.ArrayLike,
        radius: float,
        clearance: float,
    ) -> np.ndarray | None:
        """A second point (2,) [m] at least ``max(min_separation, clearance)`` from ``anchor``.

        Args:
            rng: The trial's generator.
            scene: The workcell (table top).
            anchor: The first point (2,) [m].
            radius: Footprint radius of what stands at the second point [m] (see :meth:`draw_point`).
            clearance: Separation the two footprints need [m], when larger than ``min_separation``.

        Returns:
            The point, or ``None`` when a bounded number of draws found none far enough.
        """
        return self.draw_apart_all(rng, scene, [(anchor, clearance)], radius)

    def draw_apart_all(
        self,
        rng: np.random.Generator,
        scene: SceneConfig,
        anchors: Sequence[tuple[npt.ArrayLike, float]],
        radius: float,
    ) -> np.ndarray | None:
        """A point (2,) [m] at least ``max(min_separation, clearance)`` from each ``(anchor, clearance)``.

        :meth:`draw_apart` with several points to keep away from (e.g. a start and a receiver).

        Returns:
            The point, or ``None`` when a bounded number of draws found none far enough.
        """
        need = [(np.asarray(a, dtype=float), max(self.min_separation, c)) for a, c in anchors]
        for _ in range(_APART_DRAWS):
            xy = self.draw_point(rng, scene, radius)
            if all(np.linalg.norm(xy - a) >= sep for a, sep in need):
                return xy
        return None


def upright_pose(xy: npt.ArrayLike, yaw: float, z: float) -> np.ndarray:
    """Pose (4, 4) of an object standing upright at ``xy`` [m], height ``z`` [m], turned by ``yaw`` [rad]."""
    p = np.asarray(xy, dtype=float)
    return spatial.make_T(spatial.rot_z(yaw), [p[0], p[1], z])


@dataclass(frozen=True, eq=False)
class TaskInstance:
    """One random task instance: poses only (lengths [m]).

    Attributes:
        task: ``pick_place``, ``pour`` or ``multi_step``.
        T_world_start: (4, 4) start pose of the manipulated object.
        goal_options: (K, 4, 4) goal poses in the order the goal guesses try them (Algorithm 1's
            yaw offsets, or Algorithm 3's poses around the receiver): of the object, or of the hand
            when ``goal_frame`` is ``hand`` (each grasp then implies its own object poses).
        p_goal: (3,) position [m] where the object is put down (pick-and-place, the last step of a
            multi-step task); ``None`` for pouring.
        T_world_fixture: (4, 4) pose of the box of an ``on_box`` / ``in_box`` goal, else ``None``.
        T_world_receiver: (4, 4) pose of the pouring receiver, else ``None``.
        goal_frame: ``object`` or ``hand``: what ``goal_options`` place.
        later_goal_options: The options of each further goal state of a multi-step task, in step
            order ((K_i, 4, 4) poses of the object each); empty for a two-step task.
        steps: The goal steps of a multi-step task (:data:`~graspbench.vocabulary.STEPS`); empty
            for a two-step task.
    """

    task: str
    T_world_start: np.ndarray
    goal_options: np.ndarray
    p_goal: np.ndarray | None = None
    T_world_fixture: np.ndarray | None = None
    T_world_receiver: np.ndarray | None = None
    goal_frame: str = "object"
    later_goal_options: tuple[np.ndarray, ...] = ()
    steps: tuple[str, ...] = ()

    @property
    def n_goals(self) -> int:
        """Number of goal states (1 for a two-step task)."""
        return 1 + len(self.later_goal_options)
