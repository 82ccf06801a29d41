"""Time parameterization of planned joint paths under joint velocity and acceleration limits.

A planned segment is a dense joint path (its samples are what the planner validated): straight
joint-space pieces between corners (OMPL's simplified paths, the straight approach/lift/place
segments) or smoothly bending runs. Each piece between corners is retimed time-optimally over its
joint-space arc length, starting and ending at rest: a straight piece in closed form (the
time-optimal motion along a line under box limits is a trapezoidal speed profile whose speed and
acceleration are those of the most limiting joint), a bending piece with toppra (reachability
analysis, constant acceleration between grid points). The limits are scaled by ``safety`` (< 1)
because toppra satisfies them on its grid only; the closed form uses the same scaled limits, so
both kinds of piece move alike. Nearly every planned piece is straight (OMPL's simplified paths
are polylines), and the closed form costs microseconds where toppra costs milliseconds.

A path may instead be timed as one smooth pass (``corner_deg=None``): at rest at its ends only,
along a shape-preserving (monotone, C1) cubic interpolation of its samples by arc length, which
passes through every sample and keeps each joint between the values of the two samples around
it, so that it never overshoots what the planner validated. The tilt of a pour is planned as IK
poses along an arc whose joint-space direction turns by a few degrees at nearly every pose: cut
into pieces it stops at each of them.
"""

from __future__ import annotations

import functools
import itertools
import logging
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from graspbench.errors import ConfigError


@dataclass(frozen=True, eq=False)
class TimedPath:
    """A joint trajectory sampled at a fixed period.

    Attributes:
        t: ``(m,)`` sample times from 0 [s].
        q: ``(m, dof)`` joint positions [rad].
        qd: ``(m, dof)`` joint velocities [rad/s].
    """

    t: np.ndarray = field(repr=False)
    q: np.ndarray = field(repr=False)
    qd: np.ndarray = field(repr=False)

    @property
    def duration(self) -> float:
        """Duration [s]."""
        return float(self.t[-1]) if self.t.size else 0.0


def _dedup(P: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    keep = np.ones(P.shape[0], dtype=bool)
    keep[1:] = np.linalg.norm(np.diff(P, axis=0), axis=1) > tol
    return P[keep]


def split_at_corners(path: npt.ArrayLike, corner_deg: float = 3.0) -> list[np.ndarray]:
    """Pieces of a joint path between its corners (direction changes above ``corner_deg`` [deg]).

    Consecutive duplicates are dropped first. Each piece shares its end points with its
    neighbours; a path without corners is one piece.
    """
    P = _dedup(np.asarray(path, dtype=float))
    if P.shape[0] < 3:
        return [P]
    u = np.diff(P, axis=0)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    cos = np.clip(np.sum(u[1:] * u[:-1], axis=1), -1.0, 1.0)
    corners = np.nonzero(cos < np.cos(np.deg2rad(corner_deg)))[0] + 1
    bounds = [0, *corners.tolist(), P.shape[0] - 1]
    return [P[i0 : i1 + 1] for i0, i1 in itertools.pairwise(bounds)]


def _sample_times(duration: float, dt: float) -> np.ndarray:
    """Sample times ``0, dt, 2 dt, ...`` ending on ``duration`` [s] (last interval 0.25–1.25 dt)."""
    t = np.arange(0.0, duration, dt)
    return np.append(t[: -1 if t.size > 1 and duration - t[-1] < 0.25 * dt else None], duration)


def _retime_line(q0: np.ndarray, q1: np.ndarray, v: np.ndarray, a: np.ndarray, dt: float) -> TimedPath:
    """Time-optimal motion from rest at ``q0`` to rest at ``q1`` along the straight line.

    Along the unit direction ``u`` the path speed is limited by ``min_j v_j / |u_j|`` [rad/s] and
    its acceleration by ``min_j a_j / |u_j|`` [rad/s²]; the optimum accelerates at the largest
    rate, cruises at the largest speed (if the line is long enough to reach it) and brakes.

    Args:
        q0: Start configuration [rad].
        q1: End configuration [rad] (distinct from ``q0``).
        v: Joint speed limits [rad/s] (positive).
        a: Joint acceleration limits [rad/s²] (positive).
        dt: Sampling period [s].
    """
    d = q1 - q0
    length = math.sqrt(float(d @ d))
    u = d / length
    au = np.abs(u)
    moving = au > 0
    s_vmax = float(np.min(v[moving] / au[moving]))
    s_amax = float(np.min(a[moving] / au[moving]))
    s_v = min(s_vmax, math.sqrt(length * s_amax))  # peak path speed (a triangle if it is not reached)
    t_acc = s_v / s_amax
    t_cruise = max(length - s_v * t_acc, 0.0) / s_v
    duration = 2.0 * t_acc + t_cruise
    t = _sample_times(duration, dt)
    t_brake = t_acc + t_cruise
    rise, fall = t < t_acc, t > t_brake
    s = s_v * (t - 0.5 * t_acc)  # cruising
    s[rise] = 0.5 * s_amax * t[rise] ** 2
    s[fall] = length - 0.5 * s_amax * (duration - t[fall]) ** 2
    sd = np.full(t.size, s_v)
    sd[rise] = s_amax * t[rise]
    sd[fall] = s_amax * (duration - t[fall])
    q = q0 + np.outer(s, u)
    qd = np.outer(sd, u)
    q[0], q[-1] = q0, q1
    qd[0], qd[-1] = 0.0, 0.0
    return TimedPath(t, q, qd)


@functools.lru_cache(maxsize=8)
def _constraints(vlim: bytes, alim: bytes, dof: int) -> tuple[Any, Any]:
    """toppra's joint velocity and acceleration constraints of ``(dof, 2)`` limit arrays (as bytes).

    Built once per limits: constructing them costs about as much as retiming a short piece.
    """
    import toppra.constraint as constraint

    v = np.frombuffer(vlim, dtype=float).reshape(dof, 2)
    a = np.frombuffer(alim, dtype=float).reshape(dof, 2)
    return constraint.JointVelocityConstraint(v), constraint.JointAccelerationConstraint(a)


def _retime_piece(P: np.ndarray, vlim: np.ndarray, alim: np.ndarray, dt: float) -> TimedPath:
    """Retime one smooth piece, at rest at both ends: closed form if straight, else toppra."""
    if P.shape[0] == 1:
        return TimedPath(np.zeros(1), P.copy(), np.zeros_like(P))
    d = P[-1] - P[0]
    off = (P - P[0]) - np.outer((P - P[0]) @ d / max(float(d @ d), 1e-300), d)
    if np.max(np.abs(off)) < 1e-9:  # a straight line: its end points say it all
        return _retime_line(P[0], P[-1], vlim[:, 1], alim[:, 1], dt)
    import toppra

    from graspbench.sim import toppra_lean

    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    spline = toppra.SplineInterpolator(s, P, bc_type="natural")
    # Four grid points per path sample: measured on the planned pieces, 8 per sample gives the
    # same durations (within 0.05 %) and limits (largest speed 0.9705, acceleration 0.976 of the
    # unscaled limits with safety 0.97) at 1.7 times the cost.
    grid = np.linspace(0.0, s[-1], int(np.clip(4 * P.shape[0], 30, 4000)))
    inst = toppra_lean.TOPPRA(list(_constraints(vlim.tobytes(), alim.tobytes(), vlim.shape[0])), spline, grid)
    traj = inst.compute_trajectory(0.0, 0.0)
    if traj is None:  # does not happen for box limits on a regular path
        raise ConfigError("toppra found no time parameterization of the path")
    t = _sample_times(float(traj.duration), dt)
    q = np.asarray(traj(t), dtype=float).reshape(t.size, -1)
    qd = np.asarray(traj(t, 1), dtype=float).reshape(t.size, -1)
    q[0], q[-1] = P[0], P[-1]
    qd[0], qd[-1] = 0.0, 0.0
    return TimedPath(t, q, qd)


class _MonotonePath:
    """A joint path through samples, by arc length: per joint a shape-preserving cubic (PCHIP).

    toppra's geometric-path interface (``__call__(s, order)``, ``dof``, ``path_interval``,
    ``waypoints``), as its own spline interpolator offers it.
    """

    def __init__(self, s: np.ndarray, P: np.ndarray) -> None:
        from scipy.interpolate import PchipInterpolator

        self.s, self.P = s, P
        self._f = PchipInterpolator(s, P, axis=0)
        self._fd = self._f.derivative()
        self._fdd = self._fd.derivative()

    def __call__(self, path_positions: Any, order: int = 0) -> np.ndarray:
        return np.asarray((self._f, self._fd, self._fdd)[order](path_positions))

    @property
    def dof(self) -> int:
        return int(self.P.shape[1])

    @property
    def path_interval(self) -> np.ndarray:
        return np.array([self.s[0], self.s[-1]])

    @property
    def waypoints(self) -> tuple[np.ndarray, np.ndarray]:
        return self.s, self.P


_SMOOTH_GRID_PER_SAMPLE = 16
"""toppra grid points per path sample of a smooth pass. The interpolation's second derivative jumps
at the samples where the path turns: measured on planned tilts, 4 per sample let the sampled
trajectory accelerate up to 4.9 times the limit between grid points, 16 keeps it within 1.01 of
the (unscaled) limits."""


_REVERSAL_DEG = 90.0
"""Direction change [deg] at which a smooth pass that toppra cannot time stops and turns instead."""


@functools.lru_cache(maxsize=4)
def _smooth_trajectory(P_bytes: bytes, dof: int, vlim: bytes, alim: bytes) -> Any:
    """toppra's trajectory through the samples ``P_bytes`` (``(n, dof)`` floats), from rest to rest;
    ``None`` when toppra finds none (kept in the cache too: the reverse pass does not solve again)."""
    from graspbench.sim import toppra_lean

    P = np.frombuffer(P_bytes, dtype=float).reshape(-1, dof)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    grid = np.linspace(0.0, s[-1], int(np.clip(_SMOOTH_GRID_PER_SAMPLE * P.shape[0], 30, 8000)))
    inst = toppra_lean.TOPPRA(list(_constraints(vlim, alim, dof)), _MonotonePath(s, P), grid)
    return inst.compute_trajectory(0.0, 0.0)


def _retime_smooth(P: np.ndarray, vlim: np.ndarray, alim: np.ndarray, dt: float) -> TimedPath:
    """Retime a whole path as one pass through its samples, at rest at both ends (toppra).

    A path and its reverse (a pour's tilt and untilt) get the same motion run backwards: the
    trajectory is computed for the one of the two whose first sample is the lexicographically
    smaller end, so the result depends on the path alone, and the reverse costs no second solve.
    """
    flip = tuple(P[-1]) < tuple(P[0])
    C = np.ascontiguousarray(P[::-1] if flip else P)
    traj = _smooth_trajectory(C.tobytes(), C.shape[1], vlim.tobytes(), alim.tobytes())
    if traj is None:
        # toppra's solve can fail through a near reversal of the path (seen: a planned untilt turning
        # by 146 deg at one sample): the arm stops at the path's sharp turns and passes the rest smoothly.
        pieces = [piece for piece in split_at_corners(P, _REVERSAL_DEG) if piece.shape[0] >= 2]
        if len(pieces) < 2:
            raise ConfigError("toppra found no time parameterization of the path")
        return _joined([_retime_smooth(piece, vlim, alim, dt) for piece in pieces])
    duration = float(traj.duration)
    t = _sample_times(duration, dt)
    tc = np.clip(duration - t, 0.0, duration) if flip else t
    q = np.asarray(traj(tc), dtype=float).reshape(t.size, -1)
    qd = np.asarray(traj(tc, 1), dtype=float).reshape(t.size, -1)
    if flip:
        qd = -qd
    q[0], q[-1] = P[0], P[-1]
    qd[0], qd[-1] = 0.0, 0.0
    return TimedPath(t, q, qd)


def time_parameterize(
    path: npt.ArrayLike,
    velocity_limits: npt.ArrayLike,
    acceleration_limits: npt.ArrayLike,
    dt: float,
    safety: float = 0.97,
    corner_deg: float | None = 3.0,
) -> TimedPath:
    """Time-optimal trajectory along a joint path, at rest at both ends and at its corners.

    The path is split at its corners (:func:`split_at_corners`): a straight piece is followed
    exactly, a smoothly bending one (e.g. joint paths of a Cartesian line) along a cubic spline
    through its samples; the arm stops at each corner, so the executed path never leaves the
    polyline the planner validated there.

    Args:
        path: ``(n, dof)`` joint path [rad]; consecutive duplicates are dropped.
        velocity_limits: ``(dof,)`` joint speed limits [rad/s].
        acceleration_limits: ``(dof,)`` joint acceleration limits [rad/s²].
        dt: Sampling period of the result [s]; each piece ends on its own sample, so its last
            interval is between 0.25 and 1.25 dt.
        safety: Factor (0, 1] applied to both limits (toppra meets them on its grid only).
        corner_deg: Direction change above which the path stops and turns [deg]; ``None``: the
            path is one smooth pass through all its samples (see the module docstring), at rest
            at its ends only.

    Returns:
        The trajectory; its first and last samples are the path's end points exactly, with zero
        velocity.

    Raises:
        ConfigError: for non-positive limits or period, or a path that is not ``(n, dof)``.
    """
    P = np.asarray(path, dtype=float)
    v = np.asarray(velocity_limits, dtype=float)
    a = np.asarray(acceleration_limits, dtype=float)
    if P.ndim != 2 or P.shape[0] == 0 or not np.all(np.isfinite(P)):
        raise ConfigError(f"a path must be a finite (n, dof) array, got shape {P.shape}")
    dof = P.shape[1]
    if v.shape != (dof,) or a.shape != (dof,) or np.any(v <= 0) or np.any(a <= 0):
        raise ConfigError(f"velocity and acceleration limits must be {dof} positive values")
    if not (dt > 0 and 0 < safety <= 1):
        raise ConfigError(f"time step must be positive and safety in (0, 1], got {dt}, {safety}")
    toppra_log = logging.getLogger("toppra")
    if toppra_log.level != logging.WARNING:  # setting it clears the logging caches: only when it changes
        toppra_log.setLevel(logging.WARNING)
    vlim = np.column_stack([-v, v]) * safety
    alim = np.column_stack([-a, a]) * safety
    if corner_deg is None:
        D = _dedup(P)
        if D.shape[0] > 2:
            return _retime_smooth(D, vlim, alim, dt)
        corner_deg = 180.0  # one straight piece (or a single configuration)
    pieces = [piece for piece in split_at_corners(P, corner_deg) if piece.shape[0] >= 2]
    if not pieces:
        return TimedPath(np.zeros(1), P[:1].copy(), np.zeros((1, dof)))
    return _joined([_retime_piece(piece, vlim, alim, dt) for piece in pieces])


def _joined(parts: list[TimedPath]) -> TimedPath:
    """Timed pieces one after another (each starts where, and when, the previous one stopped at rest)."""
    ts, qs, qds = [parts[0].t[:1]], [parts[0].q[:1]], [parts[0].qd[:1]]
    t0 = 0.0
    for tp in parts:
        ts.append(t0 + tp.t[1:])
        qs.append(tp.q[1:])
        qds.append(tp.qd[1:])
        t0 += tp.duration
    return TimedPath(np.concatenate(ts), np.concatenate(qs), np.concatenate(qds))
