"""Tests of the pouring goal guesses (Algorithm 3) and the pouring task's configuration."""

from __future__ import annotations

import numpy as np
import pytest

from graspbench import spatial
from graspbench.errors import ConfigError, UnknownNameError
from graspbench.spatial import rot_z
from graspbench.tasks.conditions import role_object
from graspbench.tasks.pour import (
    RECEIVER_CLEARANCE,
    PourConfig,
    PourGeometry,
    _posed_deficit,
    clearance_deficit,
    emptying_path,
    hand_goal_frames,
    hand_goal_object_poses,
    pour_poses,
    pour_radius,
    sample_pour,
    tilt_below_horizontal,
    tilt_path,
)
from graspbench.tasks.sampling import SamplingRegion
from graspbench.world.catalog import load_object, objects_with_role
from graspbench.world.scene import SceneConfig

PAPER_POURED = ("pringles", "white_cup", "soft_scrub")
PAPER_RECEIVERS = ("red_cup", "red_plate", "red_bowl")

UP = np.array([0.0, 0.0, 1.0])
TILTS = np.deg2rad([0.0, 10.0, 15.0, 30.0])
CYLINDERS = PourGeometry.cylinders(0.08, 0.07, 0.037, 0.25)  # a can poured into a wide cup


def _poses(n: int = 12, tilts: np.ndarray = TILTS, c=(0.6, -0.2, 0.722), g=CYLINDERS, delta=0.03):  # type: ignore[no-untyped-def]
    T, th, ti = pour_poses(c, g, n, tilts, delta)
    return np.asarray(c, dtype=float), T, th, ti


def _rim_world(g: PourGeometry, T: np.ndarray) -> np.ndarray:
    """(n, K, 3) world points of the opening's rim at poses T (n, 4, 4)."""
    return np.einsum("nij,kj->nki", T[:, :3, :3], g.rim) + T[:, None, :3, 3]


def _lip(g: PourGeometry, T: np.ndarray) -> np.ndarray:
    """(n, 3) lowest point of the opening's rim at poses T."""
    rim = _rim_world(g, T)
    return rim[np.arange(len(T)), np.argmin(rim[..., 2], axis=1)]


def test_pour_radius_is_half_the_receiver_plus_the_poured_radius() -> None:
    assert pour_radius(0.10, 0.03) == pytest.approx(0.08)
    assert pour_radius(0.0, 0.04) == pytest.approx(0.04)


def test_angles_and_tilts_are_the_grid_ordered_by_angle_then_tilt() -> None:
    n = 12
    _, T, th, ti = _poses(n)
    assert T.shape == (n * TILTS.size, 4, 4)
    np.testing.assert_allclose(th, np.repeat(2 * np.pi * np.arange(n) / n, TILTS.size))
    np.testing.assert_allclose(ti, np.tile(TILTS, n))


def test_frames_are_rigid_and_right_handed() -> None:
    _, T, _, _ = _poses()
    R = T[:, :3, :3]
    np.testing.assert_allclose(R.transpose(0, 2, 1) @ R, np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    np.testing.assert_allclose(T[:, 3], np.broadcast_to([0, 0, 0, 1], (T.shape[0], 4)))


def test_main_axis_points_at_the_receiver_tilted_down_by_the_tilt() -> None:
    c, T, th, ti = _poses()
    z = T[:, :3, 2]
    # Tilt: the main axis is α below the horizontal.
    np.testing.assert_allclose(z @ UP, -np.sin(ti), atol=1e-12)
    # Horizontally the main axis points from the opening towards the receiver's axis, along the
    # ray of θ.
    radial = np.stack([np.cos(th), np.sin(th)], axis=1)
    z_h = z[:, :2] / np.linalg.norm(z[:, :2], axis=1, keepdims=True)
    np.testing.assert_allclose(-z_h, radial, atol=1e-12)
    opening = T[:, :3, 3] + 0.25 * z
    along = np.einsum("ij,ij->i", (opening - c)[:, :2], radial)
    rel = (opening - c)[:, :2]
    across = radial[:, 0] * rel[:, 1] - radial[:, 1] * rel[:, 0]
    assert np.all(along > 0)
    np.testing.assert_allclose(across, 0.0, atol=1e-12)


def test_poses_are_tangent_to_the_receiver_perimeter() -> None:
    _, T, th, _ = _poses()
    tangent = np.stack([-np.sin(th), np.cos(th), np.zeros_like(th)], axis=1)
    # The frame's y axis is the perimeter's tangent at θ, x the upward normal of the main axis.
    np.testing.assert_allclose(T[:, :3, 1], tangent, atol=1e-12)
    x = T[:, :3, 0]
    assert np.all(x @ UP > 0)
    np.testing.assert_allclose(np.einsum("ij,ij->i", x, tangent), 0.0, atol=1e-12)


def test_a_wide_receiver_keeps_the_papers_placement() -> None:
    """Where the paper's pose already pours (a wide receiver), it is kept: the opening's centre at
    r_m − P.radius·cos α from the receiver's axis, its lowest point δ over the rim."""
    g = PourGeometry.cylinders(0.12, 0.07, 0.03, 0.2)
    c, T, _, ti = _poses(g=g)
    opening = T[:, :3, 3] + g.poured_height * T[:, :3, 2]
    d = np.linalg.norm((opening - c)[:, :2], axis=1)
    np.testing.assert_allclose(d, pour_radius(0.12, 0.03) - 0.03 * np.cos(ti), atol=1e-12)
    np.testing.assert_allclose(_lip(g, T)[:, 2] - c[2], 0.07 + 0.03, atol=1e-12)


PAIRS = [(p, r) for p in (*PAPER_POURED, "mustard") for r in PAPER_RECEIVERS]


@pytest.mark.parametrize("poured, receiver", PAIRS)
def test_every_candidate_pours_into_the_receiver(poured: str, receiver: str) -> None:
    """The lip is inside the inner rim less the margin and δ over the rim; the whole rim of the
    opening is inside too when it fits; the tilt is past the least pouring tilt; nothing of the
    poured object dips into the receiver or the table."""
    cfg = PourConfig()
    g = PourGeometry.of(load_object(poured), load_object(receiver))
    c = np.array([0.55, -0.35, 0.722])
    T, _, ti = pour_poses(c, g, cfg.n_guesses, cfg.tilts, cfg.delta, cfg.rolls, cfg.rim_margin, cfg.clearance)
    assert T.shape[0] == cfg.n_guesses * len(cfg.tilts_deg) * len(cfg.rolls_deg)
    rho = g.receiver_inner_radius - cfg.rim_margin
    lip = _lip(g, T)
    assert np.all(np.linalg.norm((lip - c)[:, :2], axis=1) <= rho + 1e-9)
    assert np.all(lip[:, 2] - c[2] >= g.receiver_height + cfg.delta - 1e-9)
    rim_r = np.linalg.norm((_rim_world(g, T) - c)[..., :2], axis=2).max(axis=1)
    if g.rim[:, 0].max() <= rho:  # the opening fits inside the circle
        assert np.all(rim_r <= rho + 1e-9)
    # The axis at least min_pour_tilt_deg below the horizontal: 110° or more from vertical.
    tilt = np.rad2deg(np.arcsin(-T[:, 2, 2]))
    assert np.all(tilt >= cfg.min_pour_tilt_deg - 1e-9) and np.all(tilt <= 30 + 1e-9)
    np.testing.assert_allclose(tilt, np.rad2deg(ti), atol=1e-9)
    W = g.outline @ T[:, :3, :3].transpose(0, 2, 1) + T[:, None, :3, 3]
    assert np.all(clearance_deficit(W, c, g, cfg.clearance) <= 1e-12)


def test_the_old_guesses_spilled_where_the_new_ones_pour() -> None:
    """The paper's placement puts the lip of a pringles can outside a cup's inner rim at −30°
    (and at 0° the axis is level: nothing runs out); the moved guess pours."""
    g = PourGeometry.of(load_object("pringles"), load_object("red_cup"))
    c = np.zeros(3)
    a = np.deg2rad(30.0)
    r_o = g.rim[:, 0].max()
    r_m = pour_radius(g.receiver_radius, g.poured_radius)
    paper_lip = r_m - g.poured_radius * np.cos(a) + r_o * np.sin(a)
    assert paper_lip > g.receiver_inner_radius
    T, _, _ = pour_poses(c, g, 4, [a])
    assert np.all(np.linalg.norm(_lip(g, T)[:, :2], axis=1) < g.receiver_inner_radius - 0.01 + 1e-9)


@pytest.mark.parametrize("poured, receiver", [("pringles", "red_plate"), ("soft_scrub", "red_cup"),
                                              ("white_cup", "red_bowl")])  # fmt: skip
def test_the_tilt_turns_about_the_lip_from_upright_and_keeps_clear(poured: str, receiver: str) -> None:
    """The tilt path starts upright (or leaning by start_tilt_deg) and ends at the pouring pose; the
    lip stays over its place at the pouring pose and is the lowest point of the opening past the
    vertical; every pose keeps the clearances; no step turns or moves too far."""
    cfg = PourConfig()
    g = PourGeometry.of(load_object(poured), load_object(receiver))
    c = np.array([0.6, -0.3, 0.722])
    T, _, _ = pour_poses(c, g, 8, cfg.tilts, cfg.delta, cfg.rolls, cfg.rim_margin, cfg.clearance)
    for T_pour in T[::5]:
        for start in (0.0, 25.0):
            path = tilt_path(T_pour, g, c, cfg.clearance, 0.005, 1.0, start)
            np.testing.assert_array_equal(path[-1], T_pour)
            assert np.rad2deg(np.arccos(min(path[0, 2, 2], 1.0))) == pytest.approx(start, abs=1e-5)
            lip = _lip(g, T_pour[None])[0]
            k = int(np.argmin(np.linalg.norm(g.rim @ T_pour[:3, :3].T + T_pour[:3, 3] - lip, axis=1)))
            lips = path[:, :3, :3] @ g.rim[k] + path[:, :3, 3]
            np.testing.assert_allclose(lips[:, :2], np.broadcast_to(lip[:2], (len(path), 2)), atol=1e-12)
            assert np.all(np.diff(lips[:, 2]) <= 1e-12)  # straight down
            tilted = path[:, 2, 2] < 1 - 1e-9
            np.testing.assert_allclose(_lip(g, path[tilted])[:, 2], lips[tilted, 2], atol=1e-9)
            W = g.outline @ path[:, :3, :3].transpose(0, 2, 1) + path[:, None, :3, 3]
            assert np.all(clearance_deficit(W, c, g, cfg.clearance) <= 1e-12)
            cos_turn = (np.einsum("nij,nij->n", path[:-1, :3, :3], path[1:, :3, :3]) - 1) / 2
            turn = np.arccos(np.clip(cos_turn, -1, 1))
            assert np.all(np.rad2deg(turn) <= 1.0 + 1e-6)
            assert np.all(np.abs(np.diff(lips[:, 2])) <= 0.005 + 1e-9)


def _deficit_point_by_point(W: np.ndarray, c: np.ndarray, g: PourGeometry, clearance: float) -> np.ndarray:
    """Every point's rise, then the largest: the definition, evaluated literally."""
    r = np.linalg.norm(W[..., :2] - c[:2], axis=-1)
    margin = clearance + g.outline_gap
    floor = np.where(r < g.receiver_radius + margin, g.receiver_height, 0.0)
    return np.maximum((c[2] + floor + margin - W[..., 2]).max(axis=-1), 0.0)


def test_the_clearance_deficit_is_the_largest_rise_of_any_point_to_the_last_bit() -> None:
    """Over points in, around and above a receiver (some poses with none over it, some with all),
    the deficit equals the literal point-by-point evaluation exactly."""
    g = PourGeometry.of(load_object("pringles"), load_object("red_bowl"))
    rng = np.random.default_rng(7)
    for _ in range(200):
        c = np.array([0.6, -0.3, 0.72]) + rng.normal(0.0, 0.05, 3)
        W = c + rng.normal(0.0, 0.1, (12, 300, 3)) * rng.uniform(0.1, 1.0, (12, 1, 1))
        W[0, :, 0] += 1.0  # no point over the receiver
        W[1, :, :2] = c[:2] + 0.001 * rng.normal(size=(300, 2))  # every point over it
        clearance = float(rng.uniform(0.0, 0.03))
        literal = _deficit_point_by_point(W, c, g, clearance)
        np.testing.assert_array_equal(clearance_deficit(W, c, g, clearance), literal)


def test_poses_clear_by_their_hull_rise_by_exactly_what_every_point_gives() -> None:
    """The posed outline's deficit (poses whose lowest hull vertex clears the rim are not evaluated
    point by point) equals the point-by-point deficit of every pose to the last bit, for poses
    high above, just above, at and under the receiver's rim."""
    g = PourGeometry.of(load_object("pringles"), load_object("red_bowl"))
    c = np.array([0.6, -0.3, 0.72])
    rng = np.random.default_rng(11)
    n = 400
    R = np.stack([spatial.rpy_to_R(*a) for a in rng.uniform(-np.pi, np.pi, (n, 3))])
    t = c + np.column_stack([rng.normal(0.0, 0.08, (n, 2)), rng.uniform(-0.05, 0.35, n)])
    floor = c[2] + g.receiver_height + 0.01 + g.outline_gap
    lowest = (g.outline @ R[:, 2, :].T).min(axis=0) + t[:, 2]
    t[:20, 2] += floor - lowest[:20] + 1e-12  # the lowest point a hair above the floor
    t[20:40, 2] += floor - lowest[20:40]  # on it
    W = g.outline @ R.transpose(0, 2, 1) + t[:, None]
    expected = clearance_deficit(W, c, g, 0.01)
    got = _posed_deficit(g.outline, R, t, c, g, 0.01)
    np.testing.assert_array_equal(got, expected)
    assert 50 < np.count_nonzero(expected == 0.0) < n - 50  # both kinds well represented


def test_an_upright_pouring_pose_needs_no_tilt() -> None:
    T = np.eye(4)
    np.testing.assert_array_equal(tilt_path(T, CYLINDERS, np.zeros(3)), T[None])


def test_one_guess_and_a_single_tilt() -> None:
    _, T, th, ti = _poses(n=1, tilts=np.array([np.deg2rad(20.0)]))
    assert T.shape == (1, 4, 4) and th.tolist() == [0.0]
    np.testing.assert_allclose(ti, [np.deg2rad(20.0)])


@pytest.mark.parametrize("tilts", [[-0.1], [np.deg2rad(31.0)], [0.0, 0.6], [], [np.nan]])
def test_tilts_outside_0_to_30_degrees_are_refused(tilts: list[float]) -> None:
    with pytest.raises(ConfigError, match="tilt"):
        _poses(tilts=np.asarray(tilts, dtype=float))


@pytest.mark.parametrize("n", [0, -1, 2.5])
def test_bad_number_of_guesses_is_refused(n: float) -> None:
    with pytest.raises(ConfigError, match="positive integer"):
        _poses(n=n)  # type: ignore[arg-type]


@pytest.mark.parametrize("bad", [(0.0, 0.07, 0.03, 0.2), (0.08, -1.0, 0.03, 0.2), (0.08, 0.07, 0.03, np.inf)])
def test_bad_sizes_are_refused(bad: tuple[float, float, float, float]) -> None:
    with pytest.raises(ConfigError):
        PourGeometry.cylinders(*bad)


def test_bad_margins_are_refused() -> None:
    with pytest.raises(ConfigError, match="delta"):
        _poses(delta=-0.01)
    with pytest.raises(ConfigError, match="leaves no room"):
        pour_poses(np.zeros(3), CYLINDERS, 4, rim_margin=0.08)
    with pytest.raises(ConfigError, match="rolls"):
        pour_poses(np.zeros(3), CYLINDERS, 4, rolls=[])


def test_config_defaults_and_tilts_in_radians() -> None:
    cfg = PourConfig()
    assert min(cfg.tilts_deg) >= cfg.min_pour_tilt_deg > 0  # every default pose pours
    assert PourConfig(tilts_deg=(0.0, 15.0, 30.0), min_pour_tilt_deg=0.0).tilts_deg[0] == 0.0  # the paper's
    np.testing.assert_allclose(cfg.tilts, np.deg2rad(cfg.tilts_deg))
    np.testing.assert_allclose(cfg.rolls, np.deg2rad(cfg.rolls_deg))


def test_poured_objects_and_receivers_come_from_the_object_roles() -> None:
    poured, receivers = objects_with_role("poured"), objects_with_role("receiver")
    assert set(PAPER_POURED) <= set(poured) and set(PAPER_RECEIVERS) == set(receivers)
    assert set(poured).isdisjoint(receivers)
    for name in poured:
        assert "poured" in role_object(name, "poured").roles


def test_an_object_without_the_receiver_role_names_the_valid_receivers() -> None:
    with pytest.raises(UnknownNameError) as e:
        role_object("pringles", "receiver")
    msg = str(e.value)
    assert "'pringles'" in msg and all(r in msg for r in PAPER_RECEIVERS) and "\n" not in msg


def test_sample_pour_places_the_receiver_apart_and_orders_the_guesses_by_reach() -> None:
    sc = SceneConfig()
    cfg = PourConfig()
    poured, receiver = load_object("pringles"), load_object("red_bowl")
    shoulder = np.array([0.0, -0.1, 1.26])
    n_inst = 0
    for seed in range(20):
        inst = sample_pour(np.random.default_rng(seed), cfg, sc, poured, receiver, shoulder)
        if inst is None:
            continue
        n_inst += 1
        assert inst.task == "pour" and inst.p_goal is None and inst.T_world_fixture is None
        assert inst.T_world_receiver is not None
        p_s, p_r = inst.T_world_start[:3, 3], inst.T_world_receiver[:3, 3]
        assert p_s[2] == pytest.approx(sc.table_top_z + sc.clearance) == p_r[2]
        sep = max(cfg.region.min_separation, receiver.radius + poured.radius + RECEIVER_CLEARANCE)
        assert np.linalg.norm(p_r[:2] - p_s[:2]) >= sep
        assert sc.on_table(p_r[:2], cfg.region.edge_margin + receiver.radius)
        expected, _, _ = pour_poses(
            p_r, PourGeometry.of(poured, receiver), cfg.n_guesses, cfg.tilts, cfg.delta, cfg.rolls,
            cfg.rim_margin, cfg.clearance,
        )  # fmt: skip
        assert inst.goal_options.shape == expected.shape
        d = np.linalg.norm(inst.goal_options[:, :3, 3] - shoulder, axis=1)
        assert np.all(np.diff(d) >= 0)  # nearest to the shoulder first
        assert sorted(map(tuple, np.round(inst.goal_options.reshape(len(d), -1), 12))) == sorted(
            map(tuple, np.round(expected.reshape(len(d), -1), 12))
        )
    assert n_inst > 10


@pytest.mark.parametrize(
    "kw",
    [
        {"n_guesses": 0},
        {"n_guesses": 3.5},
        {"tilts_deg": (20.0, 45.0)},
        {"tilts_deg": (-5.0,)},
        {"tilts_deg": ()},
        {"tilts_deg": (10.0, 30.0)},  # below the least pouring tilt
        {"min_pour_tilt_deg": 35.0},
        {"min_pour_tilt_deg": -1.0},
        {"delta": -0.01},
        {"rim_margin": -0.01},
        {"clearance": np.nan},
        {"region": (0.35, 0.80)},
        {"goal_model": "gripper"},
    ],
)
def test_config_rejects_bad_values(kw: dict) -> None:
    with pytest.raises(ConfigError):
        PourConfig(**kw)
    with pytest.raises(ConfigError):
        PourConfig(region=SamplingRegion(max_resample=0))


def test_rolls_turn_the_object_about_its_own_axis_only() -> None:
    """Each roll keeps the main axis, the frame origin and the opening; the frame turns about z."""
    rolls = np.deg2rad([0.0, 90.0, 180.0, 270.0])
    base, th0, ti0 = pour_poses([0.5, -0.2, 0.72], CYLINDERS, 8)
    T, th, ti = pour_poses([0.5, -0.2, 0.72], CYLINDERS, 8, rolls=rolls)
    assert T.shape == (base.shape[0] * 4, 4, 4)
    np.testing.assert_array_equal(th, np.repeat(th0, 4))
    np.testing.assert_array_equal(ti, np.repeat(ti0, 4))
    for i, T0 in enumerate(base):
        for k, a in enumerate(rolls):
            Tk = T[4 * i + k]
            np.testing.assert_allclose(Tk[:3, 3], T0[:3, 3], atol=1e-12)
            np.testing.assert_allclose(Tk[:3, 2], T0[:3, 2], atol=1e-12)
            np.testing.assert_allclose(T0[:3, :3].T @ Tk[:3, :3], rot_z(a), atol=1e-12)


def test_bad_rolls_are_refused() -> None:
    with pytest.raises(ConfigError, match="rolls_deg"):
        PourConfig(rolls_deg=())


# ---------------------------------------------------------------------------- goal_model=hand
def test_hand_frames_are_algorithm_3_as_printed() -> None:
    c = np.array([0.6, -0.2, 0.722])
    T = hand_goal_frames(c, CYLINDERS, 8, delta=0.03)
    theta = 2 * np.pi * np.arange(8) / 8
    r_m = pour_radius(CYLINDERS.receiver_radius, CYLINDERS.poured_radius)
    for Ti, t in zip(T, theta, strict=True):
        x = np.array([-np.cos(t), -np.sin(t), 0.0])
        z = np.array([np.sin(t), -np.cos(t), 0.0])
        np.testing.assert_allclose(Ti[:3, 0], x, atol=1e-12)
        np.testing.assert_allclose(Ti[:3, 2], z, atol=1e-12)
        np.testing.assert_allclose(Ti[:3, 1], np.cross(z, x), atol=1e-12)
        p = c + np.array([r_m * np.cos(t), r_m * np.sin(t), 0.1])  # R.height 0.07 + δ
        np.testing.assert_allclose(Ti[:3, 3], p, atol=1e-12)
        assert np.linalg.det(Ti[:3, :3]) == pytest.approx(1.0)


def _side_and_top_grasps() -> np.ndarray:
    """Hand poses in a cylinder's frame: two side grasps (hand y along ∓ the main axis) and a top grasp."""
    side = np.eye(4)
    side[:3, :3] = np.column_stack([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])  # approach −x
    side[:3, 3] = [0.03, 0.0, 0.12]
    flipped = side.copy()
    flipped[:3, :3] = side[:3, :3] @ np.diag([-1.0, -1.0, 1.0])  # the same approach, turned 180°
    top = np.eye(4)
    top[:3, :3] = np.diag([1.0, -1.0, -1.0])  # approach down the main axis
    top[:3, 3] = [0.0, 0.0, 0.27]
    return np.stack([side, flipped, top])


def test_the_tilt_turns_the_hand_about_its_approach_and_points_the_object_into_the_receiver() -> None:
    c = np.array([0.6, -0.2, 0.722])
    frames = hand_goal_frames(c, CYLINDERS, 8)
    tilts = np.deg2rad([20.0, 30.0])
    T_oh = _side_and_top_grasps()
    T_wo, ok = hand_goal_object_poses(frames, T_oh, CYLINDERS, c, tilts, clearance=0.01)
    assert T_wo.shape == (3, 16, 4, 4) and ok.shape == (3, 16)
    assert ok[:2].all() and not ok[2].any()  # a top grasp's axis is the approach axis: it cannot tilt
    alpha = np.tile(tilts, 8)
    for g in range(2):
        T_wh = T_wo[g] @ T_oh[g]
        frame = np.repeat(frames, 2, axis=0)
        # The hand keeps Algorithm 3's approach axis and horizontal position; it only rises.
        np.testing.assert_allclose(T_wh[:, :3, 2], frame[:, :3, 2], atol=1e-9)
        np.testing.assert_allclose(T_wh[:, :2, 3], frame[:, :2, 3], atol=1e-9)
        assert np.all(T_wh[:, 2, 3] >= frame[:, 2, 3] - 1e-12)
        axis = T_wo[g, :, :3, 2]
        np.testing.assert_allclose(axis[:, 2], -np.sin(alpha), atol=1e-9)  # α below the horizontal
        inward = c[:2] - frame[:, :2, 3]
        assert np.all(np.einsum("ij,ij->i", axis[:, :2], inward) > 0)  # the opening towards R's axis
        rise = clearance_deficit(
            CYLINDERS.outline @ np.swapaxes(T_wo[g, :, :3, :3], 1, 2) + T_wo[g, :, None, :3, 3],
            c,
            CYLINDERS,
            0.01,
        )
        np.testing.assert_allclose(rise, 0.0, atol=1e-9)  # lifted clear of the receiver and the table


def test_the_hand_frames_leave_the_object_where_the_grasp_puts_it() -> None:
    """Two grasps at the same hand frame put the object in different places (the goal follows the grasp)."""
    c = np.array([0.6, -0.2, 0.722])
    frames = hand_goal_frames(c, CYLINDERS, 4)
    T_oh = _side_and_top_grasps()[:2].copy()
    T_oh[1, :3, 3] = [0.03, 0.0, 0.05]  # the same side grasp, lower on the can
    T_wo, ok = hand_goal_object_poses(frames, T_oh, CYLINDERS, c, np.deg2rad([25.0]))
    assert ok.all()
    shift = np.linalg.norm(T_wo[0, :, :3, 3] - T_wo[1, :, :3, 3], axis=1)
    assert np.all(shift > 0.05)


def test_hand_goals_refuse_bad_arguments() -> None:
    with pytest.raises(ConfigError, match="positive integer"):
        hand_goal_frames([0.6, -0.2, 0.72], CYLINDERS, 0)
    with pytest.raises(ConfigError, match="delta"):
        hand_goal_frames([0.6, -0.2, 0.72], CYLINDERS, 8, delta=-0.1)
    frames = hand_goal_frames([0.6, -0.2, 0.72], CYLINDERS, 4)
    with pytest.raises(ConfigError, match="tilts"):
        hand_goal_object_poses(frames, _side_and_top_grasps(), CYLINDERS, [0.6, -0.2, 0.72], [0.7])


def test_a_hand_goal_instance_holds_hand_frames() -> None:
    scene = SceneConfig()
    poured, receiver = load_object("pringles"), load_object("red_cup")
    cfg = PourConfig(goal_model="hand")
    inst = sample_pour(np.random.default_rng(3), cfg, scene, poured, receiver, [0.0, 0.0, 1.0])
    assert inst is not None and inst.goal_frame == "hand"
    assert inst.goal_options.shape == (cfg.n_guesses, 4, 4)
    assert inst.T_world_receiver is not None
    geometry = PourGeometry.of(poured, receiver)
    frames = hand_goal_frames(inst.T_world_receiver[:3, 3], geometry, cfg.n_guesses, cfg.delta)
    # The same frames, nearest the shoulder first.
    order = np.argsort(np.linalg.norm(frames[:, :3, 3] - [0.0, 0.0, 1.0], axis=1), kind="stable")
    np.testing.assert_allclose(inst.goal_options, frames[order])


# ------------------------------------------------------------------ the turn that empties the container
def _lip_along(g: PourGeometry, T: np.ndarray) -> np.ndarray:
    """World positions (n, 3) of the rim point lowest at the first pose, along poses (n, 4, 4)."""
    k = int(np.argmin(g.rim @ T[0, 2, :3]))
    return T[:, :3, :3] @ g.rim[k] + T[:, :3, 3]


@pytest.mark.parametrize("poured", PAPER_POURED)
def test_the_emptying_turn_goes_on_about_the_lip_to_the_largest_tilt(poured: str) -> None:
    """From each pouring pose the object turns on about its lip, which stays where it was and the
    lowest point of the opening, one step at a time, to 90 degrees below the horizontal (the
    paper's receivers are wide enough for each poured object's opening), the object clear of the
    receiver's rim and the table."""
    receiver = "red_bowl"
    g = PourGeometry.of(load_object(poured), load_object(receiver))
    c = np.array([0.6, -0.2, 0.722])
    T_pour, _, tilt = pour_poses(c, g, 8, np.deg2rad([20.0, 30.0]))
    for T_f, a in zip(T_pour, tilt, strict=True):
        T = emptying_path(T_f, g, c, np.pi / 2, step_deg=2.0)
        np.testing.assert_allclose(T[0], T_f, atol=1e-12)
        alpha = tilt_below_horizontal(T[:, :3, :3])
        assert alpha[0] == pytest.approx(a, abs=1e-9)
        assert np.all(np.diff(alpha) > 0) and np.all(np.diff(alpha) <= np.deg2rad(2.0) + 1e-9)
        assert alpha[-1] == pytest.approx(np.pi / 2, abs=1e-6)
        lip = _lip_along(g, T)
        np.testing.assert_allclose(lip, lip[:1].repeat(len(T), axis=0), atol=1e-9)
        rim_z = np.einsum("pij,kj->pki", T[:, :3, :3], g.rim)[..., 2] + T[:, None, 2, 3]
        assert np.all(rim_z >= lip[:, None, 2] - 1e-9)  # the lip stays the lowest point of the opening
        W = g.outline @ T[:, :3, :3].transpose(0, 2, 1) + T[:, None, :3, 3]
        assert clearance_deficit(W, c, g, 0.0).max() <= 1e-9


def test_the_emptying_turn_stops_where_the_opening_would_leave_the_receiver() -> None:
    """A can pouring with its lip over the cup's axis: turned on, its opening swings across the axis
    and would reach past the cup's inner rim at 90 degrees; the turn ends at the last tilt (on the
    0.5 degree grid) where every rim point, seen from above, stays inside it."""
    g, c = CYLINDERS, np.array([0.6, -0.2, 0.722])
    T_f = pour_poses(c, g, 4, np.deg2rad([30.0]))[0][0].copy()
    T_f[:2, 3] += c[:2] - _lip_along(g, T_f[None])[0, :2]  # the lip over the cup's axis
    T = emptying_path(T_f, g, c, np.pi / 2)
    alpha = tilt_below_horizontal(T[:, :3, :3])
    assert np.deg2rad(30.0) + np.deg2rad(5.0) < alpha[-1] < np.pi / 2 - np.deg2rad(5.0)

    def reach(T: np.ndarray) -> np.ndarray:
        rim = np.einsum("pij,kj->pki", T[:, :3, :3], g.rim) + T[:, None, :3, 3]
        return np.hypot(rim[..., 0] - c[0], rim[..., 1] - c[1]).max(axis=1)

    rho = g.receiver_inner_radius - 0.01
    assert reach(T).max() <= rho + 1e-9
    past = emptying_path(T_f, g, c, float(alpha[-1]) + np.deg2rad(1.0), step_deg=0.5)
    assert tilt_below_horizontal(past[-1, :3, :3]) == pytest.approx(alpha[-1], abs=np.deg2rad(0.5))
    full = emptying_path(T_f, g, c, np.pi / 2, rim_margin=0.0)
    assert tilt_below_horizontal(full[-1, :3, :3]) > alpha[-1]  # a smaller margin lets it turn further


def test_no_emptying_turn_at_or_past_the_largest_tilt() -> None:
    c = np.array([0.6, -0.2, 0.722])
    T_f = pour_poses(c, CYLINDERS, 4, np.deg2rad([30.0]))[0][0]
    np.testing.assert_array_equal(emptying_path(T_f, CYLINDERS, c, np.deg2rad(30.0)), T_f[None])
    with pytest.raises(ConfigError, match="largest pouring tilt"):
        emptying_path(T_f, CYLINDERS, c, np.deg2rad(95.0))
    with pytest.raises(ConfigError, match="step"):
        emptying_path(T_f, CYLINDERS, c, np.deg2rad(60.0), step_deg=0.0)


def test_the_emptying_setting_and_its_limits() -> None:
    cfg = PourConfig()
    assert cfg.tilt_to_empty and cfg.max_pour_tilt_deg == 90.0
    assert cfg.emptying is not None and cfg.emptying.max_tilt == pytest.approx(np.pi / 2)
    assert cfg.emptying.rim_margin == cfg.rim_margin
    assert PourConfig(tilt_to_empty=False).emptying is None
    for bad in (29.0, 91.0, float("nan")):
        with pytest.raises(ConfigError, match="max_pour_tilt_deg must be within"):
            PourConfig(max_pour_tilt_deg=bad)
    with pytest.raises(ConfigError, match="tilt_to_empty must be true or false"):
        PourConfig(tilt_to_empty="yes")  # type: ignore[arg-type]
    assert cfg.emptying.goal_config == "first"
    assert PourConfig(emptying_goal_config="furthest").emptying.goal_config == "furthest"  # type: ignore[union-attr]
    with pytest.raises(ConfigError, match="emptying_goal_config must be one of first, furthest, got 'last'"):
        PourConfig(emptying_goal_config="last")
