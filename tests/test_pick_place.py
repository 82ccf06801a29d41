"""Tests of the pick-and-place goal guesses (Algorithm 1) and the task's configuration."""

from __future__ import annotations

import numpy as np
import pytest

from graspbench import spatial
from graspbench.errors import ConfigError, UnknownNameError
from graspbench.experiment.key import TrialKey
from graspbench.experiment.trial import StudySettings, bench, draw_instance, run_trial
from graspbench.metric_arm import arm_metric, first_feasible_pose
from graspbench.planning.pipeline import TaskPlanner
from graspbench.robot.ik_srs import psi_grid
from graspbench.tasks.pick_place import (
    FIXTURE_OF_VARIANT,
    GOAL_CLEARANCE,
    PickPlaceConfig,
    fixture_radius,
    goal_pose_options,
    referential_yaw,
    sample_pick_place,
    yaw_offsets,
)
from graspbench.tasks.pour import PourConfig
from graspbench.tasks.sampling import SamplingRegion
from graspbench.vocabulary import VARIANTS
from graspbench.world.scene import FIXTURES, SceneConfig

KEY = TrialKey("pick_place", "on_table", "pringles", None, 3, 0)  # goal guesses at several yaws


# ---------------------------------------------------------------------------- γ (referential yaw)
def test_gamma_quarter_turn_sign_and_size() -> None:
    sh = np.zeros(3)
    # Goal counter-clockwise of the start seen from above: +90°; clockwise: -90°.
    assert referential_yaw(sh, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]) == pytest.approx(np.pi / 2, abs=1e-12)
    assert referential_yaw(sh, [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]) == pytest.approx(-np.pi / 2, abs=1e-12)
    # Swapping start and goal flips the sign.
    a = referential_yaw(sh, [0.5, -0.4, 0.0], [0.6, 0.1, 0.0])
    b = referential_yaw(sh, [0.6, 0.1, 0.0], [0.5, -0.4, 0.0])
    assert a > 0
    assert a == pytest.approx(-b, abs=1e-12)


def test_gamma_is_measured_from_the_shoulder() -> None:
    sh = np.array([0.1, -0.30, 1.26])
    # Start straight in front of the shoulder (+x), goal at 45° to its left.
    p_s = sh + np.array([0.5, 0.0, -0.5])
    p_g = sh + np.array([0.3, 0.3, -0.5])
    assert referential_yaw(sh, p_s, p_g) == pytest.approx(np.pi / 4, abs=1e-12)
    # The same points seen from a different origin give a different angle.
    assert referential_yaw(np.zeros(3), p_s, p_g) != pytest.approx(np.pi / 4, abs=1e-3)


def test_gamma_matches_the_angle_of_random_cases() -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        sh = rng.normal(size=3)
        a_s, a_g = rng.uniform(-np.pi, np.pi, 2)
        r_s, r_g = rng.uniform(0.1, 1.0, 2)
        p_s = sh + np.array([r_s * np.cos(a_s), r_s * np.sin(a_s), rng.normal()])
        p_g = sh + np.array([r_g * np.cos(a_g), r_g * np.sin(a_g), rng.normal()])
        expected = (a_g - a_s + np.pi) % (2 * np.pi) - np.pi  # wrapped to [-π, π)
        got = referential_yaw(sh, p_s, p_g)
        assert abs(got) <= np.pi + 1e-12
        assert got == pytest.approx(expected, abs=1e-9)


def test_gamma_zero_when_start_and_goal_are_aligned_with_the_shoulder() -> None:
    sh = np.array([0.0, -0.10, 1.26])
    d = np.array([0.6, -0.3, 0.0]) / np.linalg.norm([0.6, -0.3])
    assert referential_yaw(sh, sh + 0.4 * d + [0, 0, -0.5], sh + 0.8 * d + [0, 0, -0.5]) == pytest.approx(
        0, abs=1e-12
    )
    # A vanishing projection (point right above the shoulder) gives 0 as documented.
    assert referential_yaw(sh, sh + np.array([0, 0, -0.5]), sh + 0.4 * d) == 0.0


def test_gamma_ignores_heights() -> None:
    sh = np.array([0.0, -0.10, 1.26])
    p_s, p_g = np.array([0.55, -0.40, 0.72]), np.array([0.55, -0.20, 0.72])
    g = referential_yaw(sh, p_s, p_g)
    assert g > 0
    for dz_s, dz_g in ((0.3, 0.0), (0.0, -0.5), (2.0, 7.0)):
        g_moved = referential_yaw(sh, p_s + np.array([0, 0, dz_s]), p_g + np.array([0, 0, dz_g]))
        assert g_moved == pytest.approx(g, abs=1e-12)
    assert referential_yaw(sh + np.array([0, 0, 3.0]), p_s, p_g) == pytest.approx(g, abs=1e-12)


# ---------------------------------------------------------------------------- yaw offsets and poses
@pytest.mark.parametrize("gamma", [0.7, -1.3, 0.0, np.pi])
@pytest.mark.parametrize("n", [1, 4, 8])
def test_yaw_offsets_run_from_zero_to_gamma(gamma: float, n: int) -> None:
    off = yaw_offsets(gamma, n)
    assert off.shape == (n + 1,)
    assert off[0] == 0.0
    assert off[-1] == pytest.approx(gamma, abs=1e-15)
    np.testing.assert_allclose(off, gamma * np.arange(n + 1) / n, atol=1e-15)
    # Ordered from the least rotation on.
    assert np.all(np.diff(np.abs(off)) >= 0)


@pytest.mark.parametrize("n", [0, -3, 2.5])
def test_yaw_offsets_reject_bad_steps(n: float) -> None:
    with pytest.raises(ConfigError, match="positive integer"):
        yaw_offsets(0.5, n)  # type: ignore[arg-type]


def test_yaw_offsets_reject_a_non_finite_gamma() -> None:
    with pytest.raises(ConfigError, match="finite"):
        yaw_offsets(float("nan"), 4)


def test_goal_pose_options_are_upright_at_the_goal_and_rotated_from_the_start() -> None:
    R_s = spatial.rot_z(0.4)
    T_s = spatial.make_T(R_s, [0.55, -0.40, 0.722])
    p_g = np.array([0.60, -0.10, 0.722])
    gamma, n = 0.9, 6
    opts = goal_pose_options(T_s, p_g, gamma, n)
    assert opts.shape == (n + 1, 4, 4)
    for i, T in enumerate(opts):
        np.testing.assert_allclose(T[:3, 3], p_g, atol=1e-15)
        np.testing.assert_allclose(T[:3, 2], [0, 0, 1], atol=1e-12)  # upright
        np.testing.assert_allclose(T[:3, :3], spatial.rot_z(gamma * i / n) @ R_s, atol=1e-12)
        np.testing.assert_allclose(T[3], [0, 0, 0, 1])
    np.testing.assert_allclose(opts[0][:3, :3], R_s, atol=1e-15)  # i = 0 keeps the start's yaw


def test_goal_pose_options_reject_bad_input() -> None:
    T_s = spatial.make_T(np.eye(3), [0.5, -0.4, 0.72])
    with pytest.raises(ConfigError):
        goal_pose_options(T_s, [0.5, 0.2], 0.3, 4)
    with pytest.raises(ConfigError):
        goal_pose_options(T_s, [0.5, np.nan, 0.7], 0.3, 4)
    with pytest.raises(ConfigError):
        goal_pose_options(T_s, [0.5, 0.2, 0.7], 0.3, 0)


# ---------------------------------------------------------------------------- configuration
def test_every_variant_has_a_fixture_of_the_world() -> None:
    assert set(FIXTURE_OF_VARIANT) == set(VARIANTS["pick_place"])
    assert set(FIXTURE_OF_VARIANT.values()) <= set(FIXTURES)
    sc = SceneConfig()
    assert fixture_radius("none", sc) == 0.0
    assert 0 < fixture_radius("box", sc) < fixture_radius("open_box", sc) + 0.05
    with pytest.raises(UnknownNameError, match="shelf"):
        fixture_radius("shelf", sc)


@pytest.mark.parametrize("kw", [{"goal_yaw_steps": 0}, {"goal_yaw_steps": -2}])
def test_config_rejects_bad_values(kw: dict) -> None:
    with pytest.raises(ConfigError):
        PickPlaceConfig(**kw)


@pytest.mark.parametrize(
    "kw",
    [
        {"x": (0.8, 0.3)},
        {"y": (0.1, 0.1)},
        {"x": (0.3, float("nan"))},
        {"min_separation": -0.1},
        {"edge_margin": -0.01},
        {"max_resample": 0},
    ],
)
def test_sampling_region_rejects_bad_values(kw: dict) -> None:
    with pytest.raises(ConfigError) as e:
        SamplingRegion(**kw)
    assert "\n" not in str(e.value)


def test_sampling_region_reads_and_writes_the_flat_task_keys() -> None:
    region = SamplingRegion(x=(0.4, 0.7), y=(-0.5, 0.0), min_separation=0.3, edge_margin=0.05, max_resample=7)
    flat = region.to_flat()
    assert set(flat) == {"region_x", "region_y", "min_separation", "edge_margin", "max_resample"}
    assert SamplingRegion.from_flat({**flat, "goal_yaw_steps": 8}, "task.pick_place") == region
    with pytest.raises(ConfigError, match=r"^task\.pour\.region_x must be") as e:
        SamplingRegion.from_flat({"region_x": [0.9, 0.3]}, "task.pour")
    assert "\n" not in str(e.value)
    # The two tasks' defaults differ only where the configs say so.
    pp, po = PickPlaceConfig().region, PourConfig().region
    assert (pp.x, pp.y, pp.max_resample) == (po.x, po.y, po.max_resample)
    assert (pp.min_separation, pp.edge_margin, po.min_separation, po.edge_margin) == (0.20, 0.08, 0.25, 0.10)


def test_drawn_points_lie_on_the_table_and_apart() -> None:
    sc = SceneConfig()
    region = SamplingRegion()
    rng = np.random.default_rng(5)
    for _ in range(200):
        a = region.draw_point(rng, sc, 0.04)
        assert sc.on_table(a, region.edge_margin + 0.04)
        assert region.x[0] <= a[0] <= region.x[1] and region.y[0] <= a[1] <= region.y[1]
        b = region.draw_apart(rng, sc, a, 0.1, 0.35)
        if b is not None:
            assert np.linalg.norm(b - a) >= 0.35 and sc.on_table(b, region.edge_margin + 0.1)
    # A first point draws x, then y, from the generator: nothing else.
    rng1, rng2 = np.random.default_rng(9), np.random.default_rng(9)
    p = SamplingRegion(x=(0.4, 0.5), y=(-0.3, -0.2)).draw_point(rng1, sc, 0.0)
    np.testing.assert_array_equal(p, [rng2.uniform(0.4, 0.5), rng2.uniform(-0.3, -0.2)])
    assert rng1.random() == rng2.random()


def test_no_second_point_far_enough_gives_up_the_draw() -> None:
    sc = SceneConfig()
    tiny = SamplingRegion(x=(0.5, 0.51), y=(-0.2, -0.19), min_separation=0.5)
    rng = np.random.default_rng(0)
    assert tiny.draw_apart(rng, sc, tiny.draw_point(rng, sc, 0.0), 0.0, 0.0) is None


@pytest.mark.parametrize("variant", VARIANTS["pick_place"])
def test_sample_pick_place_draws_an_instance_of_the_variant(variant: str) -> None:
    sc = SceneConfig()
    cfg = PickPlaceConfig()
    shoulder = np.array([0.0, -0.1, 1.26])
    radius = 0.04
    fixture = FIXTURE_OF_VARIANT[variant]
    for seed in range(20):
        inst = sample_pick_place(np.random.default_rng(seed), cfg, variant, sc, radius, shoulder)
        if inst is None:
            continue
        assert inst.task == "pick_place" and inst.T_world_receiver is None and inst.p_goal is not None
        p_s, p_g = inst.T_world_start[:3, 3], inst.p_goal
        assert p_s[2] == pytest.approx(sc.table_top_z + sc.clearance)
        assert sc.on_table(p_s[:2], cfg.region.edge_margin + radius)
        r_fix = fixture_radius(fixture, sc)
        sep = max(cfg.region.min_separation, r_fix + radius + GOAL_CLEARANCE)
        assert np.linalg.norm(p_g[:2] - p_s[:2]) >= sep
        assert sc.on_table(p_g[:2], cfg.region.edge_margin + max(radius, r_fix))
        assert (inst.T_world_fixture is None) == (fixture == "none")
        if inst.T_world_fixture is not None:
            np.testing.assert_allclose(inst.T_world_fixture[:2, 3], p_g[:2])
            assert p_g[2] > sc.table_top_z + sc.clearance  # on the box, or on the open box's floor
        gamma = referential_yaw(shoulder, p_s, p_g)
        np.testing.assert_array_equal(
            inst.goal_options, goal_pose_options(inst.T_world_start, p_g, gamma, cfg.goal_yaw_steps)
        )
    with pytest.raises(UnknownNameError, match="on_shelf"):
        sample_pick_place(np.random.default_rng(0), cfg, "on_shelf", sc, radius, shoulder)


@pytest.mark.parametrize("task", ["pick_place", "pour"])
def test_a_region_off_the_table_is_refused_by_the_settings(task: str) -> None:
    off = SamplingRegion(x=(2.0, 2.5), y=(1.5, 2.0))
    cfg = PickPlaceConfig(region=off) if task == "pick_place" else PourConfig(region=off)
    with pytest.raises(ConfigError, match=f"task.{task}.region_x .* off the table") as e:
        StudySettings(**{task: cfg})  # type: ignore[arg-type]
    assert "\n" not in str(e.value)


def test_a_region_too_close_to_the_edge_for_the_object_fails_before_planning(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def no_planning(*args: object, **kwargs: object) -> None:
        raise AssertionError("planning started for an instance off the table")

    monkeypatch.setattr(TaskPlanner, "plan_task", no_planning)
    sc = SceneConfig()
    x_edge = sc.table_center[0] + sc.table_size[0] / 2
    # The region overlaps the table within the edge margin by 1 mm, less than the object's radius.
    strip = PickPlaceConfig(region=SamplingRegion(x=(x_edge - 0.081, x_edge + 0.5)))
    with pytest.raises(ConfigError, match="region") as e:
        run_trial(StudySettings(pick_place=strip), KEY)
    assert "\n" not in str(e.value)


# ---------------------------------------------------------------------------- first feasible yaw
class _Drawn:
    """The instance of KEY with its ranking, as the tests below read them."""

    def __init__(self, settings: StudySettings) -> None:
        drawn = draw_instance(settings, KEY, bench(settings, KEY))
        assert drawn is not None
        inst, rank, _ = drawn
        self.T_world_start = inst.T_world_start
        self.p_goal = inst.p_goal
        self.goal_options = inst.goal_options
        self.start = rank.start
        self.goal_index = rank.goal_index
        self.m_a_goal = rank.m_a_goal


@pytest.fixture(scope="module")
def trial_bench():  # type: ignore[no-untyped-def]
    settings = StudySettings()
    b = bench(settings, KEY)
    return settings, b.arm, b, _Drawn(settings)


def test_first_feasible_yaw_skips_infeasible_options(trial_bench) -> None:  # type: ignore[no-untyped-def]
    settings, arm, b, inst = trial_bench
    psi = psi_grid(np.deg2rad(settings.metric.psi_step_deg))
    gi = np.nonzero(inst.start.m_a > 0)[0]
    T_ok = inst.T_world_start  # every grasp of G is feasible there
    R = T_ok[:3, :3]
    # Out of reach (far behind the robot, high above it), then colliding: the object sunk 20 cm
    # into the table, reachable but with the hand in the table top; then the start pose twice.
    far = spatial.make_T(R, [-2.5, 2.0, 0.8])
    high = spatial.make_T(R, [0.5, -0.3, 3.0])
    sunk = T_ok.copy()
    sunk[2, 3] -= 0.20
    b.world.detach()
    reach_sunk = arm.ik_batch(sunk @ b.T_object_hand[gi], psi).ok.any(axis=-1)
    assert reach_sunk.any()  # the sunk option is infeasible by collision, not kinematics
    b.world.set_object_pose(sunk)
    assert not arm_metric(arm, b.checker, sunk, b.T_object_hand[gi], b.preshapes[gi], psi).m_a.any()
    opts = np.stack([far, high, sunk, T_ok, T_ok])
    idx, m_a = first_feasible_pose(arm, b.checker, opts, b.T_object_hand[gi], b.preshapes[gi], psi)
    np.testing.assert_array_equal(idx, np.full(gi.size, 3))
    np.testing.assert_array_equal(m_a, inst.start.m_a[gi])
    # Nothing feasible at all: -1 and m_a 0.
    idx, m_a = first_feasible_pose(arm, b.checker, opts[:3], b.T_object_hand[gi], b.preshapes[gi], psi)
    assert np.all(idx == -1) and np.all(m_a == 0)
    b.world.set_object_pose(inst.T_world_start)


def test_goal_index_is_the_first_option_with_a_solution(trial_bench) -> None:  # type: ignore[no-untyped-def]
    settings, arm, b, inst = trial_bench
    psi = psi_grid(np.deg2rad(settings.metric.psi_step_deg))
    psi_e = psi_grid(np.deg2rad(settings.metric.exist_psi_step_deg))
    b.world.detach()
    gi = np.nonzero(inst.start.m_a > 0)[0]
    K = inst.goal_options.shape[0]
    exist = np.zeros((K, gi.size), dtype=int)
    count = np.zeros((K, gi.size), dtype=int)
    for k in range(K):  # every option on its own, for every grasp
        b.world.set_object_pose(inst.goal_options[k])
        exist[k] = arm_metric(
            arm, b.checker, inst.goal_options[k], b.T_object_hand[gi], b.preshapes[gi], psi_e
        ).m_a
        count[k] = arm_metric(
            arm, b.checker, inst.goal_options[k], b.T_object_hand[gi], b.preshapes[gi], psi
        ).m_a
    first = np.where((exist > 0).any(axis=0), np.argmax(exist > 0, axis=0), -1)
    np.testing.assert_array_equal(inst.goal_index[gi], first)
    expect_m_a = np.where(first >= 0, count[np.maximum(first, 0), np.arange(gi.size)], 0)
    np.testing.assert_array_equal(inst.m_a_goal[gi], expect_m_a)
    # Grasps outside G get no goal guess.
    out = np.nonzero(inst.start.m_a == 0)[0]
    assert np.all(inst.goal_index[out] == -1) and np.all(inst.m_a_goal[out] == 0)
    # The options are Algorithm 1's: upright at the goal, yaw offsets γ·i/N from the start's yaw.
    assert inst.p_goal is not None
    gamma = referential_yaw(b.world.shoulder_point, inst.T_world_start[:3, 3], inst.p_goal)
    full = goal_pose_options(inst.T_world_start, inst.p_goal, gamma, settings.pick_place.goal_yaw_steps)
    kept = [any(np.allclose(T, F) for F in full) for T in inst.goal_options]
    assert all(kept)
    # This instance keeps guesses at several yaws, not only the first.
    assert len(set(first[first >= 0].tolist())) >= 3
    b.world.set_object_pose(inst.T_world_start)
