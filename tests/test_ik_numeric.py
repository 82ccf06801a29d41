"""Tests of the mink-based numeric IK (graspbench.robot.ik_numeric)."""

from __future__ import annotations

import numpy as np
import pytest
from arm_data import random_q

from graspbench import spatial
from graspbench.errors import ConfigError, InvalidPoseError
from graspbench.robot.arm import Arm
from graspbench.robot.ik_numeric import DEDUP_TOL, NumericIK, dedup, numeric_ik, pose_error
from graspbench.robot.ik_srs import within_limits


@pytest.fixture(scope="module")
def solver(arm: Arm) -> NumericIK:
    return NumericIK(arm)


def test_solutions_round_trip_and_are_distinct(arm: Arm, solver: NumericIK) -> None:
    rng = np.random.default_rng(0)
    n_sol = n_restarts = 0
    for t, q in enumerate(random_q(arm, rng, 8)):
        T = arm.fk(q)
        Q = solver.solve(T, n_restarts=16, seed=t)
        assert Q.ndim == 2 and Q.shape[1] == 7 and Q.shape[0] >= 1
        assert within_limits(Q, arm.joint_limits).all()
        dp, dr = pose_error(np.stack([arm.fk(x) for x in Q]), T)
        assert dp.max() < 1e-9 and dr.max() < 1e-9  # 1e-6 asked; refinement reaches rounding level
        st = solver.last_stats
        assert st.max_pos_err == pytest.approx(dp.max()) and st.max_rot_err == pytest.approx(dr.max())
        gap = np.abs(Q[:, None] - Q[None]).max(axis=2) + np.eye(len(Q))
        assert gap.min() >= DEDUP_TOL
        n_sol += st.n_converged
        n_restarts += st.n_restarts
    assert n_sol / n_restarts > 0.4  # most restarts converge (distinct or not)


def test_seeded_and_deterministic(arm: Arm, solver: NumericIK) -> None:
    T = arm.fk(np.array([0.4, 0.9, -0.3, 1.4, 0.2, -0.7, 0.5]))
    a = solver.solve(T, n_restarts=8, seed=3)
    b = NumericIK(arm).solve(T, n_restarts=8, seed=3)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, numeric_ik(arm, T, n_restarts=8, seed=3))


def test_tolerance_is_honoured_without_refinement(arm: Arm) -> None:
    T = arm.fk(np.array([-1.0, 0.6, 0.8, -1.2, 0.3, 1.1, -0.4]))
    Q = NumericIK(arm, refine_iters=0).solve(T, n_restarts=8, tol_pos=1e-4, tol_rot=1e-4)
    assert Q.shape[0] >= 1
    dp, dr = pose_error(np.stack([arm.fk(x) for x in Q]), T)
    assert dp.max() < 1e-4 and dr.max() < 1e-4


def test_hand_joints_stay_put(arm: Arm, solver: NumericIK) -> None:
    q_rest = solver.configuration.q[7:].copy()
    solver.solve(arm.fk(np.full(7, 0.3)), n_restarts=4)
    np.testing.assert_array_equal(solver.configuration.q[7:], q_rest)


def test_unreachable_and_invalid(arm: Arm, solver: NumericIK) -> None:
    far = spatial.translation(arm.shoulder_point + np.array([3.0, 0.0, 0.0]))
    Q = solver.solve(far, n_restarts=4, max_iters=100)
    assert Q.shape == (0, 7)
    assert solver.last_stats.n_converged == 0
    T_nan = np.eye(4)
    T_nan[1, 3] = np.nan
    with pytest.raises(InvalidPoseError):
        solver.solve(T_nan)
    sheared = np.eye(4)
    sheared[0, 1] = 0.2
    with pytest.raises(InvalidPoseError):
        solver.solve(sheared)
    with pytest.raises(ConfigError):
        solver.solve(np.stack([np.eye(4)] * 2))
    for kwargs in ({"n_restarts": 0}, {"max_iters": 0}, {"tol_pos": 0.0}, {"tol_rot": -1.0}):
        with pytest.raises(ConfigError):
            solver.solve(np.eye(4), **kwargs)  # type: ignore[arg-type]
    with pytest.raises(ConfigError):
        NumericIK(arm, lm_damping=-1.0)


def test_pose_error_and_dedup() -> None:
    T = spatial.make_T(spatial.rot_z(0.3), [0.1, 0.2, 0.3])
    U = spatial.make_T(spatial.rot_z(0.3 + 1e-12), [0.1, 0.2, 0.3 + 2e-12])
    dp, dr = pose_error(U, T)
    assert dp == pytest.approx(2e-12, rel=1e-3) and dr == pytest.approx(1e-12, rel=1e-3)
    dp, dr = pose_error(spatial.make_T(spatial.rot_x(np.pi), np.zeros(3)), np.eye(4))
    assert dr == pytest.approx(np.pi)
    Q = np.array([[0.0] * 7, [5e-5] + [0.0] * 6, [2e-4] + [0.0] * 6, [0.0] * 7])
    np.testing.assert_array_equal(dedup(Q), Q[[0, 2]])
    assert dedup(np.zeros((0, 7))).shape == (0, 7)
