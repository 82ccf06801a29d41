"""Tests of the analytic S-R-S inverse kinematics (graspbench.robot.ik_srs)."""

from __future__ import annotations

import numpy as np
import pytest

from graspbench.errors import ConfigError, InvalidPoseError
from graspbench.robot.ik_srs import (
    N_CONFIGS,
    SrsGeometry,
    arm_angle,
    psi_grid,
    srs_fk,
    srs_ik,
    within_limits,
    wrap_angle,
)
from graspbench.spatial import make_T, rot_z, rpy_to_R, translation

# LWA4D joint limits [rad] (reference/lwa4d.md).
LIMITS = np.array([3.1216, 2.12, 3.1216, 2.16, 3.1216, 2.07, 2.94])[:, None] * np.array([-1.0, 1.0])
GEOM = SrsGeometry.lwa4d(tool_offset=0.15)  # grasp point of the SDH: d_wt = 0.2324 m
STEP = np.deg2rad(5.0)


def random_q(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.uniform(LIMITS[:, 0], LIMITS[:, 1], size=(n, 7))


def rot_err(R_a: np.ndarray, R_b: np.ndarray) -> np.ndarray:
    """Angle [rad] of R_a^T R_b from the chord ||R_a - R_b||_F = 2 sqrt(2) sin(angle / 2), exact near 0."""
    chord = np.linalg.norm(R_a - R_b, axis=(-2, -1))
    return 2.0 * np.arcsin(np.minimum(chord / (2.0 * np.sqrt(2.0)), 1.0))


def pose_errors(geom: SrsGeometry, T: np.ndarray, q: np.ndarray, valid: np.ndarray) -> tuple[float, float]:
    """Largest position [m] and rotation [rad] errors of valid solutions q (P, N, 7) of poses T (P, 4, 4)."""
    T_sol = srs_fk(geom, np.where(valid[..., None], q, 0.0))
    T_ref = np.broadcast_to(T[:, None], T_sol.shape)
    dp = np.linalg.norm(T_sol[..., :3, 3] - T_ref[..., :3, 3], axis=-1)
    dr = rot_err(T_ref[..., :3, :3], T_sol[..., :3, :3])
    return float(np.max(dp[valid], initial=0.0)), float(np.max(dr[valid], initial=0.0))


def urdf_fk(q: np.ndarray, d_wt: float) -> np.ndarray:
    """The chain of the reference table, joint by joint with spatial helpers."""
    z = [0.0, 0.240, 0.0, 0.328, 0.0, 0.323, 0.0]
    rpy = [(0.0, 0.0, 0.0)] + [(-np.pi / 2, -np.pi / 2, 0.0), (np.pi / 2, 0.0, np.pi / 2)] * 3
    T = np.eye(4)
    for i in range(7):
        T = T @ translation([0.0, 0.0, z[i]]) @ make_T(rpy_to_R(*rpy[i]), np.zeros(3))
        T = T @ make_T(rot_z(q[i]), np.zeros(3))
    return T @ translation([0.0, 0.0, d_wt])


def dh_fk(q: np.ndarray, d_wt: float) -> np.ndarray:
    """Standard DH equivalent of the reference, with theta4 = -q4."""
    alpha = [-np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, np.pi / 2, 0.0]
    d = [0.240, 0.0, 0.328, 0.0, 0.323, 0.0, d_wt]
    theta = q * np.array([1, 1, 1, -1, 1, 1, 1])
    T = np.eye(4)
    for th, al, di in zip(theta, alpha, d, strict=True):
        c, s, ca, sa = np.cos(th), np.sin(th), np.cos(al), np.sin(al)
        T = T @ np.array([[c, -s * ca, s * sa, 0], [s, c * ca, -c * sa, 0], [0, sa, ca, di], [0, 0, 0, 1]])
    return T


def test_fk_matches_urdf_chain_and_dh() -> None:
    rng = np.random.default_rng(0)
    q = random_q(rng, 50)
    T = srs_fk(GEOM, q)
    assert T.shape == (50, 4, 4)
    for i in range(50):
        np.testing.assert_allclose(T[i], urdf_fk(q[i], 0.2324), atol=1e-12)
        np.testing.assert_allclose(T[i], dh_fk(q[i], 0.2324), atol=1e-12)
    # Home posture: arm straight up along base z.
    p_home = srs_fk(GEOM, np.zeros(7))[:3, 3]
    np.testing.assert_allclose(p_home, [0.0, 0.0, 0.240 + 0.328 + 0.323 + 0.2324], atol=1e-12)


def test_round_trip_random_reachable_poses() -> None:
    """10,000 poses of random in-limit joint vectors x 24 arm angles x 8 configurations.

    Every candidate of a reachable pose is valid (fraction 1.0): validity depends only on the
    shoulder-wrist distance, and every other step of the solution is defined everywhere (the
    singular cases pick a reference angle instead of dividing by zero).
    """
    rng = np.random.default_rng(1)
    q = random_q(rng, 10_000)
    T = srs_fk(GEOM, q)
    psi = psi_grid(np.deg2rad(15.0))
    n_valid = n_all = 0
    for chunk in np.array_split(np.arange(len(q)), 10):
        q_sol, valid = srs_ik(GEOM, T[chunk], psi)
        assert q_sol.shape == (len(chunk), len(psi) * N_CONFIGS, 7)
        assert valid.shape == q_sol.shape[:2]
        dp, dr = pose_errors(GEOM, T[chunk], q_sol, valid)
        assert dp < 1e-9 and dr < 1e-9
        assert np.all(q_sol[valid] > -np.pi) and np.all(q_sol[valid] <= np.pi)
        assert np.all(np.isnan(q_sol[~valid]))
        n_valid += int(valid.sum())
        n_all += valid.size
    assert n_all == 10_000 * 24 * 8
    assert n_valid / n_all == 1.0


def test_round_trip_singular_postures() -> None:
    """Shoulder (q2 = 0), elbow (q4 = 0, stretched), wrist (q6 = 0) singularities, and the
    shoulder-wrist line along base +z or -z (reference plane undefined): still valid and exact."""
    a, b = GEOM.d_se, GEOM.d_ew
    th4 = 1.0
    phi = np.arctan2(b * np.sin(th4), a + b * np.cos(th4))
    q = np.array(
        [
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.3, 0.0, 0.2, 0.0, 0.1, 0.0, 0.4],
            [0.3, 1e-9, 0.2, 1e-9, 0.1, -1e-9, 0.4],
            [1.0, 0.5, 0.0, -1e-7, 0.2, 0.3, 0.1],
            [0.4, 1.2, -0.7, 0.9, 0.6, 1e-12, -2.0],
            [0.4, phi, 0.0, -th4, 0.6, 0.5, -2.0],  # wrist straight above the shoulder
            [0.4, phi + 1e-10, 0.3, -th4, 0.6, 0.5, -2.0],
            [0.4, np.pi + phi, 0.0, -th4, 0.6, 0.5, -2.0],  # straight below
            [0.0, np.pi, 0.0, 0.0, 0.0, 0.0, 0.0],
        ]
    )
    T = srs_fk(GEOM, q)
    q_sol, valid = srs_ik(GEOM, T, psi_grid(STEP))
    assert valid.all()
    dp, dr = pose_errors(GEOM, T, q_sol, valid)
    assert dp < 1e-9 and dr < 1e-9


def test_tool_rotation_round_trip() -> None:
    rng = np.random.default_rng(2)
    geom = SrsGeometry.lwa4d(0.1, rpy_to_R(0.3, -1.1, 2.0))
    T = srs_fk(geom, random_q(rng, 300))
    q_sol, valid = srs_ik(geom, T, psi_grid(np.deg2rad(30.0)))
    assert valid.all()
    dp, dr = pose_errors(geom, T, q_sol, valid)
    assert dp < 1e-9 and dr < 1e-9


def test_arm_angle_solution_is_returned_exactly() -> None:
    """At the arm angle of q, the solution of q's configuration is q itself."""
    rng = np.random.default_rng(3)
    q = random_q(rng, 300)
    psi, config = arm_angle(GEOM, q)
    assert np.all((psi > -np.pi) & (psi <= np.pi))
    assert set(np.unique(config)) == set(range(8))
    T = srs_fk(GEOM, q)
    for i in range(len(q)):
        q_sol, valid = srs_ik(GEOM, T[i], [psi[i]])
        assert valid[0, config[i]]
        assert np.abs(wrap_angle(q_sol[0, config[i]] - q[i])).max() < 1e-9


def test_grid_contains_a_solution_near_q() -> None:
    """On the grid, the solution of q's configuration at the grid angle nearest to q's arm angle
    (at most step / 2 away) is within the self-motion bound of q.

    Along the self-motion, frame 3 turns about u at rate dpsi, and so does frame 7 relative to frame 4.
    The shoulder and wrist are Euler-like triples (middle axis orthogonal to both outer ones), so
    |dq2|, |dq6| <= |dpsi| and |dq1|, |dq3| <= |dpsi| / |sin q2|, |dq5|, |dq7| <= |dpsi| / |sin q6|;
    q4 is constant. With |sin q2| >= s - |psi' - psi| along the way (s the smaller |sin| at q),
    integrating gives max |dq| <= max(D, ln(s / (s - D))) for D = |psi_grid - psi_q| < s.
    """
    rng = np.random.default_rng(4)
    q = random_q(rng, 2000)
    psi_q, config = arm_angle(GEOM, q)
    grid = psi_grid(STEP)
    q_sol, valid = srs_ik(GEOM, srs_fk(GEOM, q), grid)
    dist = np.abs(wrap_angle(grid[None, :] - psi_q[:, None]))
    k = np.argmin(dist, axis=1)
    D = dist[np.arange(len(q)), k]
    assert D.max() <= STEP / 2 + 1e-12
    s = np.minimum(np.abs(np.sin(q[:, 1])), np.abs(np.sin(q[:, 5])))
    ok = s > D + 1e-3
    assert ok.mean() > 0.9
    bound = np.maximum(D, np.log(s / np.where(ok, s - D, 1.0)))
    j = k * N_CONFIGS + config
    near = q_sol[np.arange(len(q)), j]
    assert valid[np.arange(len(q)), j].all()
    dq = np.abs(wrap_angle(near - q)).max(axis=1)
    assert np.all(dq[ok] <= bound[ok] + 1e-9)
    # Whatever the conditioning, the best of all solutions is no farther than the same-branch one.
    best = np.nanmin(np.abs(wrap_angle(q_sol - q[:, None])).max(axis=2), axis=1)
    assert np.all(best <= dq + 1e-12)
    assert np.median(best) < STEP


def test_vectorized_equals_per_pose_loop() -> None:
    rng = np.random.default_rng(5)
    T = srs_fk(GEOM, random_q(rng, 37))
    T[5, :3, 3] += [3.0, 0.0, 0.0]  # one unreachable pose among them
    psi = psi_grid(np.deg2rad(7.0))
    q_all, valid_all = srs_ik(GEOM, T, psi)
    for i in range(len(T)):
        q_one, valid_one = srs_ik(GEOM, T[i], psi)
        assert np.array_equal(q_all[i], q_one[0], equal_nan=True)
        assert np.array_equal(valid_all[i], valid_one[0])
    assert not valid_all[5].any() and valid_all[np.arange(37) != 5].all()


def test_unreachable_poses_are_invalid() -> None:
    far = translation([3.0, 0.0, 0.0])
    wrist_at_shoulder = translation([0.0, 0.0, GEOM.d_bs + GEOM.d_wt])  # closer than |d_se - d_ew|
    q_sol, valid = srs_ik(GEOM, np.stack([far, wrist_at_shoulder]), psi_grid(STEP))
    assert q_sol.shape == (2, 72 * 8, 7)
    assert not valid.any()
    assert np.isnan(q_sol).all()


def test_invalid_inputs_raise() -> None:
    T_nan = np.eye(4)
    T_nan[0, 3] = np.nan
    with pytest.raises(InvalidPoseError):
        srs_ik(GEOM, T_nan, [0.0])
    with pytest.raises(ConfigError):
        srs_ik(GEOM, np.eye(4), [np.nan])
    for step in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ConfigError):
            psi_grid(step)
    with pytest.raises(ConfigError):
        SrsGeometry(0.24, -0.3, 0.3, 0.1)
    with pytest.raises(ConfigError):
        SrsGeometry(0.24, 0.3, 0.3, 0.1, R_flange_tool=2.0 * np.eye(3))


def test_psi_grid() -> None:
    grid = psi_grid(STEP)
    assert len(grid) == 72
    assert grid[0] == -np.pi and grid[-1] < np.pi
    np.testing.assert_allclose(np.diff(grid), STEP)
    assert len(psi_grid(2 * np.pi / 7)) == 7
    assert len(psi_grid(1.0)) == 7
    np.testing.assert_array_equal(psi_grid(10.0), [-np.pi])


def test_within_limits() -> None:
    q = np.zeros((3, 7))
    q[1, 3] = 2.2
    q[2, 0] = np.nan
    np.testing.assert_array_equal(within_limits(q, LIMITS), [True, False, False])
    assert within_limits(np.zeros(7), LIMITS).shape == ()
    with pytest.raises(ConfigError):
        within_limits(q, LIMITS[:6])
    with pytest.raises(ConfigError):
        within_limits(q, LIMITS[:, ::-1])
