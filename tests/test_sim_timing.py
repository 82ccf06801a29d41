"""Tests of the time parameterization: joint limits respected, end points kept, corners stopped at."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from graspbench.errors import ConfigError
from graspbench.sim.config import LWA4_ACCELERATION_LIMITS, LWA4_VELOCITY_LIMITS
from graspbench.sim.timing import split_at_corners, time_parameterize

V = np.array(LWA4_VELOCITY_LIMITS)
A = np.array(LWA4_ACCELERATION_LIMITS)


def _polyline(rng: np.random.Generator, n_corners: int, per_edge: int) -> np.ndarray:
    way = rng.uniform(-1.0, 1.0, (n_corners + 2, 7))
    edges = [np.linspace(a, b, per_edge, endpoint=False) for a, b in itertools.pairwise(way)]
    return np.concatenate([*edges, way[-1:]])


def _distance_to_polyline(q: np.ndarray, P: np.ndarray) -> float:
    ab = P[1:] - P[:-1]
    t = np.clip(
        np.einsum("ij,ij->i", q - P[:-1], ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0, 1
    )
    return float(np.min(np.linalg.norm(q - (P[:-1] + t[:, None] * ab), axis=1)))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_limits_respected_and_end_points_kept(seed: int) -> None:
    P = _polyline(np.random.default_rng(seed), n_corners=3, per_edge=40)
    tp = time_parameterize(P, V, A, dt=0.02)
    assert np.array_equal(tp.q[0], P[0]) and np.array_equal(tp.q[-1], P[-1])
    assert np.all(tp.qd[0] == 0) and np.all(tp.qd[-1] == 0)
    assert np.all(np.diff(tp.t) > 0) and np.max(np.diff(tp.t)) <= 1.25 * 0.02 + 1e-12
    assert np.all(np.abs(tp.qd) <= V * (1 + 1e-6))
    acc = np.diff(tp.qd, axis=0) / np.diff(tp.t)[:, None]
    assert np.all(np.abs(acc) <= A * (1 + 1e-6))
    # Finite differences of the positions stay within the speed limits too.
    vel = np.diff(tp.q, axis=0) / np.diff(tp.t)[:, None]
    assert np.all(np.abs(vel) <= V * (1 + 1e-6))


def test_polyline_is_followed_exactly_and_the_arm_stops_at_its_corners() -> None:
    P = _polyline(np.random.default_rng(3), n_corners=2, per_edge=25)
    pieces = split_at_corners(P)
    assert len(pieces) == 3
    tp = time_parameterize(P, V, A, dt=0.02)
    assert max(_distance_to_polyline(q, P) for q in tp.q) < 1e-9
    for corner in (pieces[0][-1], pieces[1][-1]):
        k = int(np.argmin(np.linalg.norm(tp.q - corner, axis=1)))
        assert np.linalg.norm(tp.q[k] - corner) < 1e-9
        assert np.all(np.abs(tp.qd[k]) < 1e-9)


def test_a_smooth_curve_is_one_piece_within_limits() -> None:
    s = np.linspace(0.0, 1.0, 300)
    P = np.stack([0.5 * np.sin(2 * s + k) for k in range(7)], axis=1)
    assert len(split_at_corners(P)) == 1
    tp = time_parameterize(P, V, A, dt=0.01)
    assert np.all(np.abs(tp.qd) <= V * (1 + 1e-6))
    assert max(_distance_to_polyline(q, P) for q in tp.q) < 1e-4


def test_a_single_configuration_and_duplicates() -> None:
    q = np.full(7, 0.3)
    tp = time_parameterize(np.stack([q, q, q]), V, A, dt=0.02)
    assert tp.duration == 0.0 and tp.q.shape == (1, 7)
    tp2 = time_parameterize(np.stack([q, q, q + 0.1, q + 0.1]), V, A, dt=0.02)
    assert np.allclose(tp2.q[-1], q + 0.1) and tp2.duration > 0


def test_bad_input_is_refused() -> None:
    with pytest.raises(ConfigError):
        time_parameterize(np.zeros((0, 7)), V, A, dt=0.02)
    with pytest.raises(ConfigError):
        time_parameterize(np.zeros((3, 7)), V[:6], A, dt=0.02)
    with pytest.raises(ConfigError):
        time_parameterize(np.zeros((3, 7)), V, -A, dt=0.02)
    with pytest.raises(ConfigError):
        time_parameterize(np.zeros((3, 7)), V, A, dt=0.0)


@pytest.mark.parametrize("seed", [4, 5])
def test_a_straight_piece_in_closed_form_matches_toppra(seed: int) -> None:
    """The closed-form trapezoid along a line is what toppra finds there (to its grid), but exact."""
    import toppra
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    rng = np.random.default_rng(seed)
    q0, q1 = rng.uniform(-1.0, 1.0, 7), rng.uniform(-1.0, 1.0, 7)
    tp = time_parameterize(np.linspace(q0, q1, 30), V, A, dt=0.02)
    vl, al = np.column_stack([-V, V]) * 0.97, np.column_stack([-A, A]) * 0.97
    path = toppra.SplineInterpolator([0.0, float(np.linalg.norm(q1 - q0))], np.stack([q0, q1]))
    ref = algo.TOPPRA(
        [constraint.JointVelocityConstraint(vl), constraint.JointAccelerationConstraint(al)],
        path,
        gridpoints=np.linspace(0.0, path.duration, 200),
        parametrizer="ParametrizeConstAccel",
    ).compute_trajectory(0.0, 0.0)
    assert ref is not None
    assert tp.duration <= ref.duration * (1 + 1e-6) and tp.duration >= 0.995 * ref.duration
    inside = tp.t <= ref.duration
    assert np.max(np.abs(np.asarray(ref(tp.t[inside])) - tp.q[inside])) < 0.01
    # Some joint runs at its (scaled) speed or acceleration limit: nothing faster is allowed.
    assert np.max(np.abs(tp.qd) / (0.97 * V)) == pytest.approx(1.0, abs=1e-6) or np.max(
        np.abs(np.diff(tp.qd, axis=0) / np.diff(tp.t)[:, None]) / (0.97 * A)
    ) == pytest.approx(1.0, abs=1e-3)


def _jittery_arc(rng: np.random.Generator, n: int = 120) -> np.ndarray:
    """Samples of a smooth joint-space arc whose steps turn by degrees, like a planned tilt's IK poses."""
    s = np.linspace(0.0, 1.0, n)
    base = np.stack([0.6 * np.sin(1.5 * s + k) for k in range(7)], axis=1)
    return base + rng.normal(0.0, 4e-4, base.shape) * (np.arange(n)[:, None] % 2)


def test_a_smooth_pass_does_not_stop_at_the_corners_and_stays_between_the_samples() -> None:
    P = _jittery_arc(np.random.default_rng(6))
    assert len(split_at_corners(P)) > 20  # cut into pieces, the arm would stop 20 times and more
    stops = time_parameterize(P, V, A, dt=0.02)
    tp = time_parameterize(P, V, A, dt=0.02, corner_deg=None)
    assert tp.duration < 0.8 * stops.duration
    assert np.array_equal(tp.q[0], P[0]) and np.array_equal(tp.q[-1], P[-1])
    assert np.all(tp.qd[0] == 0) and np.all(tp.qd[-1] == 0)
    speed = np.linalg.norm(tp.qd, axis=1)
    inner = (tp.t > 0.15 * tp.duration) & (tp.t < 0.85 * tp.duration)
    assert speed[inner].min() > 0.05 * speed.max()  # at rest at its ends only
    assert np.all(np.abs(tp.qd) <= V * (1 + 1e-6))
    acc = np.diff(tp.qd, axis=0) / np.diff(tp.t)[:, None]
    assert np.all(np.abs(acc) <= A * 1.05)  # toppra meets the (0.97-scaled) limits on its grid
    # Every configuration lies, joint by joint, between two consecutive samples: no overshoot.
    lo, hi = np.minimum(P[1:], P[:-1]), np.maximum(P[1:], P[:-1])
    for q in tp.q:
        assert np.any(np.all((q >= lo - 1e-12) & (q <= hi + 1e-12), axis=1))


def test_a_smooth_pass_toppra_cannot_time_stops_at_its_sharp_turns() -> None:
    """A planned untilt (soft_scrub into red_plate, trial 76) that turns by 146 deg at one sample: toppra's
    solve of the whole pass fails, so the pass stops at its turns of more than 90 deg and is smooth
    between them; the samples are still followed in order and the limits kept."""
    P = np.load(Path(__file__).parent / "data" / "smooth_pass_reversal_path.npy")
    assert len(split_at_corners(P, 90.0)) == 3
    tp = time_parameterize(P, V, A, dt=0.005, corner_deg=None)
    assert np.array_equal(tp.q[0], P[0]) and np.array_equal(tp.q[-1], P[-1])
    assert np.all(np.abs(tp.qd) <= V * (1 + 1e-6))
    for corner in (P[86], P[90]):  # at rest at each sharp turn
        i = int(np.argmin(np.linalg.norm(tp.q - corner, axis=1)))
        assert np.linalg.norm(tp.q[i] - corner) < 1e-12 and np.all(tp.qd[i] == 0)
    stops = time_parameterize(P, V, A, dt=0.005)
    assert tp.duration < 0.85 * stops.duration  # still smooth between the turns


def test_a_smooth_pass_backwards_is_the_same_motion_run_backwards() -> None:
    P = _jittery_arc(np.random.default_rng(7))
    fwd = time_parameterize(P, V, A, dt=0.02, corner_deg=None)
    back = time_parameterize(P[::-1], V, A, dt=0.02, corner_deg=None)
    assert back.duration == fwd.duration
    inner = slice(1, -1)
    t_fwd = fwd.duration - back.t[inner]  # the same instants of the forward motion
    q_fwd = np.stack([np.interp(t_fwd, fwd.t, fwd.q[:, j]) for j in range(7)], axis=1)
    assert np.abs(back.q[inner] - q_fwd).max() < 2e-3  # interpolated between the forward samples
    assert np.array_equal(back.q[0], P[-1]) and np.array_equal(back.q[-1], P[0])


def test_a_smooth_pass_of_a_line_or_a_point_is_the_closed_form() -> None:
    q0, q1 = np.zeros(7), np.full(7, 0.4)
    line = np.linspace(q0, q1, 20)
    a, b = time_parameterize(line, V, A, dt=0.02), time_parameterize(line, V, A, dt=0.02, corner_deg=None)
    assert b.duration == pytest.approx(a.duration, rel=0.02)
    two = time_parameterize(np.stack([q0, q1]), V, A, dt=0.02, corner_deg=None)
    assert two.duration == a.duration
    assert time_parameterize(np.stack([q0, q0]), V, A, dt=0.02, corner_deg=None).duration == 0.0


@pytest.mark.parametrize("smooth", [False, True])
def test_the_lean_toppra_driver_gives_toppra_s_trajectory_to_the_last_bit(smooth: bool) -> None:
    """graspbench.sim.toppra_lean asks toppra's solver the same questions: same controllable sets,
    velocities, duration and sampled motion as toppra's own TOPPRA and ParametrizeConstAccel."""
    import toppra
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    from graspbench.sim import toppra_lean
    from graspbench.sim.timing import _MonotonePath

    P = _jittery_arc(np.random.default_rng(8), n=60)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    vl, al = np.column_stack([-V, V]) * 0.97, np.column_stack([-A, A]) * 0.97
    limits = [constraint.JointVelocityConstraint(vl), constraint.JointAccelerationConstraint(al)]
    grid = np.linspace(0.0, s[-1], 16 * P.shape[0] if smooth else 4 * P.shape[0])
    runs = []
    for make in (
        lambda path: algo.TOPPRA(limits, path, gridpoints=grid, parametrizer="ParametrizeConstAccel"),
        lambda path: toppra_lean.TOPPRA(limits, path, grid),
    ):
        path = _MonotonePath(s, P) if smooth else toppra.SplineInterpolator(s, P, bc_type="natural")
        inst = make(path)
        traj = inst.compute_trajectory(0.0, 0.0)
        assert traj is not None
        t = np.append(np.arange(0.0, traj.duration, 0.02), traj.duration)
        runs.append((inst.problem_data.K, inst.problem_data.sd_vec, traj.duration, traj(t), traj(t, 1)))
    ref, lean = runs
    assert ref[2] == lean[2] and ref[2] > 0.5
    for a, b in zip(ref, lean, strict=True):
        assert np.array_equal(a, b)
