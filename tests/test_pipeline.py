"""Tests of the task planner: a fixed easy pick-and-place, a pour, failure reasons, bad input.

Real MuJoCo world and OMPL; every planned path is re-checked densely here, with the world in the
state of each segment (object at the start, held, or standing at the goal).
"""

from __future__ import annotations

import itertools
import subprocess
import sys

import numpy as np
import pytest

from graspbench import spatial
from graspbench.errors import ConfigError, UnknownNameError
from graspbench.experiment.key import TrialKey
from graspbench.experiment.trial import StudySettings, bench, draw_instance
from graspbench.metric_arm import arm_metric, first_feasible_pose
from graspbench.planning import pipeline
from graspbench.planning.config import PlannerConfig
from graspbench.planning.ompl import PLANNERS, densify, plan
from graspbench.planning.pipeline import Outcome, Segment, hand_path_length, home_configuration
from graspbench.robot.ik_srs import psi_grid
from graspbench.tasks.pick_place import goal_pose_options, referential_yaw
from graspbench.vocabulary import FAILURE

# A budget no OMPL call here comes near (they need ~0.3 s): results do not depend on the load of
# the machine the tests share.
SETTINGS = StudySettings(planner=PlannerConfig(time_limit_s=10.0))
PP_KEY = TrialKey("pick_place", "on_table", "pringles", None, 0, 0)
POUR_KEY = TrialKey("pour", "pour", "pringles", "red_bowl", 0, 0)
CHECK_STEP = 0.005  # [rad], finer than the planner's own validation step
SEED = 1234


@pytest.fixture(scope="module")
def easy():  # type: ignore[no-untyped-def]
    """The bench, and a fixed easy pick-and-place instance with one chosen side grasp."""
    b = bench(SETTINGS, PP_KEY)
    arm = b.arm
    sc = SETTINGS.scene
    z = sc.table_top_z + sc.clearance
    w = b.world
    w.detach()
    w.set_hand(b.preshapes[0])
    T_s = spatial.make_T(np.eye(3), [0.55, -0.40, z])
    p_g = np.array([0.55, -0.20, z])
    psi = psi_grid(np.deg2rad(SETTINGS.metric.psi_step_deg))
    w.set_object_pose(T_s)
    start = arm_metric(arm, b.checker, T_s, b.T_object_hand, b.preshapes, psi)
    side = np.array([g.family == "side" for g in b.grasps])
    gamma = referential_yaw(w.shoulder_point, T_s[:3, 3], p_g)
    opts = goal_pose_options(T_s, p_g, gamma, SETTINGS.pick_place.goal_yaw_steps)
    idx, _ = first_feasible_pose(arm, b.checker, opts, b.T_object_hand, b.preshapes, psi)
    ok = np.nonzero(side & (start.m_a > 0) & (idx >= 0))[0]
    assert ok.size, "the easy instance has no side grasp feasible at start and goal"
    # The one approaching straightest from the robot's side (lowest such grasp on ties).
    d = (T_s[:3, 3] - w.shoulder_point)[:2]
    along = np.array([(T_s @ b.T_object_hand[i])[:2, 2] @ d / np.linalg.norm(d) for i in ok])
    g = int(ok[np.argmax(np.round(along, 6))])
    w.set_object_pose(T_s)
    return arm, b, T_s, opts[idx[g]], g, start


def _plan(b, task: str, T_s, T_g, g: int, Q, seed: int = SEED) -> Outcome:  # type: ignore[no-untyped-def]
    return b.planner.plan_task(task, T_s, T_g, b.T_object_hand[g], b.preshapes[g], Q, seed=seed)


def _recheck(arm, b, outcome: Outcome, g: int, T_s, T_g, pour: bool) -> None:  # type: ignore[no-untyped-def]
    """Every segment densified to CHECK_STEP is collision-free in that segment's world state."""
    w = b.world
    segs = outcome.segments
    held = [s.held for s in segs]
    first_held = held.index(True)
    lo, hi = arm.joint_limits[:, 0], arm.joint_limits[:, 1]
    w.set_hand(b.preshapes[g])
    try:
        for i, s in enumerate(segs):
            if s.held:
                w.attach(b.T_object_hand[g])
            else:
                w.detach()
                w.set_object_pose(T_s if i < first_held else T_g)
            dense = densify(s.path, CHECK_STEP)
            assert np.all((dense >= lo - 1e-12) & (dense <= hi + 1e-12)), s.name
            free = b.checker.free_mask(dense)
            assert free.all(), f"segment {s.name} collides at {np.count_nonzero(~free)} of {len(dense)} rows"
    finally:
        w.detach()
        w.set_object_pose(T_s)
    if pour:
        assert all(held[first_held:]), "the poured object is held from the lift on"


def _continuous(outcome: Outcome, q_home: np.ndarray, step: float) -> None:
    segs = outcome.segments
    np.testing.assert_allclose(segs[0].path[0], q_home, atol=1e-12)
    np.testing.assert_allclose(segs[-1].path[-1], q_home, atol=1e-12)
    for a, c in itertools.pairwise(segs):
        np.testing.assert_allclose(a.path[-1], c.path[0], atol=1e-12, err_msg=f"{a.name} → {c.name}")
    P = outcome.path
    assert np.max(np.abs(np.diff(P, axis=0))) <= step + 1e-12


# ---------------------------------------------------------------------------- an easy pick-and-place
def test_easy_pick_place_succeeds_with_a_valid_path(easy) -> None:  # type: ignore[no-untyped-def]
    arm, b, T_s, T_g, g, start = easy
    out = _plan(b, "pick_place", T_s, T_g, g, start.solutions(g))
    assert out.success, out.failure_reason
    assert out.failure_reason == ""
    names = [s.name for s in out.segments]
    assert names == ["reach", "approach", "lift", "transport", "place", "retreat", "return"]
    assert [s.held for s in out.segments] == [False, False, True, True, True, False, False]
    assert any(s.planned for s in out.segments)  # OMPL paths are among those re-checked
    _continuous(out, b.planner.q_home, SETTINGS.planner.validate_step_rad)
    _recheck(arm, b, out, g, T_s, T_g, pour=False)
    # The hand is at the grasp when it closes and at the placed grasp when it opens.
    seg = {s.name: s for s in out.segments}
    np.testing.assert_allclose(arm.fk(seg["approach"].path[-1]), T_s @ b.T_object_hand[g], atol=1e-6)
    np.testing.assert_allclose(arm.fk(seg["place"].path[-1]), T_g @ b.T_object_hand[g], atol=1e-6)
    assert out.plan_time_s > 0 and out.n_checks > 0
    assert set(out.segment_times_s) >= set(names)


def test_displacement_is_the_grasp_point_path_length(easy) -> None:  # type: ignore[no-untyped-def]
    arm, b, T_s, T_g, g, start = easy
    out = _plan(b, "pick_place", T_s, T_g, g, start.solutions(g))
    assert out.success, out.failure_reason
    P = out.path
    assert out.hand_disp_m == pytest.approx(hand_path_length(arm, P), abs=1e-12)
    p = np.array([arm.fk(q)[:3, 3] for q in P])  # MuJoCo's grasp_site, not the closed form
    by_mujoco = float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))
    assert out.hand_disp_m == pytest.approx(by_mujoco, abs=1e-9)
    # At least there and back plus the transport: twice the home → object distance, roughly.
    assert out.hand_disp_m > np.linalg.norm(T_g[:3, 3] - T_s[:3, 3])


def test_planning_is_reproducible_with_a_seed(easy) -> None:  # type: ignore[no-untyped-def]
    _, b, T_s, T_g, g, start = easy
    a = _plan(b, "pick_place", T_s, T_g, g, start.solutions(g))
    c = _plan(b, "pick_place", T_s, T_g, g, start.solutions(g))
    assert a.success and c.success
    np.testing.assert_array_equal(a.path, c.path)
    assert a.hand_disp_m == c.hand_disp_m


def test_the_planner_settings_reach_ompl(easy, monkeypatch: pytest.MonkeyPatch) -> None:  # type: ignore[no-untyped-def]
    _, b, T_s, T_g, g, start = easy
    calls: list[dict] = []

    def spy(*args, **kwargs):  # type: ignore[no-untyped-def]
        calls.append(kwargs)
        return plan(*args, **kwargs)

    monkeypatch.setattr(pipeline, "plan", spy)
    out = _plan(b, "pick_place", T_s, T_g, g, start.solutions(g))
    assert out.success and calls
    cfg = b.planner.cfg
    for kw in calls:
        assert kw["time_limit_s"] == cfg.time_limit_s
        assert kw["simplify"] == cfg.simplify
        # The simplification stops on its check budget, so the path does not depend on the clock.
        assert kw["simplify_checks"] == cfg.simplify_checks
        assert kw["simplify_time_s"] == cfg.simplify_time_s
        assert kw["validate_step_rad"] == cfg.validate_step_rad


def test_hand_path_length_of_short_paths(easy) -> None:  # type: ignore[no-untyped-def]
    arm = easy[0]
    q = easy[1].planner.q_home
    assert hand_path_length(arm, np.zeros((0, 7))) == 0.0
    assert hand_path_length(arm, q[None]) == 0.0
    assert hand_path_length(arm, np.stack([q, q])) == 0.0


def test_home_configuration_is_free_and_at_the_ready_pose(easy) -> None:  # type: ignore[no-untyped-def]
    arm, b = easy[0], easy[1]
    b.world.detach()
    b.world.hide_object()
    ready = spatial.make_T(np.diag([1.0, -1.0, -1.0]), SETTINGS.ready_pos)
    q = home_configuration(arm, b.checker, ready)
    assert b.checker.is_free(q)
    np.testing.assert_allclose(arm.fk(q), ready, atol=1e-6)
    with pytest.raises(ConfigError, match="ready pose"):
        home_configuration(arm, b.checker, spatial.make_T(np.eye(3), [3.0, 0.0, 1.0]))
    b.world.set_object_pose(easy[2])


# ---------------------------------------------------------------------------- failures
def test_no_goal_guess(easy) -> None:  # type: ignore[no-untyped-def]
    _, b, T_s, _, g, start = easy
    out = _plan(b, "pick_place", T_s, None, g, start.solutions(g))
    assert not out.success and out.failure_reason == "no_goal_guess"
    assert np.isnan(out.hand_disp_m) and out.segments == () and out.path.shape == (0, 7)


def test_unreachable_goal_is_no_ik_goal(easy) -> None:  # type: ignore[no-untyped-def]
    _, b, T_s, T_g, g, start = easy
    far = T_g.copy()
    far[:2, 3] = [2.5, 1.5]
    out = _plan(b, "pick_place", T_s, far, g, start.solutions(g))
    assert not out.success and out.failure_reason == "no_ik_goal"
    assert not b.world.held  # the planner releases the object whatever happens


def test_no_grasp_configuration_is_no_ik_start(easy) -> None:  # type: ignore[no-untyped-def]
    _, b, T_s, T_g, g, _ = easy
    out = _plan(b, "pick_place", T_s, T_g, g, np.zeros((0, 7)))
    assert not out.success and out.failure_reason == "no_ik_start"


def test_unknown_task_is_refused(easy) -> None:  # type: ignore[no-untyped-def]
    _, b, T_s, T_g, g, start = easy
    n0 = b.checker.n_checks
    with pytest.raises(ConfigError, match="pick_place or pour"):
        _plan(b, "fly", T_s, T_g, g, start.solutions(g))
    assert b.checker.n_checks == n0  # refused before any work


def test_planner_config_rejects_unknown_names_and_bad_values() -> None:
    with pytest.raises(UnknownNameError) as e:
        PlannerConfig("nope")  # the planner's name is the first field
    assert "RRTConnect" in str(e.value) and "\n" not in str(e.value)
    assert PlannerConfig("rrtconnect").ompl_name == "RRTConnect"  # case-insensitive
    assert "RRT" in PLANNERS
    for kw in (
        {"time_limit_s": 0.0},
        {"validate_step_rad": -1.0},
        {"lift_height": -0.1},
        {"max_goal_configs": 0},
    ):
        with pytest.raises(ConfigError):
            PlannerConfig(**kw)  # type: ignore[arg-type]


def test_planner_config_loads_without_ompl() -> None:
    code = (
        "import sys; import graspbench.planning, graspbench.planning.config; "
        "assert 'ompl' not in sys.modules, 'ompl imported'; "
        "from graspbench.planning import TaskPlanner; assert 'ompl' in sys.modules"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr[-2000:]


def test_every_reason_a_plan_fails_with_is_in_the_vocabulary() -> None:
    for ompl_reason, reason in pipeline._OMPL_REASONS.items():
        assert FAILURE[reason].per_segment, ompl_reason
    assert all(not FAILURE[r].per_segment for r in pipeline._STAGES)
    with pytest.raises(ConfigError, match="segments are"):
        Segment("wiggle", np.zeros((2, 7)), held=False, planned=False, time_s=0.0)


# ---------------------------------------------------------------------------- pouring
def test_pour_pringles_into_the_red_bowl_succeeds_for_some_grasp() -> None:
    b = bench(SETTINGS, POUR_KEY)
    arm = b.arm
    drawn = draw_instance(SETTINGS, POUR_KEY, b)
    assert drawn is not None
    inst, rank, _ = drawn
    assert inst.T_world_receiver is not None
    cand = np.nonzero((rank.m_a_start > 0) & (rank.goal_index >= 0))[0]
    order = cand[np.argsort(-(rank.m_a_start[cand] + rank.m_a_goal[cand]), kind="stable")]
    for g in order[:6]:
        T_g = inst.goal_options[rank.goal_index[g]]
        b.world.set_receiver_pose(inst.T_world_receiver)
        out = _plan(b, "pour", inst.T_world_start, T_g, int(g), rank.start.solutions(g))
        if out.success:
            break
    else:
        pytest.fail(f"no pour plan among grasps {order[:6].tolist()}: {out.failure_reason}")
    assert [s.name for s in out.segments] == ["reach", "approach", "lift", "transport", "return"]
    _continuous(out, b.planner.q_home, SETTINGS.planner.validate_step_rad)
    _recheck(arm, b, out, int(g), inst.T_world_start, T_g, pour=True)
    # The transport ends with the object at the pouring pose, its opening over the bowl.
    q_pour = out.segments[3].path[-1]
    T_obj = arm.fk(q_pour) @ spatial.inv_T(b.T_object_hand[g])
    np.testing.assert_allclose(T_obj, T_g, atol=1e-6)
    opening = T_obj[:3, 3] + b.world.object_model.height * T_obj[:3, 2]
    rec = b.world.receiver_model
    assert rec is not None
    assert np.linalg.norm(opening[:2] - inst.T_world_receiver[:2, 3]) < rec.radius
    assert out.hand_disp_m == pytest.approx(hand_path_length(arm, out.path), abs=1e-12)
