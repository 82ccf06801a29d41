"""Pouring tasks: random instances and the paper's pouring goal guesses (Algorithm 3).

The poured object P starts upright on the table; a receiver R (an open container) stands
elsewhere. At the goal P is held above R with its main axis 0° to −30° below the horizontal and
its opening over R. Algorithm 3 places N poses around R at θ_i = 2π·i/N, tangent to R's rim, at
radius r_m = R.radius/2 + P.radius from R's axis and at height R.height + δ over R's bottom.

Our reading of the geometry (the paper gives the hand frame, not P's): P's main axis (bottom →
opening) points towards R's axis, tilted down by the tilt angle α, so that P's opening is over R
and P's body outside; the point of P's axis that lies P.radius behind the centre of its opening
is at the horizontal distance r_m from R's axis when P is horizontal, i.e. the opening's centre is
at r_m − P.radius·cos α (= R.radius/2 for α = 0, half way between R's axis and its rim); and the
lowest point of P's opening is δ above R's rim (the opening's centre at R.height + δ + P.radius·cos α),
so nothing dips into R. P's frame x axis is the upward normal of its main axis in the vertical
plane, which fixes P's roll; the grasps around P's axis provide the hand's variety.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from graspbench import spatial
from graspbench.errors import ConfigError
from graspbench.tasks.sampling import SamplingRegion, TaskInstance, upright_pose
from graspbench.world.objects import ObjectModel
from graspbench.world.scene import SceneConfig

__all__ = [
    "DEFAULT_TILTS",
    "RECEIVER_CLEARANCE",
    "PourConfig",
    "pour_poses",
    "pour_radius",
    "sample_pour",
]

RECEIVER_CLEARANCE = 0.05
"""Gap [m] kept between the footprints of the poured object at its start and of the receiver."""

DEFAULT_TILTS = (0.0, float(np.deg2rad(15.0)), float(np.deg2rad(30.0)))
"""Tilts of the poured object's main axis below the horizontal [rad]."""


def pour_radius(receiver_radius: float, poured_radius: float) -> float:
    """r_m = R.radius / 2 + P.radius [m]."""
    return 0.5 * float(receiver_radius) + float(poured_radius)


def pour_poses(
    p_receiver: npt.ArrayLike,
    receiver_radius: float,
    receiver_height: float,
    poured_radius: float,
    poured_height: float,
    n: int,
    tilts: npt.ArrayLike = DEFAULT_TILTS,
    delta: float = 0.03,
    rolls: npt.ArrayLike = (0.0,),
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Algorithm 3's goal guesses as poses of the poured object.

    Args:
        p_receiver: World position of the receiver's frame (centre of its bottom) [m].
        receiver_radius: R.radius [m]. receiver_height: R.height [m].
        poured_radius: P.radius [m]. poured_height: P.height (bottom to opening) [m].
        n: Number N of angles θ_i = 2π·i/N around the receiver.
        tilts: Downward tilts of P's main axis below the horizontal, each in [0, π/6] [rad].
        delta: Height δ of the lowest point of P's opening over the receiver's rim [m].
        rolls: Rotations of P about its own main axis [rad]: for a symmetric poured object the
            pouring state is the same at any roll (the paper's "manifold" of goal poses), while
            the hand's pose for a given grasp is not.

    Returns:
        ``(T_world_poured, theta, tilt)``: (N·T·K, 4, 4) poses of P's frame (bottom centre, z along
        the main axis) for N angles, T tilts and K rolls, and the angle and tilt of each, ordered
        by θ, then tilt, then roll.
    """
    if int(n) != n or n <= 0:
        raise ConfigError(f"number of pouring goal guesses N must be a positive integer, got {n}")
    tilts = np.atleast_1d(np.asarray(tilts, dtype=float))
    if (
        tilts.size == 0
        or np.any(~np.isfinite(tilts))
        or np.any(tilts < -1e-12)
        or np.any(tilts > np.pi / 6 + 1e-12)
    ):
        raise ConfigError(
            f"pouring tilts must be in [0, 30] degrees below the horizontal, got {np.rad2deg(tilts)}"
        )
    for name, v in (
        ("receiver_radius", receiver_radius),
        ("receiver_height", receiver_height),
        ("poured_radius", poured_radius),
        ("poured_height", poured_height),
    ):
        if not (np.isfinite(v) and v > 0):
            raise ConfigError(f"{name} must be positive, got {v}")
    if not (np.isfinite(delta) and delta >= 0):
        raise ConfigError(f"pouring height margin delta must be non-negative, got {delta}")
    c = np.asarray(p_receiver, dtype=float)
    r_m = pour_radius(receiver_radius, poured_radius)
    theta = 2 * np.pi * np.arange(int(n)) / int(n)
    th, ti = np.meshgrid(theta, tilts, indexing="ij")
    th, ti = th.ravel(), ti.ravel()
    radial = np.stack([np.cos(th), np.sin(th), np.zeros_like(th)], axis=-1)
    up = np.array([0.0, 0.0, 1.0])
    cos_t = np.cos(ti)[:, None]
    opening = (
        c + (r_m - poured_radius * cos_t) * radial + (receiver_height + delta + poured_radius * cos_t) * up
    )
    z_axis = -np.cos(ti)[:, None] * radial - np.sin(ti)[:, None] * up  # towards R, tilted down
    x_axis = -np.sin(ti)[:, None] * radial + np.cos(ti)[:, None] * up  # upward normal of z
    y_axis = np.cross(z_axis, x_axis)
    R = np.stack([x_axis, y_axis, z_axis], axis=-1)
    origin = opening - poured_height * z_axis
    roll = np.atleast_1d(np.asarray(rolls, dtype=float))
    if roll.size == 0 or not np.all(np.isfinite(roll)):
        raise ConfigError(f"pouring rolls must be finite angles, got {roll}")
    Rz = np.stack([spatial.rot_z(a) for a in roll])  # (K, 3, 3) about P's own z
    R_all = (R[:, None] @ Rz[None]).reshape(-1, 3, 3)
    origin_all = np.repeat(origin, roll.size, axis=0)
    return spatial.make_T(R_all, origin_all), np.repeat(th, roll.size), np.repeat(ti, roll.size)


@dataclass(frozen=True)
class PourConfig:
    """Sampling of pouring instances and Algorithm 3's goal guesses.

    Attributes:
        region: Where the poured object's start and the receiver are drawn
            (:class:`~graspbench.tasks.sampling.SamplingRegion`).
        n_guesses: N of Algorithm 3 (angles around the receiver).
        tilts_deg: Tilts of the poured object's main axis below the horizontal [deg].
        rolls_deg: Rotations of the poured object about its main axis tried at each pose [deg].
        delta: Height of the opening over the receiver's rim [m].
    """

    region: SamplingRegion = field(
        default_factory=lambda: SamplingRegion(min_separation=0.25, edge_margin=0.10)
    )
    n_guesses: int = 16
    tilts_deg: tuple[float, ...] = (0.0, 15.0, 30.0)
    rolls_deg: tuple[float, ...] = (0.0, 90.0, 180.0, 270.0)
    delta: float = 0.03

    def __post_init__(self) -> None:
        if not isinstance(self.region, SamplingRegion):
            raise ConfigError(f"task.pour.region must be a SamplingRegion, got {type(self.region).__name__}")
        if int(self.n_guesses) != self.n_guesses or self.n_guesses <= 0:
            raise ConfigError(f"task.pour.n_guesses (N) must be a positive integer, got {self.n_guesses}")
        t = np.asarray(self.tilts_deg, dtype=float)
        if t.size == 0 or np.any(t < 0) or np.any(t > 30):
            raise ConfigError(f"task.pour.tilts_deg must be within [0, 30], got {list(self.tilts_deg)}")
        r = np.asarray(self.rolls_deg, dtype=float)
        if r.size == 0 or not np.all(np.isfinite(r)):
            raise ConfigError(
                f"task.pour.rolls_deg must be one or more finite angles, got {list(self.rolls_deg)}"
            )
        if not (np.isfinite(self.delta) and self.delta >= 0):
            raise ConfigError(f"task.pour.delta must be non-negative, got {self.delta}")

    @property
    def rolls(self) -> np.ndarray:
        """Rolls in [rad]."""
        return np.deg2rad(np.asarray(self.rolls_deg, dtype=float))

    @property
    def tilts(self) -> np.ndarray:
        """Tilts in [rad]."""
        return np.deg2rad(np.asarray(self.tilts_deg, dtype=float))


def sample_pour(
    rng: np.random.Generator,
    cfg: PourConfig,
    scene: SceneConfig,
    poured: ObjectModel,
    receiver: ObjectModel,
    shoulder: npt.ArrayLike,
) -> TaskInstance | None:
    """Draw one pouring instance: the poured object's start pose, the receiver's pose, goal options.

    Draws, in this order: the start position and yaw; the receiver's position, at least the
    region's separation (and both footprints) away from the start; the receiver's yaw. The goal
    options are Algorithm 3's poses around the receiver, those nearest the shoulder (on the robot's
    side of the receiver) first.

    Args:
        rng: The trial's generator.
        cfg: Sampling and goal-guess settings.
        scene: The workcell (table top).
        poured: The poured object (radius, height).
        receiver: The receiving object (radius, height).
        shoulder: World position (3,) of the arm's shoulder [m].

    Returns:
        The instance, or ``None`` if no receiver position far enough from the start was drawn.
    """
    region = cfg.region
    z_table = scene.table_top_z + scene.clearance
    xy_s = region.draw_point(rng, scene, poured.radius)
    T_s = upright_pose(xy_s, rng.uniform(-np.pi, np.pi), z_table)
    xy_r = region.draw_apart(
        rng, scene, xy_s, receiver.radius, receiver.radius + poured.radius + RECEIVER_CLEARANCE
    )
    if xy_r is None:
        return None
    T_rec = upright_pose(xy_r, rng.uniform(-np.pi, np.pi), z_table)
    options, _, _ = pour_poses(
        T_rec[:3, 3],
        receiver.radius,
        receiver.height,
        poured.radius,
        poured.height,
        cfg.n_guesses,
        cfg.tilts,
        cfg.delta,
        cfg.rolls,
    )
    d = np.linalg.norm(options[:, :3, 3] - np.asarray(shoulder, dtype=float), axis=1)
    options = options[np.argsort(d, kind="stable")]
    return TaskInstance("pour", T_s, options, T_world_receiver=T_rec)
