"""Tests of the task scenes (graspbench.world.scene): every kind compiles and simulates cleanly,
the mounted arm matches ``load_arm``, nothing is logged to MUJOCO_LOG.TXT, configuration errors
are typed, and ``object_collides`` sees an object sunk into the table or cutting into a fixture or
receiver.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import mujoco
import numpy as np
import pytest

from graspbench import spatial
from graspbench.errors import ConfigError, UnknownNameError
from graspbench.robot.arm import Arm, load_arm
from graspbench.world.catalog import load_object, objects_with_role
from graspbench.world.collision import CollisionChecker
from graspbench.world.scene import FIXTURES, SceneConfig, World, WorldSpec

SC = SceneConfig()
OBJECT_XY = (0.55, -0.35)
FIXTURE_XY = (0.60, 0.05)


PICK_PLACE = objects_with_role("pick_place")
POURED = objects_with_role("poured")
RECEIVERS = objects_with_role("receiver")
KINDS: list[tuple[str, str, str | None]] = [(o, f, None) for o in PICK_PLACE for f in FIXTURES]
KINDS += [(o, "none", r) for o in POURED for r in RECEIVERS]


def upright(xy: tuple[float, float], z: float, yaw: float = 0.0) -> np.ndarray:
    return spatial.make_T(spatial.rot_z(yaw), [xy[0], xy[1], z])


def place_task(world: World) -> np.ndarray:
    """Put the object, the fixture and the receiver on the table; return the object's pose."""
    T_obj = upright(OBJECT_XY, SC.table_top_z + SC.clearance)
    world.set_object_pose(T_obj)
    world.set_fixture_pose(upright(FIXTURE_XY, SC.table_top_z) if world.spec.fixture != "none" else None)
    if world.spec.receiver:
        world.set_receiver_pose(upright(FIXTURE_XY, SC.table_top_z + SC.clearance))
    return T_obj


def free_configuration_above(world: World, arm: Arm, T_obj: np.ndarray) -> np.ndarray:
    """A collision-free arm configuration with the hand pointing down 5-30 cm above the object's top."""
    checker = CollisionChecker(world)
    top = T_obj[:3, 3] + [0.0, 0.0, world.object_model.height]
    for lift in (0.3, 0.2, 0.1, 0.05):
        sols = arm.ik(spatial.make_T(np.diag([1.0, -1.0, -1.0]), top + np.array([0.0, 0.0, lift])))
        free = checker.free_mask(sols) if len(sols) else np.zeros(0, bool)
        if free.any():
            return sols[free][0]
    raise AssertionError("no free configuration above the object")


def test_catalog_covers_every_role() -> None:
    assert PICK_PLACE and POURED and len(RECEIVERS) == 3
    assert set(FIXTURES) == {"none", "box", "open_box"}


@pytest.mark.parametrize(("obj", "fixture", "receiver"), KINDS)
def test_scene_compiles_and_steps_without_warnings(
    arm: Arm, obj: str, fixture: str, receiver: str | None
) -> None:
    """Paper objects with every fixture, poured objects with every receiver: 1 s of simulation with
    small random set points around a free configuration (hand open), objects resting on the table."""
    world = World(WorldSpec(object=obj, fixture=fixture, receiver=receiver))
    m, d = world.model, world.data
    T_obj = place_task(world)
    assert SC.on_table(OBJECT_XY, 0.1) and SC.on_table(FIXTURE_XY, 0.15)
    assert not world.object_collides(T_obj)
    q0 = free_configuration_above(world, arm, T_obj)
    q_hand = m.key("home").qpos[world.hand_qpos_adr]
    d.qpos[:7] = q0
    d.qpos[world.hand_qpos_adr] = q_hand
    d.qvel[:] = 0.0
    set_point = np.concatenate([q0, q_hand])
    assert m.nu == set_point.size
    rng = np.random.default_rng(7)
    mujoco.mj_forward(m, d)
    n_steps = round(1.0 / m.opt.timestep)
    for _ in range(n_steps):
        d.ctrl[:] = set_point + rng.normal(0.0, 0.02, m.nu)
        mujoco.mj_step(m, d)
    assert d.time == pytest.approx(1.0)
    assert all(d.warning[i].number == 0 for i in range(int(mujoco.mjtWarning.mjNWARNING)))
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
    assert np.abs(d.qpos[:7] - q0).max() < 0.1  # the position servos hold the arm near its set point
    # The mocap bodies stay where they were put.
    np.testing.assert_allclose(d.mocap_pos[world.object_mocap], T_obj[:3, 3])


def test_world_kinematics_are_the_arms(arm: Arm) -> None:
    """Base pose, shoulder point and joint limits come from the same mounted robot model as the
    arm's (bit for bit); the world's grasp and flange sites move as ``Arm.fk`` says."""
    world = World(WorldSpec(object="master_chef_can", fixture="box"))
    np.testing.assert_array_equal(world.T_world_base, arm.T_world_base)
    np.testing.assert_allclose(world.T_world_base, SC.T_world_base, atol=1e-12)
    np.testing.assert_array_equal(world.shoulder_point, arm.shoulder_point)
    np.testing.assert_array_equal(world.joint_limits, arm.joint_limits)
    m, d = world.model, mujoco.MjData(world.model)
    rng = np.random.default_rng(3)
    lim = arm.joint_limits
    for q in rng.uniform(lim[:, 0], lim[:, 1], size=(200, 7)):
        d.qpos[:7] = q
        mujoco.mj_kinematics(m, d)
        for site in ("grasp_site", "attachment_site"):
            sid = m.site(site).id
            T = spatial.make_T(d.site_xmat[sid].reshape(3, 3), d.site_xpos[sid])
            np.testing.assert_allclose(T, arm.fk(q, site), atol=1e-12)


def test_building_every_kind_of_world_logs_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """MuJoCo writes its warnings to MUJOCO_LOG.TXT in the working folder: building, compiling and
    stepping every kind of world (and the arm alone) must leave no such file and raise no warning."""
    monkeypatch.chdir(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_arm("lwa4")
        for obj, fixture, receiver in KINDS:
            world = World(WorldSpec(object=obj, fixture=fixture, receiver=receiver))
            place_task(world)
            for _ in range(5):
                mujoco.mj_step(world.model, world.data)
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "kwargs",
    [
        {"table_height": -0.7},
        {"table_height": 0.0},
        {"table_height": float("nan")},
        {"table_thickness": 0.0},
        {"open_box_wall": -0.01},
        {"clearance": -0.001},
        {"clearance": 0.05},
        {"table_size": (0.7, 0.0)},
        {"box_half_extents": (0.1, -0.1, 0.075)},
        {"torso_half_extents": (0.09, float("inf"), 0.5)},
        {"mount_pos": (0.0, float("nan"), 1.0)},
        {"table_center": (float("inf"), 0.0)},
    ],
)
def test_scene_config_rejects_bad_values(kwargs: dict[str, object]) -> None:
    with pytest.raises(ConfigError, match=next(iter(kwargs))):
        SceneConfig(**kwargs)  # type: ignore[arg-type]


def test_unknown_names_are_typed_errors() -> None:
    with pytest.raises(UnknownNameError, match="fixture"):
        WorldSpec(object="master_chef_can", fixture="shelf")
    with pytest.raises(UnknownNameError, match="object"):
        World(WorldSpec(object="no_such_object"))
    with pytest.raises(UnknownNameError, match="object"):
        World(WorldSpec(object="pringles", receiver="no_such_bowl"))


def test_absent_parts_and_hand_shape_are_checked() -> None:
    world = World(WorldSpec(object="master_chef_can"))
    world.set_fixture_pose(None)  # parking an absent fixture is a no-op
    world.set_receiver_pose(None)
    with pytest.raises(ConfigError, match="fixture"):
        world.set_fixture_pose(np.eye(4))
    with pytest.raises(ConfigError, match="receiver"):
        world.set_receiver_pose(np.eye(4))
    with pytest.raises(ConfigError, match="hand configuration"):
        world.set_hand(np.zeros(3))


def test_object_collides_with_table_box_and_receiver() -> None:
    z_top = SC.table_top_z
    can = World(WorldSpec(object="master_chef_can", fixture="box"))
    bits = can.model.geom_contype.copy(), can.model.geom_conaffinity.copy()
    can.set_fixture_pose(upright(FIXTURE_XY, z_top))
    box_top = z_top + 2 * SC.box_half_extents[2]
    assert not can.object_collides(upright(OBJECT_XY, z_top + SC.clearance))
    assert can.object_collides(upright(OBJECT_XY, z_top - 0.01))  # sunk 1 cm into the table
    assert can.object_collides(upright(OBJECT_XY, z_top - 0.05))  # bottom 1 cm above the slab's underside
    assert not can.object_collides(upright(OBJECT_XY, z_top - 0.3))  # wholly under the top, between the legs
    assert can.object_collides(upright(FIXTURE_XY, z_top + SC.clearance))  # inside the closed box
    side = (FIXTURE_XY[0] + SC.box_half_extents[0] + 0.02, FIXTURE_XY[1])
    assert can.object_collides(upright(side, z_top + SC.clearance))  # cuts into a side of the box
    assert not can.object_collides(upright(FIXTURE_XY, box_top + SC.clearance))  # resting on the box
    assert can.object_collides(upright(FIXTURE_XY, box_top - 0.005))  # sunk into the box's lid
    # The probe leaves the world as it was: collision bits unchanged, the object still parked.
    np.testing.assert_array_equal(can.model.geom_contype, bits[0])
    np.testing.assert_array_equal(can.model.geom_conaffinity, bits[1])
    assert can.data.mocap_pos[can.object_mocap][2] < -1.0

    crate = World(WorldSpec(object="sun_maid", fixture="open_box"))
    crate.set_fixture_pose(upright(FIXTURE_XY, z_top))
    inner_floor = z_top + SC.open_box_wall
    assert not crate.object_collides(upright(FIXTURE_XY, inner_floor + SC.clearance))  # inside, on its bottom
    assert crate.object_collides(upright(FIXTURE_XY, inner_floor - 0.003))  # sunk into the 1 cm bottom
    on_wall = (FIXTURE_XY[0] + SC.open_box_inner[0] + SC.open_box_wall / 2, FIXTURE_XY[1])
    assert crate.object_collides(upright(on_wall, z_top + 0.03))  # straddles a 1 cm wall

    pour = World(WorldSpec(object="pringles", receiver="red_bowl"))
    pour.set_receiver_pose(upright(FIXTURE_XY, z_top + SC.clearance))
    bowl = load_object("red_bowl")
    bowl_floor = z_top + SC.clearance + bowl.size["bottom_thickness"]
    rim = (FIXTURE_XY[0] + bowl.radius, FIXTURE_XY[1])
    assert pour.object_collides(upright(rim, z_top + 0.01))  # straddles the bowl's wall
    assert pour.object_collides(upright(FIXTURE_XY, bowl_floor - 0.003))  # sunk into the bowl's bottom
    assert not pour.object_collides(upright(FIXTURE_XY, bowl_floor + 0.003))  # stands in the open cavity
    assert not pour.object_collides(upright(FIXTURE_XY, z_top + bowl.height + 0.02))  # hovers above it
