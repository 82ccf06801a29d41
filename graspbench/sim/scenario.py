"""Hand-made task segments built with the arm's IK (no motion planner), for tests and benchmarks.

A :class:`Scenario` is what :func:`~graspbench.sim.execute.execute` needs: joint-path segments,
the object's start and goal poses, the grasp and its preshape. The segments are Cartesian straight
lines of the grasp site (pre-grasp → grasp, grasp → lift, ...), solved pose by pose with the
analytic IK, each solution the nearest to the previous one, so the joint paths are continuous.
They are not checked for collisions: a scenario is chosen by hand to be free.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from graspbench import spatial
from graspbench.errors import ConfigError
from graspbench.robot.arm import Arm


@dataclass(frozen=True, eq=False)
class PathSegment:
    """A segment of joint path (the fields :func:`~graspbench.sim.execute.execute` reads).

    Attributes:
        name: Segment name (``approach``, ``lift``, ``transport``, ``place``, ``retreat``, ...).
        path: ``(n, 7)`` joint path [rad].
        held: Whether the object is held during the segment.
    """

    name: str
    path: np.ndarray = field(repr=False)
    held: bool


@dataclass(frozen=True, eq=False)
class Scenario:
    """Segments and poses of one hand-made task execution.

    Attributes:
        task: ``pick_place`` or ``pour``.
        segments: The joint-path segments in order.
        T_world_start: Object pose at the start.
        T_world_goal: Object pose at the goal (pick-and-place) or the pouring pose.
        T_object_hand: The grasp.
        preshape: Finger preshape (6,) [rad].
        T_world_receiver: Receiver pose (pouring), else ``None``.
    """

    task: str
    segments: tuple[PathSegment, ...]
    T_world_start: np.ndarray = field(repr=False)
    T_world_goal: np.ndarray = field(repr=False)
    T_object_hand: np.ndarray = field(repr=False)
    preshape: np.ndarray = field(repr=False)
    T_world_receiver: np.ndarray | None = field(default=None, repr=False)


FreeMask = Callable[[np.ndarray], np.ndarray]
"""Collision filter of configurations: ``(n, 7)`` [rad] → ``(n,)`` bool, True where free."""


def nearest_ik(
    arm: Arm,
    T_world_grasp: npt.ArrayLike,
    q_ref: npt.ArrayLike,
    psi_step_deg: float = 2.0,
    free_mask: FreeMask | None = None,
) -> np.ndarray:
    """The IK solution (7,) [rad] of a grasp-site pose nearest (max-norm) to ``q_ref``.

    Args:
        arm: The arm.
        T_world_grasp: Grasp-site pose.
        q_ref: Reference configuration (7,) [rad].
        psi_step_deg: Arm-angle grid of the IK [deg].
        free_mask: Keep only the solutions it marks free (e.g. a collision checker's ``free_mask``).

    Raises:
        ConfigError: if the pose has no (free) IK solution within the joint limits.
    """
    Q = arm.ik(T_world_grasp, psi_step=np.deg2rad(psi_step_deg))
    if free_mask is not None and Q.shape[0]:
        Q = Q[np.asarray(free_mask(Q), dtype=bool)]
    if Q.shape[0] == 0:
        p = np.asarray(T_world_grasp)[:3, 3]
        raise ConfigError(f"no IK solution for the grasp-site pose at {np.round(p, 3).tolist()} m")
    return Q[int(np.argmin(np.max(np.abs(Q - np.asarray(q_ref, dtype=float)), axis=1)))].copy()


def line_path(
    arm: Arm,
    q_start: npt.ArrayLike,
    T_from: npt.ArrayLike,
    T_to: npt.ArrayLike,
    step_m: float = 0.005,
    max_joint_step: float = 0.05,
) -> np.ndarray:
    """Joint path along a Cartesian straight line of the grasp site (position and orientation slerp).

    Args:
        arm: The arm.
        q_start: Configuration at ``T_from`` (7,) [rad] (the branch the path stays on).
        T_from: Start pose of the grasp site.
        T_to: End pose of the grasp site.
        step_m: Largest translation between poses [m] (and at most 2° of rotation).
        max_joint_step: Largest joint change between consecutive solutions [rad] (a larger jump
            means the IK branch changed).

    Returns:
        ``(n, 7)`` joint path [rad], starting at ``q_start``.

    Raises:
        ConfigError: if a pose has no IK solution or the solutions jump.
    """
    A, B = np.asarray(T_from, dtype=float), np.asarray(T_to, dtype=float)
    R_rel = A[:3, :3].T @ B[:3, :3]
    w = spatial.R_to_rotvec(R_rel)
    angle = float(np.linalg.norm(w))
    n = max(2, int(np.ceil(max(np.linalg.norm(B[:3, 3] - A[:3, 3]) / step_m, np.degrees(angle) / 2.0))) + 1)
    axis = w / angle if angle > 1e-12 else np.array([0.0, 0.0, 1.0])
    out = [np.asarray(q_start, dtype=float)]
    for s in np.linspace(0.0, 1.0, n)[1:]:
        R = A[:3, :3] @ spatial.axis_angle_to_R(axis, s * angle)
        T = spatial.make_T(R, (1 - s) * A[:3, 3] + s * B[:3, 3])
        q = nearest_ik(arm, T, out[-1], psi_step_deg=1.0)
        if np.max(np.abs(q - out[-1])) > max_joint_step:
            raise ConfigError("the IK branch changes along the line (a joint jumps)")
        out.append(q)
    return np.asarray(out)


def arc_path(
    arm: Arm,
    q_start: npt.ArrayLike,
    T_from: npt.ArrayLike,
    pivot: npt.ArrayLike,
    axis: npt.ArrayLike,
    angle: float,
    step_deg: float = 2.0,
    max_joint_step: float = 0.1,
) -> np.ndarray:
    """Joint path turning the grasp site (and what it holds) about a world axis through a point.

    Args:
        arm: The arm.
        q_start: Configuration at ``T_from`` (7,) [rad].
        T_from: Start pose of the grasp site.
        pivot: A point of the rotation axis [m] (e.g. the lip of a poured container).
        axis: Direction of the rotation axis (world frame).
        angle: Rotation [rad] (right hand about ``axis``).
        step_deg: Largest rotation between poses [deg].
        max_joint_step: Largest joint change between consecutive solutions [rad].

    Raises:
        ConfigError: if a pose has no IK solution or the solutions jump.
    """
    A = np.asarray(T_from, dtype=float)
    c = np.asarray(pivot, dtype=float)
    u = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    n = max(2, int(np.ceil(abs(np.degrees(angle)) / step_deg)) + 1)
    out = [np.asarray(q_start, dtype=float)]
    for s in np.linspace(0.0, 1.0, n)[1:]:
        R = spatial.axis_angle_to_R(u, s * angle)
        T = spatial.make_T(R @ A[:3, :3], c + R @ (A[:3, 3] - c))
        q = nearest_ik(arm, T, out[-1], psi_step_deg=1.0)
        if np.max(np.abs(q - out[-1])) > max_joint_step:
            raise ConfigError("the IK branch changes along the arc (a joint jumps)")
        out.append(q)
    return np.asarray(out)


def pour_over(
    arm: Arm,
    T_world_object: npt.ArrayLike,
    T_object_hand: npt.ArrayLike,
    preshape: npt.ArrayLike,
    q_ref: npt.ArrayLike,
    p_lip: npt.ArrayLike,
    lip_local: npt.ArrayLike,
    axis: npt.ArrayLike,
    angle: float,
    T_world_receiver: npt.ArrayLike,
    *,
    standoff_m: float = 0.10,
    lift_m: float = 0.10,
    free_mask: FreeMask | None = None,
) -> Scenario:
    """Approach, grasp, lift, carry upright until a point of the rim is at ``p_lip``, tilt about it.

    Args:
        arm: The arm.
        T_world_object: Object pose at the start.
        T_object_hand: The grasp.
        preshape: Finger preshape (6,) [rad].
        q_ref: Configuration whose nearest IK branch is used at the grasp.
        p_lip: Where the rim point ``lip_local`` is carried (upright), the pivot of the tilt [m].
        lip_local: The rim point in the object frame [m].
        axis: Tilt axis (world frame; horizontal for a pour).
        angle: Tilt [rad].
        T_world_receiver: Receiver pose.
        standoff_m: Pre-grasp distance back along the approach axis [m].
        lift_m: Lift height [m].
        free_mask: Collision filter of the grasp configuration (see :func:`nearest_ik`).
    """
    T_o = np.asarray(T_world_object, dtype=float)
    T_oh = np.asarray(T_object_hand, dtype=float)
    T_g = T_o @ T_oh
    T_pre = T_g @ spatial.translation([0.0, 0.0, -standoff_m])
    T_up = spatial.translation([0.0, 0.0, lift_m]) @ T_g
    q_g = nearest_ik(arm, T_g, q_ref, free_mask=free_mask)
    approach = line_path(arm, nearest_ik(arm, T_pre, q_g), T_pre, T_g)
    lift = line_path(arm, approach[-1], T_g, T_up)
    lip_now = (T_o[:3, :3] @ np.asarray(lip_local, dtype=float) + T_o[:3, 3]) + np.array([0.0, 0.0, lift_m])
    T_pour = spatial.translation(np.asarray(p_lip, dtype=float) - lip_now) @ T_up
    transport = line_path(arm, lift[-1], T_up, T_pour)
    tilt = arc_path(arm, transport[-1], T_pour, p_lip, axis, angle)
    T_goal = T_pour @ spatial.inv_T(T_oh)  # the object upright at the pouring point
    segs = (
        PathSegment("approach", approach, False),
        PathSegment("lift", lift, True),
        PathSegment("transport", transport, True),
        PathSegment("tilt", tilt, True),
    )
    return Scenario("pour", segs, T_o, T_goal, T_oh, np.asarray(preshape, dtype=float),
                    np.asarray(T_world_receiver, dtype=float))  # fmt: skip


def pick_and_lift(
    arm: Arm,
    T_world_object: npt.ArrayLike,
    T_object_hand: npt.ArrayLike,
    preshape: npt.ArrayLike,
    q_ref: npt.ArrayLike,
    *,
    standoff_m: float = 0.10,
    lift_m: float = 0.10,
    moves: Sequence[npt.ArrayLike] = (),
    free_mask: FreeMask | None = None,
) -> Scenario:
    """Approach, grasp, lift, optional held moves, lower back to the start pose, release, retreat.

    Args:
        arm: The arm.
        T_world_object: Object pose at the start (and the goal: it is put back).
        T_object_hand: The grasp.
        preshape: Finger preshape (6,) [rad].
        q_ref: Configuration whose nearest IK branch is used at the grasp.
        standoff_m: Pre-grasp distance back along the approach axis [m].
        lift_m: Lift height [m].
        moves: Translations (3,) [m] of the lifted grasp site, each a held straight segment
            (``transport``) from the previous point; the last one is undone before lowering.
        free_mask: Collision filter of the grasp configuration (see :func:`nearest_ik`).
    """
    T_o = np.asarray(T_world_object, dtype=float)
    T_g = T_o @ np.asarray(T_object_hand, dtype=float)
    T_pre = T_g @ spatial.translation([0.0, 0.0, -standoff_m])
    T_up = spatial.translation([0.0, 0.0, lift_m]) @ T_g
    q_g = nearest_ik(arm, T_g, q_ref, free_mask=free_mask)
    q_pre = nearest_ik(arm, T_pre, q_g)
    approach = line_path(arm, q_pre, T_pre, T_g)
    lift = line_path(arm, approach[-1], T_g, T_up)
    segs = [PathSegment("approach", approach, False), PathSegment("lift", lift, True)]
    T_at, q_at = T_up, lift[-1]
    for mv in moves:
        T_next = spatial.translation(mv) @ T_at
        p = line_path(arm, q_at, T_at, T_next)
        segs.append(PathSegment("transport", p, True))
        T_at, q_at = T_next, p[-1]
    if moves:
        back = line_path(arm, q_at, T_at, T_up)
        segs.append(PathSegment("transport", back, True))
        q_at = back[-1]
    place = line_path(arm, q_at, T_up, T_g)
    retreat = line_path(arm, place[-1], T_g, T_pre)
    segs += [PathSegment("place", place, True), PathSegment("retreat", retreat, False)]
    return Scenario("pick_place", tuple(segs), T_o, T_o.copy(), np.asarray(T_object_hand, dtype=float),
                    np.asarray(preshape, dtype=float))  # fmt: skip
