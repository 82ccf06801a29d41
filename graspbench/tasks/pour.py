"""Pouring tasks: random instances, the paper's pouring goal guesses (Algorithm 3), the tilt into them.

The poured object P starts upright on the table; a receiver R (an open container) stands
elsewhere. At the goal P is held above R with its main axis 0° to −30° below the horizontal and
its opening over R. Algorithm 3 places N poses around R at θ_i = 2π·i/N, tangent to R's rim, at
radius r_m = R.radius/2 + P.radius from R's axis and at height R.height + δ over R's bottom.

Our reading of the geometry (the paper gives the hand frame, not P's): P's main axis (bottom →
opening) points towards R's axis, tilted down by the tilt angle α; P's frame x axis is the upward
normal of the main axis in the vertical plane (the roll about the axis is free, ``rolls``). The
paper's placement puts the centre of P's opening at the horizontal distance r_m − P.radius·cos α
from R's axis (half way between R's axis and its rim for a horizontal P). Two requirements of an
actual pour then move that guess (:func:`pour_poses`):

- *The content falls into R.* The opening's lowest rim point (the lip the content leaves by) lies
  inside R's inner rim, ``rim_margin`` in from it, and δ above R's rim; when it fits, the whole rim
  of the opening, seen from above, lies inside that circle too. The opening's centre slides along
  the ray of θ_i to the nearest such place.
- *Nothing of P dips into R or the table.* Every point of P over R's footprint stays
  ``clearance`` above R's rim, and every point ``clearance`` above R's bottom (the table); P is
  raised until it does.

Tilts are at least ``min_pour_tilt_deg`` past the horizontal (:class:`PourConfig`), so that the
content runs out at the pouring pose. :func:`tilt_path` is the motion into it: P is carried
upright (its axis vertical) to a pre-pour pose above R and turned about the horizontal axis
through its lip, the lip going straight down to its place at the pouring pose only as fast as the
clearances allow. :func:`emptying_path` goes on from the pouring pose, as a person empties a
container: turning further about the same lip (which stays where it is) up to a maximum tilt
(:class:`EmptyingTilt`), as long as the opening stays over the receiver's inner rim and the object
clear of the receiver and the table.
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
    "GOAL_MODELS",
    "RECEIVER_CLEARANCE",
    "EmptyingTilt",
    "PourConfig",
    "PourGeometry",
    "clearance_deficit",
    "emptying_path",
    "hand_goal_frames",
    "hand_goal_object_poses",
    "pour_poses",
    "pour_radius",
    "sample_pour",
    "tilt_below_horizontal",
    "tilt_path",
]

RECEIVER_CLEARANCE = 0.05
"""Gap [m] kept between the footprints of the poured object at its start and of the receiver."""

DEFAULT_TILTS = (float(np.deg2rad(20.0)), float(np.deg2rad(25.0)), float(np.deg2rad(30.0)))
"""Tilts of the poured object's main axis below the horizontal [rad]."""

GOAL_MODELS = ("object", "hand")
"""Readings of Algorithm 3: ``object`` places the poured object around the receiver and lets the grasp
decide the hand (:func:`pour_poses`); ``hand`` places the hand as the paper's algorithm prints it and
lets the grasp decide the object (:func:`hand_goal_frames`, :func:`hand_goal_object_poses`)."""

MAX_TILT = float(np.deg2rad(30.0))
"""The paper's largest tilt of the main axis below the horizontal [rad]."""

_UP = np.array([0.0, 0.0, 1.0])
_RIM_POINTS = 32  # points on the rim of the poured object's opening
_TILT_SAMPLE = float(np.deg2rad(0.5))  # tilt grid on which tilt_path's clearances are computed [rad]
_OUTLINE_SPACING = 0.01  # largest gap between the outline points along the object's mesh edges [m]


def pour_radius(receiver_radius: float, poured_radius: float) -> float:
    """r_m = R.radius / 2 + P.radius [m]."""
    return 0.5 * float(receiver_radius) + float(poured_radius)


@dataclass(frozen=True, eq=False)
class PourGeometry:
    """The shapes a pouring pose depends on (lengths [m], each object in its own frame).

    Attributes:
        rim: (K, 3) points on the rim of the poured object's opening (its top ring).
        outline: (V, 3) points of the poured object's surface (and of whatever moves with it).
        poured_radius: P.radius, the footprint radius of the poured object.
        poured_height: P.height, from its bottom to its opening.
        receiver_radius: R.radius, the outer radius of the receiver (its footprint).
        receiver_inner_radius: Inner radius of the receiver at its rim.
        receiver_height: R.height, its rim over its bottom.
        outline_gap: Largest distance of a point of the surface from the nearest outline point
            [m]; the clearance checks keep this much more clearance.
    """

    rim: np.ndarray = field(repr=False)
    outline: np.ndarray = field(repr=False)
    poured_radius: float
    poured_height: float
    receiver_radius: float
    receiver_inner_radius: float
    receiver_height: float
    outline_gap: float = 0.0

    def __post_init__(self) -> None:
        for name in ("rim", "outline"):
            P = np.asarray(getattr(self, name), dtype=float)
            if P.ndim != 2 or P.shape[1] != 3 or P.shape[0] == 0 or not np.all(np.isfinite(P)):
                raise ConfigError(f"pouring geometry: {name} must be finite (n, 3) points [m], got {P.shape}")
            object.__setattr__(self, name, P)
        for name in ("poured_radius", "poured_height", "receiver_radius", "receiver_inner_radius",
                     "receiver_height"):  # fmt: skip
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ConfigError(f"{name} must be positive, got {v}")
        if not (np.isfinite(self.outline_gap) and self.outline_gap >= 0):
            raise ConfigError(f"outline_gap must be non-negative, got {self.outline_gap}")
        if self.receiver_inner_radius > self.receiver_radius:
            raise ConfigError(
                f"receiver_inner_radius ({self.receiver_inner_radius}) exceeds receiver_radius "
                f"({self.receiver_radius})"
            )

    @classmethod
    def of(cls, poured: ObjectModel, receiver: ObjectModel) -> PourGeometry:
        """The geometry of a catalog pair: P's top ring and mesh, R's outer and inner rim.

        The inner rim of an open receiver is its outer rim less the wall thickness measured normal
        to the wall; a receiver without an opening offers its whole top (inner radius = radius).
        """
        H = poured.height
        ax, ay = poured.width_at(H)
        t = 2 * np.pi * np.arange(_RIM_POINTS) / _RIM_POINTS
        rim = np.column_stack([ax * np.cos(t), ay * np.sin(t), np.full(t.size, H)])
        h = receiver.height
        r_top = float(receiver.width_at(h)[0])
        inner = r_top
        if receiver.opening:
            dz = 1e-3 * h
            slope = (r_top - float(receiver.width_at(h - dz)[0])) / dz
            inner = r_top - float(receiver.size["wall_thickness"]) * float(np.sqrt(1.0 + slope**2))
        return cls(
            rim=rim,
            outline=_outline(poured),
            poured_radius=poured.radius,
            poured_height=H,
            receiver_radius=receiver.radius,
            receiver_inner_radius=inner,
            receiver_height=h,
            outline_gap=_OUTLINE_SPACING,
        )

    @classmethod
    def cylinders(
        cls,
        receiver_radius: float,
        receiver_height: float,
        poured_radius: float,
        poured_height: float,
        receiver_wall: float = 0.003,
    ) -> PourGeometry:
        """The geometry of a cylinder poured into a cylindrical cup (sizes [m]; for tests and sketches)."""
        for name, v in (("receiver_radius", receiver_radius), ("receiver_height", receiver_height),
                        ("poured_radius", poured_radius), ("poured_height", poured_height)):  # fmt: skip
            if not (np.isfinite(v) and v > 0):
                raise ConfigError(f"{name} must be positive, got {v}")
        t = 2 * np.pi * np.arange(_RIM_POINTS) / _RIM_POINTS
        ring = np.column_stack([poured_radius * np.cos(t), poured_radius * np.sin(t), np.zeros(t.size)])
        z = np.linspace(0.0, poured_height, int(np.ceil(poured_height / _OUTLINE_SPACING)) + 1)
        disc = np.linspace(0.0, 1.0, int(np.ceil(poured_radius / _OUTLINE_SPACING)) + 1)[:, None, None]
        caps = (disc * ring[None]).reshape(-1, 3)
        up = np.array([0.0, 0.0, poured_height])
        wall = (ring[None] + z[:, None, None] * np.array([0.0, 0.0, 1.0])).reshape(-1, 3)
        return cls(
            rim=ring + up,
            outline=np.vstack([wall, caps, caps + up]),
            outline_gap=_OUTLINE_SPACING,
            poured_radius=poured_radius,
            poured_height=poured_height,
            receiver_radius=receiver_radius,
            receiver_inner_radius=receiver_radius - receiver_wall,
            receiver_height=receiver_height,
        )


_OUTLINES: dict[int, tuple[object, np.ndarray]] = {}
"""Outline points per shape geometry (keyed by the cached geometry's id, which the entry keeps alive)."""


def _outline(obj: ObjectModel) -> np.ndarray:
    """Points [m] of an object's surface no farther than _OUTLINE_SPACING apart along its mesh edges.

    The mesh's vertices alone would leave long edges unchecked (a straight wall has only its top
    and bottom rings); the points along every edge also bound the thin faces between them.
    """
    geometry = obj.geometry
    hit = _OUTLINES.get(id(geometry))
    if hit is not None and hit[0] is geometry:
        return hit[1]
    mesh = geometry.mesh
    V = np.asarray(mesh.vertices, dtype=float)
    E = np.asarray(mesh.edges_unique, dtype=int)
    a, ab = V[E[:, 0]], V[E[:, 1]] - V[E[:, 0]]
    n = np.maximum(1, np.ceil(np.linalg.norm(ab, axis=1) / _OUTLINE_SPACING)).astype(int)
    edge = np.repeat(np.arange(len(E)), n - 1)
    k = np.arange(int(np.sum(n - 1))) - np.repeat(np.cumsum(n - 1) - (n - 1), n - 1) + 1
    points = np.vstack([V, a[edge] + (k / n[edge])[:, None] * ab[edge]])
    points.setflags(write=False)
    _OUTLINES[id(geometry)] = (geometry, points)
    return points


def clearance_deficit(
    W: npt.ArrayLike, p_receiver: npt.ArrayLike, geometry: PourGeometry, clearance: float
) -> np.ndarray:
    """How far [m] poses of the poured object must rise to clear the receiver and the table.

    A point over the receiver's footprint (within ``receiver_radius + clearance`` of its axis)
    must be ``clearance`` above its rim; every point ``clearance`` above the receiver's bottom,
    which stands on the table. The clearance is widened by the outline's gap, so that the parts
    of the surface between the outline points clear too.

    Args:
        W: (..., V, 3) world points of the poured object's outline, per pose [m].
        p_receiver: World position (3,) of the receiver's frame (centre of its bottom) [m].
        geometry: The pair's geometry.
        clearance: Vertical clearance [m].

    Returns:
        (...) rises [m], 0 where the pose is clear.
    """
    P = np.asarray(W, dtype=float)
    c = np.asarray(p_receiver, dtype=float)
    margin = clearance + geometry.outline_gap
    # A point's rise is (c_z + floor + margin) - z with floor = receiver height over its footprint,
    # else 0: one of two constants less z. Rounding is monotone, so the largest rise of each group
    # is its constant less the group's lowest z (the lowest of all points for the outer constant:
    # a point over the footprint rises more under the inner one). The same values as evaluating
    # every point, without the per-point rises.
    z = P[..., 2]
    dx, dy = P[..., 0] - c[0], P[..., 1] - c[1]
    over = np.sqrt(dx * dx + dy * dy) < geometry.receiver_radius + margin
    k_over = c[2] + geometry.receiver_height + margin
    k_off = c[2] + margin
    z_over = np.where(over, z, np.inf).min(axis=-1, initial=np.inf)
    need = np.maximum(k_off - z.min(axis=-1, initial=np.inf), k_over - z_over)
    return np.maximum(need, 0.0)


_POSES_PER_CHUNK = 16  # poses whose outline points are evaluated together (temporaries in cache)
_CLEAR_TOL = 1e-9  # [m] room above the receiver's rim for a pose to be clear by its hull alone

_HULLS: dict[int, tuple[np.ndarray, np.ndarray]] = {}
"""Convex hull vertices of an outline, keyed by the outline array's id (the entry keeps it alive)."""


def _hull(outline: np.ndarray) -> np.ndarray:
    """The outline's points on its convex hull (all of them when it has no 3-D hull)."""
    hit = _HULLS.get(id(outline))
    if hit is not None and hit[0] is outline:
        return hit[1]
    from scipy.spatial import ConvexHull, QhullError

    try:
        vertices = np.ascontiguousarray(outline[ConvexHull(outline).vertices])
    except (QhullError, ValueError):
        vertices = outline
    _HULLS[id(outline)] = (outline, vertices)
    return vertices


def _posed_deficit(
    outline: np.ndarray,
    R: np.ndarray,
    t: np.ndarray,
    p_receiver: npt.ArrayLike,
    geometry: PourGeometry,
    clearance: float,
) -> np.ndarray:
    """:func:`clearance_deficit` of the outline posed at (P, 3, 3) rotations and (P, 3) origins,
    a few poses at a time (the same values, without the (P, V, 3) array of all points at once).

    A pose whose lowest hull vertex is above the receiver's rim plus the clearances (the higher of
    the two floors) rises by exactly 0 and is not evaluated point by point: the lowest point of a
    point set is a vertex of its hull, and the room asked (:data:`_CLEAR_TOL`) is far above the
    rounding of one point's height.
    """
    out = np.zeros(R.shape[0])
    c = np.asarray(p_receiver, dtype=float)
    floor = c[2] + geometry.receiver_height + clearance + geometry.outline_gap
    z_low = (_hull(outline) @ R[:, 2, :].T).min(axis=0, initial=np.inf) + t[:, 2]
    rest = np.nonzero(~(z_low >= floor + _CLEAR_TOL))[0]
    for i in range(0, rest.size, _POSES_PER_CHUNK):
        k = rest[i : i + _POSES_PER_CHUNK]
        W = outline @ R[k].transpose(0, 2, 1) + t[k, None]
        out[k] = clearance_deficit(W, c, geometry, clearance)
    return out


def _check_tilts(tilts: np.ndarray) -> None:
    if (
        tilts.size == 0
        or np.any(~np.isfinite(tilts))
        or np.any(tilts < -1e-12)
        or np.any(tilts > MAX_TILT + 1e-12)
    ):
        raise ConfigError(
            f"pouring tilts must be in [0, 30] degrees below the horizontal, got {np.rad2deg(tilts)}"
        )


def _span(b: np.ndarray, e2: np.ndarray, rho: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Interval of d with |d·u + e| ≤ ρ, from b = u·e and e2 = |e|² (elementwise); and where it exists."""
    disc = b**2 - e2 + rho**2
    root = np.sqrt(np.maximum(disc, 0.0))
    return -b - root, -b + root, disc >= 0.0


def pour_poses(
    p_receiver: npt.ArrayLike,
    geometry: PourGeometry,
    n: int,
    tilts: npt.ArrayLike = DEFAULT_TILTS,
    delta: float = 0.03,
    rolls: npt.ArrayLike = (0.0,),
    rim_margin: float = 0.01,
    clearance: float = 0.01,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Algorithm 3's goal guesses as poses of the poured object, moved to pour (see the module docstring).

    Args:
        p_receiver: World position of the receiver's frame (centre of its bottom) [m].
        geometry: Shapes of the poured object and the receiver.
        n: Number N of angles θ_i = 2π·i/N around the receiver.
        tilts: Downward tilts of P's main axis below the horizontal, each in [0, π/6] [rad].
        delta: Height δ of the lowest point of P's opening over the receiver's rim [m].
        rolls: Rotations of P about its own main axis [rad]: for a symmetric poured object the
            pouring state is the same at any roll (the paper's "manifold" of goal poses), while
            the hand's pose for a given grasp is not.
        rim_margin: How far inside the receiver's inner rim the opening's rim stays, seen from
            above [m].
        clearance: Height [m] of the poured object over the receiver's rim (where over it) and
            over the table.

    Returns:
        ``(T_world_poured, theta, tilt)``: (N·T·K, 4, 4) poses of P's frame (bottom centre, z along
        the main axis) for N angles, T tilts and K rolls, and the angle and tilt of each, ordered
        by θ, then tilt, then roll.

    Raises:
        ConfigError: for a bad N, tilt, roll or margin, or a receiver whose inner rim is no wider
            than the margin.
    """
    if int(n) != n or n <= 0:
        raise ConfigError(f"number of pouring goal guesses N must be a positive integer, got {n}")
    tilts = np.atleast_1d(np.asarray(tilts, dtype=float))
    _check_tilts(tilts)
    roll = np.atleast_1d(np.asarray(rolls, dtype=float))
    if roll.size == 0 or not np.all(np.isfinite(roll)):
        raise ConfigError(f"pouring rolls must be finite angles, got {roll}")
    for name, v in (("delta", delta), ("rim_margin", rim_margin), ("clearance", clearance)):
        if not (np.isfinite(v) and v >= 0):
            raise ConfigError(f"pouring {name} must be non-negative, got {v}")
    g = geometry
    rho = g.receiver_inner_radius - rim_margin
    if rho <= 0:
        raise ConfigError(
            f"the receiver's inner rim ({g.receiver_inner_radius:.4f} m) leaves no room inside the "
            f"pouring rim margin ({rim_margin} m)"
        )
    c = np.asarray(p_receiver, dtype=float)
    theta = 2 * np.pi * np.arange(int(n)) / int(n)
    th, ti, ro = (a.ravel() for a in np.meshgrid(theta, tilts, roll, indexing="ij"))
    radial = np.stack([np.cos(th), np.sin(th), np.zeros_like(th)], axis=-1)
    z_axis = -np.cos(ti)[:, None] * radial - np.sin(ti)[:, None] * _UP  # towards R, tilted down
    x_axis = -np.sin(ti)[:, None] * radial + np.cos(ti)[:, None] * _UP  # upward normal of z
    R0 = np.stack([x_axis, np.cross(z_axis, x_axis), z_axis], axis=-1)
    R = R0 @ np.stack([spatial.rot_z(a) for a in ro])  # the roll about P's own z

    # Rim points about the opening's centre, in world axes (C, K, 3); the lowest is the lip.
    o_rel = g.poured_height * R[:, :, 2]
    e = np.einsum("cij,kj->cki", R, g.rim) - o_rel[:, None]
    lip = np.argmin(e[..., 2], axis=1)
    # Where along the ray of θ the opening's centre may be: every rim point inside ρ if possible,
    # else the lip alone.
    b = np.einsum("ckj,cj->ck", e[..., :2], radial[:, :2])
    lo, hi, ok = _span(b, np.sum(e[..., :2] ** 2, axis=-1), rho)
    whole = ok.all(axis=1) & (lo.max(axis=1) <= hi.min(axis=1))
    rows = np.arange(len(th))
    lo_sel = np.where(whole, lo.max(axis=1), lo[rows, lip])
    hi_sel = np.where(whole, hi.min(axis=1), hi[rows, lip])
    d_paper = pour_radius(g.receiver_radius, g.poured_radius) - g.poured_radius * np.cos(ti)
    d = np.clip(d_paper, lo_sel, hi_sel)
    opening = c + d[:, None] * radial
    opening[:, 2] = c[2] + g.receiver_height + delta - e[rows, lip, 2]
    origin = opening - o_rel
    origin[:, 2] += _posed_deficit(g.outline, R, origin, c, g, clearance)
    return spatial.make_T(R, origin), th, ti


def hand_goal_frames(
    p_receiver: npt.ArrayLike, geometry: PourGeometry, n: int, delta: float = 0.03
) -> np.ndarray:
    """Algorithm 3 as the paper prints it: N hand frames around the receiver, before the tilt.

    At θ_i = 2π·i/N the hand's origin is at r_m = R.radius/2 + P.radius from R's axis and
    R.height + δ over R's bottom; its x axis points at R's axis, (−cos θ, −sin θ, 0), its
    approach axis z is the tangent of R's perimeter, (sin θ, −cos θ, 0), and y = z × x points
    down. The grasp, not the algorithm, then decides where the poured object is.

    Args:
        p_receiver: World position (3,) of the receiver's frame (centre of its bottom) [m].
        geometry: Shapes of the poured object and the receiver.
        n: Number N of angles around the receiver.
        delta: Height δ of the hand over the receiver's rim [m].

    Returns:
        (N, 4, 4) poses T_world_hand, ordered by θ.
    """
    if int(n) != n or n <= 0:
        raise ConfigError(f"number of pouring goal guesses N must be a positive integer, got {n}")
    if not (np.isfinite(delta) and delta >= 0):
        raise ConfigError(f"pouring delta must be non-negative, got {delta}")
    c = np.asarray(p_receiver, dtype=float)
    theta = 2 * np.pi * np.arange(int(n)) / int(n)
    ct, st, zero = np.cos(theta), np.sin(theta), np.zeros(theta.size)
    x = np.stack([-ct, -st, zero], axis=-1)
    z = np.stack([st, -ct, zero], axis=-1)
    R = np.stack([x, np.cross(z, x), z], axis=-1)
    r_m = pour_radius(geometry.receiver_radius, geometry.poured_radius)
    p = c + np.stack([r_m * ct, r_m * st, np.full(theta.size, geometry.receiver_height + delta)], axis=-1)
    return spatial.make_T(R, p)


def hand_goal_object_poses(
    T_world_hand: npt.ArrayLike,
    T_object_hand: npt.ArrayLike,
    geometry: PourGeometry,
    p_receiver: npt.ArrayLike,
    tilts: npt.ArrayLike = DEFAULT_TILTS,
    clearance: float = 0.01,
) -> tuple[np.ndarray, np.ndarray]:
    """The tilt of Algorithm 3's hand frames, and where each grasp then puts the poured object.

    The hand turns about its approach axis (the tangent of R's perimeter: the one rotation that
    keeps the frame the algorithm chose) until the grasped object's main axis points down by the
    tilt α below the horizontal, its opening towards R's axis. A grasp whose main axis makes an
    angle of less than α with the plane normal to the approach axis cannot tilt so at that frame
    (a top grasp, whose main axis is the approach axis, never can). Where the held object would
    dip into R or the table (the paper's height leaves that open), hand and object rise together
    by the least height that keeps every point of the object ``clearance`` over R's rim and the
    table (:func:`clearance_deficit`).

    Args:
        T_world_hand: (K, 4, 4) hand frames before the tilt (:func:`hand_goal_frames`).
        T_object_hand: (G, 4, 4) grasps: the hand's pose in the poured object's frame.
        geometry: Shapes of the poured object and the receiver.
        p_receiver: World position (3,) of the receiver's frame [m].
        tilts: Tilts α of the main axis below the horizontal, each in [0, π/6] [rad].
        clearance: Height [m] of the object over R's rim (where over it) and over the table.

    Returns:
        ``(T_world_object, ok)``: (G, K·T, 4, 4) object poses, per grasp, ordered by frame then
        tilt, and (G, K·T) whether the grasp can tilt so there (the pose is the untilted one
        where it cannot).
    """
    T_h = spatial.validate_T(T_world_hand, "T_world_hand").reshape(-1, 4, 4)
    T_oh = spatial.validate_T(T_object_hand, "T_object_hand").reshape(-1, 4, 4)
    alpha = np.atleast_1d(np.asarray(tilts, dtype=float))
    _check_tilts(alpha)
    if not (np.isfinite(clearance) and clearance >= 0):
        raise ConfigError(f"pouring clearance must be non-negative, got {clearance}")
    G, K, A = T_oh.shape[0], T_h.shape[0], alpha.size
    # The main axis (object z) in the hand frame: the last row of R_object_hand.
    a = T_oh[:, 2, :3]
    rho = np.hypot(a[:, 0], a[:, 1])
    # Turning by β about the hand's z: the axis's world height is −ρ·cos(β − φ) (y points down) and
    # its component towards R's axis ρ·sin(φ − β); the inward solution is β = φ − arccos(sin α / ρ).
    phi = np.arctan2(a[:, 0], a[:, 1])
    ratio = np.sin(alpha)[None, :] / np.maximum(rho, 1e-12)[:, None]  # (G, A)
    ok_ga = ratio <= 1.0 - 1e-9
    beta = phi[:, None] - np.arccos(np.clip(ratio, -1.0, 1.0))
    beta = np.where(ok_ga, beta, 0.0)
    cb, sb = np.cos(beta), np.sin(beta)
    Rz = np.zeros((G, A, 4, 4))
    Rz[..., 0, 0], Rz[..., 0, 1], Rz[..., 1, 0], Rz[..., 1, 1] = cb, -sb, sb, cb
    Rz[..., 2, 2] = Rz[..., 3, 3] = 1.0
    T_ho = spatial.inv_T(T_oh)  # (G, 4, 4) the object in the hand frame
    T = T_h[None, :, None] @ (Rz[:, None] @ T_ho[:, None, None])  # (G, K, A, 4, 4)
    T = T.reshape(G, K * A, 4, 4)
    ok = np.broadcast_to(ok_ga[:, None, :], (G, K, A)).reshape(G, K * A).copy()
    flat = T.reshape(-1, 4, 4)
    rise = _posed_deficit(geometry.outline, flat[:, :3, :3], flat[:, :3, 3], p_receiver, geometry, clearance)
    T[..., 2, 3] += rise.reshape(G, K * A)
    return T, ok


def _lip_turn(T_f: np.ndarray, geometry: PourGeometry) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The turn about the lip of a pose ``T_f`` (4, 4): its horizontal axis k (3,) (about which the
    main axis tilts down, turned by a negative angle), the lip (the opening's lowest rim point) in
    the object frame (3,) and in the world (3,) [m]."""
    R_f = T_f[:3, :3]
    k = np.cross(R_f[:, 2], _UP)
    k = k / np.linalg.norm(k) if np.linalg.norm(k) > 1e-9 else R_f[:, 1]
    l_obj = geometry.rim[int(np.argmin(geometry.rim @ R_f[2]))]
    return k, l_obj, R_f @ l_obj + T_f[:3, 3]


def tilt_path(
    T_world_pour: npt.ArrayLike,
    geometry: PourGeometry,
    p_receiver: npt.ArrayLike,
    clearance: float = 0.01,
    step_m: float = 0.005,
    step_deg: float = 1.0,
    start_tilt_deg: float = 0.0,
) -> np.ndarray:
    """Poses of the poured object from upright above the receiver into a pouring pose.

    The object turns about the horizontal axis through its lip (the lowest point of its opening's
    rim at the pouring pose), normal to its main axis: from the pre-pour pose, its axis
    ``start_tilt_deg`` from the vertical and leaning the way it pours, to the pouring pose.
    Meanwhile the lip moves straight down onto its place at the pouring pose, staying above it,
    and is at every tilt as low as the clearances of :func:`clearance_deficit` allow at that tilt
    and every later one. The lowest point of the opening is the lip at every tilt past the
    vertical, so it stays over the same point of the receiver.

    Args:
        T_world_pour: Pouring pose (4, 4) of the poured object.
        geometry: Shapes of the poured object and the receiver.
        p_receiver: World position (3,) of the receiver's frame [m].
        clearance: Vertical clearance over the receiver's rim and the table [m].
        step_m: Largest motion of the lip between consecutive poses [m].
        step_deg: Largest rotation between consecutive poses [deg].
        start_tilt_deg: Angle of the main axis from the vertical at the pre-pour pose [deg].

    Returns:
        (S, 4, 4) poses, the pre-pour pose first and ``T_world_pour`` last; one pose if the pouring
        pose is no more tilted than ``start_tilt_deg``.
    """
    T_f = spatial.validate_T(T_world_pour, "T_world_pour")
    if not (np.isfinite(step_m) and step_m > 0 and np.isfinite(step_deg) and step_deg > 0):
        raise ConfigError(f"tilt path steps must be positive, got {step_m} m and {step_deg} deg")
    if not (np.isfinite(start_tilt_deg) and 0 <= start_tilt_deg < 180):
        raise ConfigError(f"start_tilt_deg must be in [0, 180), got {start_tilt_deg}")
    R_f = T_f[:3, :3]
    beta = float(np.arccos(np.clip(R_f[2, 2], -1.0, 1.0)))  # tilt of the axis from vertical
    phi0 = float(np.deg2rad(start_tilt_deg))
    if beta - phi0 < 1e-9:
        return T_f[None].copy()
    k, l_obj, p_lip = _lip_turn(T_f, geometry)

    def poses(phi: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        R = spatial.axis_angle_to_R(k, beta - phi) @ R_f
        return R, p_lip + h[:, None] * _UP - R @ l_obj

    phi = np.linspace(phi0, beta, max(2, int(np.ceil((beta - phi0) / _TILT_SAMPLE)) + 1))
    R, t = poses(phi, np.zeros_like(phi))
    # Between two grid tilts a point moves at most its distance from the lip times the step.
    between = float(np.max(np.linalg.norm(geometry.outline - l_obj, axis=1))) * (phi[1] - phi[0])
    need = _posed_deficit(geometry.outline, R, t, p_receiver, geometry, clearance + between)
    need[-1] = 0.0  # the path ends at the pouring pose
    h = np.maximum.accumulate(need[::-1])[::-1]
    # A staircase: turn at the height of the grid tilt before, then go down (the clearance may
    # need the turn first); resampled so that no step turns more than step_deg nor moves the lip
    # more than step_m.
    phi_k, h_k = np.repeat(phi, 2)[1:], np.repeat(h, 2)[:-1]
    cost = np.maximum(np.abs(np.diff(phi_k)) / np.deg2rad(step_deg), np.abs(np.diff(h_k)) / step_m)
    keep = np.concatenate([[True], cost > 0])
    lam = np.concatenate([[0.0], np.cumsum(cost[cost > 0])])
    s = np.linspace(0.0, lam[-1], max(2, int(np.ceil(lam[-1])) + 1))
    R, t = poses(np.interp(s, lam, phi_k[keep]), np.interp(s, lam, h_k[keep]))
    out = spatial.make_T(R, t)
    out[-1] = T_f
    return out


def tilt_below_horizontal(R_world_object: npt.ArrayLike) -> np.ndarray:
    """Angle [rad] of objects' main axes (their z) below the horizontal: π/2 points straight down.

    Args:
        R_world_object: (..., 3, 3) orientations.
    """
    R = np.asarray(R_world_object, dtype=float)
    return np.arcsin(np.clip(-R[..., 2, 2], -1.0, 1.0))


def emptying_path(
    T_world_pour: npt.ArrayLike,
    geometry: PourGeometry,
    p_receiver: npt.ArrayLike,
    max_tilt: float,
    rim_margin: float = 0.01,
    clearance: float = 0.01,
    step_deg: float = 1.0,
) -> np.ndarray:
    """Poses of the poured object turning on from a pouring pose about its lip, to empty it.

    The rotation axis is the one of :func:`tilt_path` (horizontal, normal to the main axis,
    through the lip: the lowest point of the opening's rim, which stays in place and stays the
    lowest point up to a tilt of 90° below the horizontal). The path ends at ``max_tilt`` below the
    horizontal, or earlier at the last tilt (on a 0.5° grid) before either the opening leaves the
    cone over the receiver's inner rim (some rim point of the opening, seen from above, farther from
    the receiver's axis than ``inner radius − rim_margin``, or than at the pouring pose where that
    is farther) or a point of the outline dips below the clearances of :func:`clearance_deficit`.

    Args:
        T_world_pour: Pouring pose (4, 4) of the poured object (its axis below the horizontal).
        geometry: Shapes of the poured object (and what moves with it) and the receiver.
        p_receiver: World position (3,) of the receiver's frame [m].
        max_tilt: Largest tilt of the main axis below the horizontal, in (0, π/2] [rad].
        rim_margin: How far inside the receiver's inner rim the opening stays, seen from above [m].
        clearance: Vertical clearance over the receiver's rim and the table [m].
        step_deg: Largest rotation between consecutive poses [deg].

    Returns:
        (S, 4, 4) poses, ``T_world_pour`` first; one pose if the pouring pose is already at
        ``max_tilt`` or the cone or the clearances allow no further turn.
    """
    T_f = spatial.validate_T(T_world_pour, "T_world_pour")
    if not (np.isfinite(max_tilt) and 0 < max_tilt <= np.pi / 2 + 1e-12):
        raise ConfigError(f"the largest pouring tilt must be in (0, 90] degrees, got {np.rad2deg(max_tilt)}")
    if not (np.isfinite(step_deg) and step_deg > 0):
        raise ConfigError(f"emptying path step must be positive, got {step_deg} deg")
    for name, v in (("rim_margin", rim_margin), ("clearance", clearance)):
        if not (np.isfinite(v) and v >= 0):
            raise ConfigError(f"pouring {name} must be non-negative, got {v}")
    R_f = T_f[:3, :3]
    start = float(tilt_below_horizontal(R_f))
    if max_tilt - start < 1e-9:
        return T_f[None].copy()
    k, l_obj, p_lip = _lip_turn(T_f, geometry)
    c = np.asarray(p_receiver, dtype=float)

    def poses(turn: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        R = spatial.axis_angle_to_R(k, -turn) @ R_f  # turning by −θ about k tilts the axis down
        return R, p_lip[None] - R @ l_obj

    turn = np.linspace(0.0, max_tilt - start, max(2, int(np.ceil((max_tilt - start) / _TILT_SAMPLE)) + 1))
    R, t = poses(turn)
    rim = np.einsum("pij,kj->pki", R, geometry.rim) + t[:, None]
    reach = np.max(np.hypot(rim[..., 0] - c[0], rim[..., 1] - c[1]), axis=1)
    inside = reach <= max(geometry.receiver_inner_radius - rim_margin, float(reach[0])) + 1e-9
    between = float(np.max(np.linalg.norm(geometry.outline - l_obj, axis=1))) * (turn[1] - turn[0])
    need = _posed_deficit(geometry.outline, R, t, c, geometry, clearance + between)
    clear = need <= max(float(need[0]), 0.0) + 1e-9
    ok = inside & clear
    last = int(np.argmin(ok)) - 1 if not ok.all() else ok.size - 1
    if last <= 0:
        return T_f[None].copy()
    n = max(2, int(np.ceil(turn[last] / np.deg2rad(step_deg))) + 1)
    R, t = poses(np.linspace(0.0, turn[last], n))
    out = spatial.make_T(R, t)
    out[0] = T_f
    return out


EMPTYING_GOAL_CONFIGS = ("first", "furthest")
"""Choices of the goal configuration the emptying turn starts from (:class:`EmptyingTilt`)."""


@dataclass(frozen=True)
class EmptyingTilt:
    """How a pour goes on from the paper's pouring pose to empty the container (angles [rad]).

    Attributes:
        max_tilt: Largest tilt of the main axis below the horizontal.
        rim_margin: How far inside the receiver's inner rim the opening stays, seen from above [m].
        goal_config: Which of the tilt's goal configurations the turn starts from
            (:data:`EMPTYING_GOAL_CONFIGS`): ``first``, the one the paper's tilt alone takes (the
            plan up to the pouring pose unchanged), or ``furthest``, the first whose turn reaches
            ``max_tilt``, else the one whose turn goes furthest.
    """

    max_tilt: float
    rim_margin: float
    goal_config: str = "first"


@dataclass(frozen=True)
class PourConfig:
    """Sampling of pouring instances and Algorithm 3's goal guesses.

    Attributes:
        region: Where the poured object's start and the receiver are drawn
            (:class:`~graspbench.tasks.sampling.SamplingRegion`).
        n_guesses: N of Algorithm 3 (angles around the receiver).
        tilts_deg: Tilts of the poured object's main axis below the horizontal at the pouring
            pose [deg], each in [min_pour_tilt_deg, 30].
        rolls_deg: Rotations of the poured object about its main axis tried at each pose [deg].
        delta: Height of the opening's lowest point over the receiver's rim [m].
        min_pour_tilt_deg: Least tilt below the horizontal of a pouring pose [deg]: the content
            must run out there (the paper's range starts at 0°, where it does not).
        rim_margin: How far inside the receiver's inner rim the opening stays, seen from above [m].
        clearance: Height of the poured object over the receiver's rim and over the table, at the
            pouring pose and on the way into it [m].
        goal_model: The reading of Algorithm 3 (:data:`GOAL_MODELS`): ``object`` (ours: the
            object is posed to pour and the grasp decides the hand) or ``hand`` (the paper's
            printed algorithm: the hand is posed around the receiver, with δ = ``delta`` over
            its rim, and the grasp decides the object).
        tilt_to_empty: From the pouring pose the executed pour turns on about the lip until the
            content has left or ``max_pour_tilt_deg`` is reached (:func:`emptying_path`; the
            planner validates that turn with the tilt, as far towards ``max_pour_tilt_deg`` as
            the arm can turn). Off: the paper's tilt alone.
        max_pour_tilt_deg: Largest tilt of the main axis below the horizontal while emptying
            [deg], in [30, 90] (at least every tilt of ``tilts_deg``).
        emptying_goal_config: Which of the tilt's goal configurations the turn starts from
            (:data:`EMPTYING_GOAL_CONFIGS`, :class:`EmptyingTilt`).
    """

    region: SamplingRegion = field(
        default_factory=lambda: SamplingRegion(min_separation=0.25, edge_margin=0.10)
    )
    n_guesses: int = 16
    tilts_deg: tuple[float, ...] = (20.0, 25.0, 30.0)
    rolls_deg: tuple[float, ...] = (0.0, 90.0, 180.0, 270.0)
    delta: float = 0.03
    min_pour_tilt_deg: float = 20.0
    rim_margin: float = 0.01
    clearance: float = 0.01
    goal_model: str = "object"
    tilt_to_empty: bool = True
    max_pour_tilt_deg: float = 90.0
    emptying_goal_config: str = "first"

    def __post_init__(self) -> None:
        if self.goal_model not in GOAL_MODELS:
            raise ConfigError(
                f"task.pour.goal_model must be one of {', '.join(GOAL_MODELS)}, got {self.goal_model!r}"
            )
        if not isinstance(self.region, SamplingRegion):
            raise ConfigError(f"task.pour.region must be a SamplingRegion, got {type(self.region).__name__}")
        if int(self.n_guesses) != self.n_guesses or self.n_guesses <= 0:
            raise ConfigError(f"task.pour.n_guesses (N) must be a positive integer, got {self.n_guesses}")
        m = self.min_pour_tilt_deg
        if not (np.isfinite(m) and 0 <= m <= 30):
            raise ConfigError(f"task.pour.min_pour_tilt_deg must be within [0, 30], got {m}")
        t = np.asarray(self.tilts_deg, dtype=float)
        if t.size == 0 or not np.all(np.isfinite(t)) or np.any(t < m) or np.any(t > 30):
            raise ConfigError(
                f"task.pour.tilts_deg must be within [min_pour_tilt_deg, 30] = [{m}, 30], "
                f"got {list(self.tilts_deg)}"
            )
        r = np.asarray(self.rolls_deg, dtype=float)
        if r.size == 0 or not np.all(np.isfinite(r)):
            raise ConfigError(
                f"task.pour.rolls_deg must be one or more finite angles, got {list(self.rolls_deg)}"
            )
        for name in ("delta", "rim_margin", "clearance"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ConfigError(f"task.pour.{name} must be non-negative, got {v}")
        if not isinstance(self.tilt_to_empty, bool):
            raise ConfigError(f"task.pour.tilt_to_empty must be true or false, got {self.tilt_to_empty!r}")
        if self.emptying_goal_config not in EMPTYING_GOAL_CONFIGS:
            raise ConfigError(
                f"task.pour.emptying_goal_config must be one of {', '.join(EMPTYING_GOAL_CONFIGS)}, "
                f"got {self.emptying_goal_config!r}"
            )
        top = self.max_pour_tilt_deg
        if not (np.isfinite(top) and max(30.0, float(t.max())) <= top <= 90):
            raise ConfigError(
                f"task.pour.max_pour_tilt_deg must be within [30, 90] and at least every tilts_deg, got {top}"
            )

    @property
    def emptying(self) -> EmptyingTilt | None:
        """The turn on from the pouring pose that empties the container (``None``: the paper's tilt alone)."""
        if not self.tilt_to_empty:
            return None
        return EmptyingTilt(
            float(np.deg2rad(self.max_pour_tilt_deg)), float(self.rim_margin), self.emptying_goal_config
        )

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
    side of the receiver) first: poses of the poured object (:func:`pour_poses`), or with
    ``goal_model=hand`` hand frames (:func:`hand_goal_frames`), which each grasp turns into poses of
    the object when it is ranked (:func:`hand_goal_object_poses`).

    Args:
        rng: The trial's generator.
        cfg: Sampling and goal-guess settings.
        scene: The workcell (table top).
        poured: The poured object (its opening and outline).
        receiver: The receiving object (its rim).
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
    geometry = PourGeometry.of(poured, receiver)
    if cfg.goal_model == "hand":
        options = hand_goal_frames(T_rec[:3, 3], geometry, cfg.n_guesses, cfg.delta)
    else:
        options, _, _ = pour_poses(
            T_rec[:3, 3],
            geometry,
            cfg.n_guesses,
            cfg.tilts,
            cfg.delta,
            cfg.rolls,
            cfg.rim_margin,
            cfg.clearance,
        )
    d = np.linalg.norm(options[:, :3, 3] - np.asarray(shoulder, dtype=float), axis=1)
    options = options[np.argsort(d, kind="stable")]
    return TaskInstance("pour", T_s, options, T_world_receiver=T_rec, goal_frame=cfg.goal_model)
