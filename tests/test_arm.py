"""Tests of the arm model (graspbench.robot.arm): analytic IK verified against MuJoCo's FK.

The analytic solver has its own tests on the closed-form chain (tests/test_ik_srs.py); here every
solution goes through the compiled MJCF (mounting, link lengths, tool site) and MuJoCo's
``mj_kinematics``, and is cross-checked against numeric IK (mink) from random restarts.
"""

from __future__ import annotations

import subprocess
import sys

import mujoco
import numpy as np
import pytest
from arm_data import mujoco_fk, random_q

from graspbench import spatial
from graspbench.errors import ConfigError, InvalidPoseError, UnknownNameError
from graspbench.grasps import generate_grasps
from graspbench.metric_arm import arm_metric
from graspbench.robot.arm import DEFAULT_MOUNT_POS, DEFAULT_MOUNT_RPY, Arm, load_arm, mount_pose
from graspbench.robot.ik_numeric import NumericIK
from graspbench.robot.ik_srs import N_CONFIGS, arm_angle, psi_grid, srs_ik, within_limits, wrap_angle
from graspbench.world.catalog import load_object
from graspbench.world.collision import CollisionChecker
from graspbench.world.scene import SceneConfig, World, WorldSpec

STEP = np.deg2rad(5.0)


def self_motion_bound(D: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Largest joint change [rad] along the self-motion over an arm-angle change ``D`` [rad] from a
    posture whose smaller of |sin q2|, |sin q6| is ``s`` (derivation in tests/test_ik_srs.py);
    valid for D < s."""
    return np.maximum(D, np.log(s / np.maximum(s - D, 1e-300)))


def nearest_grid(psi: np.ndarray, grid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index of the nearest grid angle and its distance [rad] (on the circle)."""
    dist = np.abs(wrap_angle(grid[None, :] - np.asarray(psi)[:, None]))
    k = np.argmin(dist, axis=1)
    return k, dist[np.arange(len(k)), k]


def site_pose(model: mujoco.MjModel, q: np.ndarray, site: str = "grasp_site") -> np.ndarray:
    """World pose (4, 4) of a site at arm configuration ``q`` by mj_kinematics on a fresh MjData."""
    d = mujoco.MjData(model)
    d.qpos[:7] = q
    mujoco.mj_kinematics(model, d)
    sid = model.site(site).id
    return spatial.make_T(d.site_xmat[sid].reshape(3, 3), d.site_xpos[sid])


def test_mounted_model_matches_the_scene(arm: Arm) -> None:
    """The arm and the scene built on the same mounted robot agree bit for bit."""
    world = World(WorldSpec(object="master_chef_can"))
    np.testing.assert_array_equal(arm.T_world_base, world.T_world_base)
    np.testing.assert_array_equal(arm.shoulder_point, world.shoulder_point)
    np.testing.assert_array_equal(arm.joint_limits, world.joint_limits)
    np.testing.assert_allclose(arm.T_world_base, mount_pose(DEFAULT_MOUNT_POS, DEFAULT_MOUNT_RPY), atol=1e-12)
    q = np.array([0.3, -0.8, 1.1, 1.2, -0.4, 0.9, 2.0])
    for site in ("grasp_site", "attachment_site"):
        np.testing.assert_allclose(arm.fk(q, site), site_pose(world.model, q, site), atol=1e-12)
    np.testing.assert_allclose(arm.fk(q), arm.fk_analytic(q), atol=1e-12)


def test_another_mount_moves_arm_and_scene_together() -> None:
    """A scene with its arm mounted elsewhere and ``load_arm`` given that mount agree; the shoulder
    lies 0.240 m (link 1 + link 2 of the URDF chain) up the base z axis."""
    sc = SceneConfig(mount_pos=(0.05, -0.2, 0.9), mount_rpy=(-np.pi / 2, 0.0, 2.8))
    world = World(WorldSpec(object="master_chef_can", scene=sc))
    moved = load_arm("lwa4", sc.T_world_base)
    np.testing.assert_array_equal(moved.T_world_base, world.T_world_base)
    np.testing.assert_array_equal(moved.shoulder_point, world.shoulder_point)
    up = sc.T_world_base[:3, :3] @ [0.0, 0.0, 0.240]
    np.testing.assert_allclose(moved.shoulder_point, up + sc.mount_pos, atol=1e-15)
    q = np.array([-0.5, 0.7, 0.2, -1.3, 0.6, -0.4, 1.0])
    np.testing.assert_allclose(moved.fk(q), site_pose(world.model, q), atol=1e-12)
    with pytest.raises(InvalidPoseError):
        load_arm("lwa4", np.full((4, 4), np.nan))


def test_robot_package_does_not_import_the_world() -> None:
    code = "import sys, graspbench.robot.arm, graspbench.robot.ik_numeric; print(sorted(sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "graspbench.world" not in out and "graspbench.robot.arm" in out


def test_round_trip_through_mujoco_fk_10k_poses(arm: Arm) -> None:
    """EVERY in-limit solution of 10,000 reachable poses (24 arm angles x 8 configurations each)
    reproduces its target under MuJoCo's FK to 1e-9 m and 1e-9 rad (chord ||R_a - R_b||_F)."""
    rng = np.random.default_rng(10)
    q = random_q(arm, rng, 10_000)
    T = mujoco_fk(arm, q)
    psi = psi_grid(np.deg2rad(15.0))
    res = arm.ik_batch(T, psi)
    assert res.q.shape == (10_000, 24 * N_CONFIGS, 7) and res.ok.shape == (10_000, 24 * N_CONFIGS)
    gi, ci = np.nonzero(res.ok)
    Q = res.q[gi, ci]
    assert Q.shape[0] > 0.5 * res.ok.size  # most candidates of in-limit postures are in limits
    assert within_limits(Q, arm.joint_limits).all()
    assert not within_limits(res.q[~res.ok], arm.joint_limits).any()  # NaN counts as outside
    T_sol = mujoco_fk(arm, Q)
    dp = np.linalg.norm(T_sol[:, :3, 3] - T[gi, :3, 3], axis=-1)
    dr = np.linalg.norm(T_sol[:, :3, :3] - T[gi, :3, :3], axis=(-2, -1))
    assert dp.max() < 1e-9 and dr.max() < 1e-9
    # Almost every pose of an in-limit posture keeps solutions on this coarse grid.
    assert res.ok.any(axis=1).mean() > 0.99
    # ik() of one pose is the in-limit rows of ik_batch() of that pose.
    for i in range(5):
        sol = arm.ik(T[i], np.deg2rad(15.0))
        np.testing.assert_array_equal(sol, res.q[i][res.ok[i]])


def test_grid_solutions_contain_the_generating_posture(arm: Arm) -> None:
    """For random in-limit q, arm.ik(arm.fk(q)) has a solution within one grid step of q.

    At the grid angle nearest to q's arm angle (D <= step / 2 away) the solution of q's configuration
    differs from q by at most the self-motion bound. Postures away from the singularities (bound
    defined) and farther than the bound from every joint limit (so the neighbour is in limits)
    are checked; they are most of the draws.
    """
    rng = np.random.default_rng(11)
    q = random_q(arm, rng, 2000)
    T = mujoco_fk(arm, q)
    psi_q, config = arm_angle(arm.geometry, q)
    grid = psi_grid(STEP)
    k, D = nearest_grid(psi_q, grid)
    assert D.max() <= STEP / 2 + 1e-12
    s = np.minimum(np.abs(np.sin(q[:, 1])), np.abs(np.sin(q[:, 5])))
    bound = self_motion_bound(D, s)
    margin = np.minimum(q - arm.joint_limits[:, 0], arm.joint_limits[:, 1] - q).min(axis=1)
    checked = (s > D + 1e-3) & (margin > bound + 1e-9)
    assert checked.mean() > 0.8
    res = arm.ik_batch(T, grid)
    j = k * N_CONFIGS + config
    rows = np.arange(len(q))
    assert res.ok[rows, j][checked].all()
    dq = np.abs(wrap_angle(res.q[rows, j] - q)).max(axis=1)
    assert np.all(dq[checked] <= bound[checked] + 1e-9)
    # The same through the single-pose entry point: the nearest returned solution is that close.
    for i in np.flatnonzero(checked)[:200]:
        sol = arm.ik(T[i], STEP)
        best = np.abs(wrap_angle(sol - q[i])).max(axis=1).min()
        assert best <= bound[i] + 1e-9


def test_numeric_solutions_are_on_the_analytic_self_motion(each_arm: Arm) -> None:
    """Every solution mink finds from random restarts is an analytic solution.

    A mink solution maps to its (psi, configuration) by arm_angle; the analytic solution at that exact
    psi equals it, and the analytic solution at the nearest grid psi of that configuration is within
    the self-motion bound (and then among arm.ik's in-limit solutions when far enough from the limits).
    Run for every registered arm (the LWA4 and the iiwa 14).
    """
    arm = each_arm
    rng = np.random.default_rng(12)
    solver = NumericIK(arm)
    grid = psi_grid(STEP)
    n_checked = 0
    configs_seen: set[int] = set()
    for t, q_target in enumerate(random_q(arm, rng, 4)):
        T = arm.fk(q_target)
        Q = solver.solve(T, n_restarts=32, seed=t)
        assert Q.shape[0] >= 8
        assert within_limits(Q, arm.joint_limits).all()
        psi, config = arm_angle(arm.geometry, Q)
        configs_seen |= set(config.tolist())
        T_base = arm.T_base_world @ T
        exact, valid = srs_ik(arm.geometry, T_base, psi)  # (1, n * 8, 7): row 8 i + c is psi[i]
        idx = np.arange(len(Q)) * N_CONFIGS + config
        assert valid[0, idx].all()
        assert np.abs(wrap_angle(exact[0, idx] - Q)).max() < 1e-9
        k, D = nearest_grid(psi, grid)
        s = np.minimum(np.abs(np.sin(Q[:, 1])), np.abs(np.sin(Q[:, 5])))
        bound = self_motion_bound(D, s)
        res = arm.ik_batch(T, grid)
        near = res.q[0, k * N_CONFIGS + config]
        dq = np.abs(wrap_angle(near - Q)).max(axis=1)
        well = s > D + 1e-3
        assert np.all(dq[well] <= bound[well] + 1e-6)
        margin = np.minimum(Q - arm.joint_limits[:, 0], arm.joint_limits[:, 1] - Q).min(axis=1)
        inside = well & (margin > bound + 1e-6)
        sol = arm.ik(T, STEP)
        for i in np.flatnonzero(inside):
            assert np.abs(wrap_angle(sol - Q[i])).max(axis=1).min() <= bound[i] + 1e-6
        n_checked += int(inside.sum())
    assert n_checked >= 20
    assert len(configs_seen) >= 4


def test_bad_inputs(arm: Arm) -> None:
    T_nan = np.eye(4)
    T_nan[0, 3] = np.nan
    with pytest.raises(InvalidPoseError):
        arm.ik(T_nan)
    sheared = np.eye(4)
    sheared[0, 1] = 0.1
    with pytest.raises(InvalidPoseError):
        arm.ik(sheared)
    with pytest.raises(InvalidPoseError):
        arm.ik_batch(np.stack([np.eye(4), T_nan]), [0.0])
    with pytest.raises(UnknownNameError, match="lwa4"):
        load_arm("ur5")
    for step in (0.0, -0.1):
        with pytest.raises(ConfigError):
            arm.ik(arm.fk(np.zeros(7)), psi_step=step)
    far = spatial.translation(arm.shoulder_point + np.array([3.0, 0.0, 0.0]))
    sol = arm.ik(far)
    assert sol.shape == (0, 7)
    assert not arm.ik_batch(far, psi_grid(STEP)).ok.any()


def test_figure3_side_grasp_beats_top_grasp(arm: Arm) -> None:
    """Paper, figure 3: for an upright master chef can on the table, the best side grasp has more
    collision-free IK solutions (m_a, 5 deg arm-angle grid) than the best top grasp (87 vs 32 there;
    534 vs 420 here, of 576 candidates per grasp).
    """
    world = World(WorldSpec(object="master_chef_can"))
    sc = world.spec.scene
    T_world_object = spatial.make_T(np.eye(3), [0.55, -0.35, sc.table_top_z + sc.clearance])
    world.set_object_pose(T_world_object)
    grasps = generate_grasps(load_object("master_chef_can"), hand_check=world)
    family = np.array([g.family for g in grasps])
    assert {"side", "top"} <= set(family.tolist())
    res = arm_metric(
        arm,
        CollisionChecker(world),
        T_world_object,
        np.stack([g.T_object_hand for g in grasps]),
        np.stack([g.preshape for g in grasps]),
        psi_grid(STEP),
    )
    best_side = int(res.m_a[family == "side"].max())
    best_top = int(res.m_a[family == "top"].max())
    assert best_top > 0
    assert best_side > best_top
    # The reported solutions are free and reproduce their grasps.
    checker = CollisionChecker(world)
    for i in range(0, len(res.q), max(1, len(res.q) // 20)):
        g = grasps[int(res.grasp_index[i])]
        assert checker.is_free(res.q[i], g.preshape)
        np.testing.assert_allclose(arm.fk(res.q[i]), T_world_object @ g.T_object_hand, atol=1e-9)
