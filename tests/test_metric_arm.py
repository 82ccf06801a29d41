"""Tests of the batched arm metric (graspbench.metric_arm) against one-at-a-time computations:
``arm.ik`` solutions checked with ``is_free`` in a plain loop, MuJoCo FK, and a loop over goal
options for ``first_feasible_pose``.
"""

from __future__ import annotations

import numpy as np
import pytest

from graspbench import spatial
from graspbench.grasps import Grasp, generate_grasps
from graspbench.metric_arm import ArmMetric, arm_metric, first_feasible_pose, grasp_poses
from graspbench.robot.arm import Arm
from graspbench.robot.ik_srs import psi_grid
from graspbench.world.collision import CollisionChecker
from graspbench.world.scene import SceneConfig, World, WorldSpec

SC = SceneConfig()
STEP = np.deg2rad(10.0)
PSI = psi_grid(STEP)
T_START = spatial.make_T(spatial.rot_z(0.3), [0.55, -0.35, SC.table_top_z + SC.clearance])


Setup = tuple[World, CollisionChecker, list[Grasp]]


@pytest.fixture(scope="module")
def setup() -> Setup:
    world = World(WorldSpec(object="master_chef_can", fixture="box"))
    world.set_fixture_pose(spatial.make_T(np.eye(3), [0.45, -0.10, SC.table_top_z]))
    checker = CollisionChecker(world)
    world.set_object_pose(T_START)
    grasps = generate_grasps(world.object_model, hand_check=world)
    return world, checker, grasps


def stack(grasps: list[Grasp]) -> tuple[np.ndarray, np.ndarray]:
    return np.stack([g.T_object_hand for g in grasps]), np.stack([g.preshape for g in grasps])


def pick(grasps: list[Grasp]) -> list[Grasp]:
    """A few side and top grasps from around the object (some reachable, some not)."""
    side = [g for g in grasps if g.family == "side"]
    top = [g for g in grasps if g.family == "top"]
    return side[::9] + top[::4]


def test_m_a_equals_a_loop_over_ik_and_is_free(
    arm: Arm, setup: tuple[World, CollisionChecker, list[Grasp]]
) -> None:
    world, checker, grasps = setup
    world.set_object_pose(T_START)
    chosen = pick(grasps)
    T_oh, pre = stack(chosen)
    res = arm_metric(arm, checker, T_START, T_oh, pre, PSI)
    assert isinstance(res, ArmMetric) and res.m_a.shape == (len(chosen),)
    single = CollisionChecker(world)
    n_candidates = 0
    for i, g in enumerate(chosen):
        sols = arm.ik(T_START @ g.T_object_hand, STEP)
        n_candidates += len(sols)
        free = np.array([single.is_free(q, g.preshape) for q in sols], dtype=bool)
        assert res.m_a[i] == free.sum()
        np.testing.assert_array_equal(res.solutions(i), sols[free])
    assert res.n_candidates == n_candidates
    assert res.m_a.sum() == len(res.q) == len(res.grasp_index)
    # The set mixes grasps with many, few and no free solutions, and some collisions were filtered.
    assert res.m_a.max() > 50 and (res.m_a == 0).any() and res.n_candidates > res.m_a.sum()


def test_every_solution_reaches_its_grasp(
    arm: Arm, setup: tuple[World, CollisionChecker, list[Grasp]]
) -> None:
    world, checker, grasps = setup
    world.set_object_pose(T_START)
    T_oh, pre = stack(grasps)
    res = arm_metric(arm, checker, T_START, T_oh, pre, PSI)
    assert len(res.q) > 1000
    targets = grasp_poses(T_START, T_oh)
    lim = arm.joint_limits
    for q, gi in zip(res.q, res.grasp_index, strict=True):
        T = arm.fk(q)
        assert np.abs(T[:3, 3] - targets[gi][:3, 3]).max() < 1e-9
        assert np.abs(T[:3, :3] - targets[gi][:3, :3]).max() < 1e-9
        assert np.all((q >= lim[:, 0]) & (q <= lim[:, 1]))
    assert checker.free_mask(res.q, pre[res.grasp_index]).all()


def test_first_feasible_pose_matches_a_loop(
    arm: Arm, setup: tuple[World, CollisionChecker, list[Grasp]]
) -> None:
    """Options: out of reach, sunk 6 cm into the table (reachable; only top grasps
    are free there), two poses on
    the table. Each grasp's index is the first option with m_a > 0 (arm_metric at each option in
    turn) and its m_a is arm_metric's there."""
    world, checker, grasps = setup
    chosen = pick(grasps)
    T_oh, pre = stack(chosen)
    far = spatial.make_T(np.eye(3), [2.5, -0.3, SC.table_top_z])
    sunk = T_START @ spatial.make_T(np.eye(3), [0.0, 0.0, -0.06])
    other = spatial.make_T(spatial.rot_z(-1.2), [0.40, -0.55, SC.table_top_z + SC.clearance])
    options = np.stack([far, sunk, T_START, other])
    assert not arm.ik_batch(grasp_poses(far, T_oh), PSI).ok.any()

    m_a_loop = np.zeros((len(options), len(chosen)), dtype=int)
    for k, T in enumerate(options):
        world.set_object_pose(T)
        m_a_loop[k] = arm_metric(arm, checker, T, T_oh, pre, PSI).m_a
    feasible = m_a_loop > 0
    expected = np.where(feasible.any(axis=0), np.argmax(feasible, axis=0), -1)
    expected_m_a = np.where(expected >= 0, m_a_loop[np.maximum(expected, 0), np.arange(len(chosen))], 0)
    # The options are informative: grasps stop at different options, some at none.
    assert {1, 2, 3} <= set(expected.tolist()) and (expected == -1).any()

    index, m_a = first_feasible_pose(arm, checker, options, T_oh, pre, PSI)
    np.testing.assert_array_equal(index, expected)
    np.testing.assert_array_equal(m_a, expected_m_a)

    # Unreachable first, reachable second: every grasp feasible on the table stops at index 1.
    index2, m_a2 = first_feasible_pose(arm, checker, np.stack([far, T_START]), T_oh, pre, PSI)
    np.testing.assert_array_equal(index2, np.where(m_a_loop[2] > 0, 1, -1))
    np.testing.assert_array_equal(m_a2, m_a_loop[2])

    # A coarser existence grid never finds a pose the full grid misses.
    index3, m_a3 = first_feasible_pose(arm, checker, options, T_oh, pre, PSI, psi_exist=PSI[::3])
    found = index3 >= 0
    assert np.all(index3[found] >= expected[found])
    np.testing.assert_array_equal(m_a3[found], m_a_loop[index3[found], np.nonzero(found)[0]])

    # Nothing reachable: -1 and 0 for every grasp.
    far2 = far @ spatial.make_T(np.eye(3), [0.0, 1.0, 0.0])
    index4, m_a4 = first_feasible_pose(arm, checker, np.stack([far, far2]), T_oh, pre, PSI)
    np.testing.assert_array_equal(index4, -1)
    np.testing.assert_array_equal(m_a4, 0)
    world.set_object_pose(T_START)
