"""Tests of the pouring goal guesses (Algorithm 3) and the pouring task's configuration."""

from __future__ import annotations

import numpy as np
import pytest

from graspbench.errors import ConfigError, UnknownNameError
from graspbench.spatial import rot_z
from graspbench.tasks.conditions import role_object
from graspbench.tasks.pour import RECEIVER_CLEARANCE, PourConfig, pour_poses, pour_radius, sample_pour
from graspbench.tasks.sampling import SamplingRegion
from graspbench.world.catalog import load_object, objects_with_role
from graspbench.world.scene import SceneConfig

PAPER_POURED = ("pringles", "white_cup", "soft_scrub")
PAPER_RECEIVERS = ("red_cup", "red_plate", "red_bowl")

UP = np.array([0.0, 0.0, 1.0])
TILTS = np.deg2rad([0.0, 10.0, 15.0, 30.0])


def _poses(
    n: int = 12, tilts: np.ndarray = TILTS, c=(0.6, -0.2, 0.722), R=(0.08, 0.07), P=(0.037, 0.25), delta=0.03
):  # type: ignore[no-untyped-def]
    T, th, ti = pour_poses(c, R[0], R[1], P[0], P[1], n, tilts, delta)
    return np.asarray(c, dtype=float), T, th, ti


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
    # Horizontally the main axis points from the opening towards the receiver's axis.
    opening = T[:, :3, 3] + 0.25 * z
    to_axis = (c - opening)[:, :2]
    to_axis /= np.linalg.norm(to_axis, axis=1, keepdims=True)
    z_h = z[:, :2] / np.linalg.norm(z[:, :2], axis=1, keepdims=True)
    np.testing.assert_allclose(z_h, to_axis, atol=1e-12)
    # At θ: the opening lies on the ray of angle θ from the receiver's axis.
    radial = np.stack([np.cos(th), np.sin(th)], axis=1)
    np.testing.assert_allclose(-z_h, radial, atol=1e-12)


def test_poses_are_tangent_to_the_receiver_perimeter() -> None:
    _, T, th, _ = _poses()
    tangent = np.stack([-np.sin(th), np.cos(th), np.zeros_like(th)], axis=1)
    # The frame's y axis is the perimeter's tangent at θ, x the upward normal of the main axis.
    np.testing.assert_allclose(T[:, :3, 1], tangent, atol=1e-12)
    x = T[:, :3, 0]
    assert np.all(x @ UP > 0)
    np.testing.assert_allclose(np.einsum("ij,ij->i", x, tangent), 0.0, atol=1e-12)


@pytest.mark.parametrize(
    "receiver, poured", [("red_bowl", "pringles"), ("red_cup", "white_cup"), ("red_plate", "soft_scrub")]
)
def test_opening_centre_at_the_documented_radius_and_height(receiver: str, poured: str) -> None:
    rec, pou = load_object(receiver), load_object(poured)
    c = np.array([0.55, -0.35, 0.722])
    delta = 0.03
    T, _, ti = pour_poses(c, rec.radius, rec.height, pou.radius, pou.height, 8, TILTS, delta)
    z = T[:, :3, 2]
    opening = T[:, :3, 3] + pou.height * z
    r_m = pour_radius(rec.radius, pou.radius)
    d = np.linalg.norm((opening - c)[:, :2], axis=1)
    np.testing.assert_allclose(d, r_m - pou.radius * np.cos(ti), atol=1e-12)
    np.testing.assert_allclose(opening[:, 2] - c[2], rec.height + delta + pou.radius * np.cos(ti), atol=1e-12)
    # Horizontal pour: the opening's centre half way between the receiver's axis and its rim.
    flat = np.isclose(ti, 0.0)
    np.testing.assert_allclose(d[flat], rec.radius / 2, atol=1e-12)
    # The lowest point of the opening's rim is δ over the receiver's rim: nothing dips into it.
    lowest = opening[:, 2] - pou.radius * (T[:, :3, 0] @ UP)
    np.testing.assert_allclose(lowest - c[2], rec.height + delta, atol=1e-12)
    # The point P.radius behind the opening's centre on the main axis is at r_m when P is horizontal.
    behind = opening - pou.radius * z
    np.testing.assert_allclose(np.linalg.norm((behind - c)[flat, :2], axis=1), r_m, atol=1e-12)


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


@pytest.mark.parametrize(
    "bad", [{"R": (0.0, 0.07)}, {"R": (0.08, -1.0)}, {"P": (0.03, np.inf)}, {"delta": -0.01}]
)
def test_bad_sizes_are_refused(bad: dict) -> None:
    with pytest.raises(ConfigError):
        _poses(**bad)


def test_config_defaults_and_tilts_in_radians() -> None:
    cfg = PourConfig()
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
            p_r, receiver.radius, receiver.height, poured.radius, poured.height, cfg.n_guesses,
            cfg.tilts, cfg.delta, cfg.rolls,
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
        {"tilts_deg": (0.0, 45.0)},
        {"tilts_deg": (-5.0,)},
        {"tilts_deg": ()},
        {"delta": -0.01},
        {"region": (0.35, 0.80)},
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
    base, th0, ti0 = pour_poses([0.5, -0.2, 0.72], 0.045, 0.08, 0.0375, 0.25, 8)
    T, th, ti = pour_poses([0.5, -0.2, 0.72], 0.045, 0.08, 0.0375, 0.25, 8, rolls=rolls)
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
