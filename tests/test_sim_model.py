"""Tests of the physics scene: every scene kind compiles and steps cleanly; the object, hand and
content are modelled as stated; the kinematic scene stays untouched."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from graspbench import spatial
from graspbench.sim.config import ExecConfig
from graspbench.sim.model import FINGERS, build_physics_model, object_pose, particle_positions, reset
from graspbench.world.catalog import list_objects, load_object
from graspbench.world.scene import World, WorldSpec

Q_ARM = np.array([0.0, 0.3, 0.0, 1.6, 0.0, 1.2, 0.0])
Z_TABLE = 0.72
T_OBJ = spatial.make_T(np.eye(3), [0.60, -0.30, Z_TABLE + 0.002])
T_FIX = spatial.make_T(np.eye(3), [0.45, 0.05, Z_TABLE])
T_REC = spatial.make_T(np.eye(3), [0.45, -0.55, Z_TABLE])


def _role(role: str) -> list[str]:
    return [n for n in list_objects() if role in load_object(n).roles]


SCENES = (
    [WorldSpec(n) for n in _role("pick_place")]
    + [WorldSpec("master_chef_can", fixture="box"), WorldSpec("cheezit", fixture="open_box")]
    + [WorldSpec(p, receiver=r) for p in _role("poured") for r in _role("receiver")]
)


@pytest.mark.parametrize("world", SCENES, ids=lambda w: f"{w.object}-{w.fixture}-{w.receiver}")
def test_every_scene_kind_compiles_and_steps_without_warnings(world: WorldSpec) -> None:
    pm = build_physics_model(world)
    m, d = pm.model, pm.data
    reset(pm, Q_ARM, np.zeros(6), T_OBJ, T_FIX if world.fixture != "none" else None,
          T_REC if world.receiver else None)  # fmt: skip
    rng = np.random.default_rng(0)
    ctrl0 = d.ctrl.copy()
    for _ in range(100):
        d.ctrl[:] = ctrl0 + rng.uniform(-0.02, 0.02, m.nu)
        mujoco.mj_step(m, d, nstep=2)
    assert all(d.warning[i].number == 0 for i in range(len(d.warning))), [
        mujoco.mjtWarning(i).name for i in range(len(d.warning)) if d.warning[i].number
    ]
    assert np.all(np.isfinite(d.qpos))
    # The object rests on the table, upright, where it was put.
    T = object_pose(pm)
    assert np.linalg.norm(T[:3, 3] - T_OBJ[:3, 3]) < 0.005
    assert T[2, 2] > np.cos(np.deg2rad(2.0))
    if pm.n_particles:
        P = particle_positions(pm)
        local = (P - T[:3, 3]) @ T[:3, :3]
        assert pm.cavity is not None
        assert np.all(pm.cavity.contains(local, margin=pm.cfg.particle_radius + pm.cfg.particle_margin))


def test_object_hand_and_options_are_modelled_as_stated() -> None:
    cfg = ExecConfig()
    pm = build_physics_model(WorldSpec("master_chef_can"), cfg)
    m = pm.model
    obj = load_object("master_chef_can")
    b = pm.object_body
    assert m.body_mocapid[b] == -1 and m.jnt_type[m.body_jntadr[b]] == mujoco.mjtJoint.mjJNT_FREE
    assert m.body_mass[b] == pytest.approx(obj.mass)
    assert np.allclose(m.body_ipos[b], obj.com, atol=1e-9)
    assert np.allclose(np.sort(m.body_inertia[b]), np.sort(np.linalg.eigvalsh(obj.inertia)), rtol=1e-6)
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "held") == -1
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and m.opt.impratio == cfg.impratio
    assert m.opt.timestep == cfg.timestep
    for f, pad in zip(FINGERS, pm.pad_geoms, strict=True):
        assert m.geom_type[pad] == mujoco.mjtGeom.mjGEOM_BOX and m.geom_condim[pad] == cfg.pad_condim
        assert m.geom_bodyid[pad] == m.body(f"{f}_distal").id
        assert np.allclose(m.geom_friction[pad], cfg.pad_friction)
    limits = np.abs(m.actuator_forcerange[7:13, 1])
    assert np.allclose(limits, [cfg.finger_torque_proximal, cfg.finger_torque_distal] * 3)
    robot = [i for i in range(m.nbody) if m.body_rootid[i] == m.body("base").id]
    assert np.all(m.body_gravcomp[robot] == 1.0)
    assert m.body_gravcomp[b] == 0.0


def test_an_object_with_rolling_friction_in_the_catalog_gets_it_with_condim_6() -> None:
    """green_plushie's catalog rolling friction reaches its contacts; a hard object keeps the settings'."""
    cfg = ExecConfig()
    plush = build_physics_model(WorldSpec("green_plushie"), cfg)
    roll = load_object("green_plushie").rolling_friction
    assert roll > 0.0
    for g in plush.object_geoms:
        assert plush.model.geom_condim[g] == 6
        assert np.allclose(plush.model.geom_friction[g], [*cfg.object_friction[:2], roll])
    can = build_physics_model(WorldSpec("master_chef_can"), cfg)
    assert load_object("master_chef_can").rolling_friction == 0.0
    for g in can.object_geoms:
        assert can.model.geom_condim[g] == cfg.object_condim
        assert np.allclose(can.model.geom_friction[g], cfg.object_friction)
    frictionless = build_physics_model(WorldSpec("green_plushie"), ExecConfig(object_condim=1))
    assert all(frictionless.model.geom_condim[g] == 1 for g in frictionless.object_geoms)


def test_the_kinematic_scene_is_untouched() -> None:
    before = World(WorldSpec("white_cup", receiver="red_cup")).model
    build_physics_model(WorldSpec("white_cup", receiver="red_cup"))
    after = World(WorldSpec("white_cup", receiver="red_cup")).model
    assert np.array_equal(before.geom_contype, after.geom_contype)
    assert np.array_equal(before.geom_conaffinity, after.geom_conaffinity)
    assert np.array_equal(before.geom_size, after.geom_size)
    assert before.nbody == after.nbody and after.body("object").mocapid >= 0


def test_a_closed_poured_object_is_a_hollow_shell_open_at_the_top() -> None:
    pm = build_physics_model(WorldSpec("pringles", receiver="red_cup"))
    obj = load_object("pringles")
    assert pm.cavity is not None and pm.n_particles == 10
    assert pm.cavity.z_top == pytest.approx(obj.height)
    r_in = float(pm.cavity.ax[len(pm.cavity.ax) // 2])
    assert obj.radius - 0.005 < r_in < obj.radius
    inside = pm.cavity.contains(np.array([[0.0, 0.0, 0.1], [obj.radius + 0.01, 0.0, 0.1], [0.0, 0.0, 0.3]]))
    assert inside.tolist() == [True, False, False]


def test_fixture_and_receiver_are_static_bodies_posed_by_reset() -> None:
    """Static (not mocap) so that what rests on them may sleep; reset poses them through the model."""
    for world, name, T in ((WorldSpec("cheezit", fixture="open_box"), "fixture", T_FIX),
                           (WorldSpec("white_cup", receiver="red_cup"), "receiver", T_REC)):  # fmt: skip
        pm = build_physics_model(world)
        m, d = pm.model, pm.data
        b = m.body(name).id
        assert m.body_mocapid[b] == -1 and m.body_weldid[b] == 0 and m.nmocap == 0
        fix, rec = (T, None) if name == "fixture" else (None, T)
        reset(pm, Q_ARM, np.zeros(6), T_OBJ, fix, rec)
        assert np.allclose(d.xpos[b], T[:3, 3]) and np.allclose(d.xmat[b].reshape(3, 3), T[:3, :3])
        reset(pm, Q_ARM, np.zeros(6), T_OBJ)  # no fixture or receiver this time: parked below the floor
        assert d.xpos[b][2] < -5.0


def test_particles_resting_in_the_receiver_fall_asleep() -> None:
    pm = build_physics_model(WorldSpec("white_cup", receiver="red_cup"))
    m, d = pm.model, pm.data
    reset(pm, Q_ARM, np.zeros(6), spatial.make_T(np.eye(3), [0.30, 0.20, Z_TABLE + 0.002]), None, T_REC)
    for k, adr in enumerate(pm.particle_qpos):  # dropped into the receiver from 5–25 cm
        p = T_REC[:3, 3] + [0.012 * (k % 3 - 1), 0.012 * (k % 2), 0.05 + 0.01 * k]
        d.qpos[adr : adr + 3] = p - m.body_pos[pm.particle_bodies[k]]
    mujoco.mj_step(m, d, nstep=round(3.0 / m.opt.timestep))
    local = (particle_positions(pm) - T_REC[:3, 3]) @ T_REC[:3, :3]
    assert pm.receiver_cavity is not None and np.all(pm.receiver_cavity.contains(local, margin=0.006))
    assert not np.any(d.body_awake[pm.particle_bodies])


def test_default_particles_collide_with_containers_not_with_each_other() -> None:
    cfg = ExecConfig()
    m = build_physics_model(WorldSpec("white_cup", receiver="red_cup"), cfg).model
    g = m.geom("particle0_geom").id
    obj, rec = m.geom("object_wall1").id, m.geom("receiver_wall1").id

    def collide(a: int, b: int) -> bool:
        return bool(m.geom_contype[a] & m.geom_conaffinity[b] or m.geom_contype[b] & m.geom_conaffinity[a])

    assert collide(g, obj) and collide(g, rec) and not collide(g, m.geom("particle1_geom").id)
    assert not cfg.particle_collisions
    assert cfg.refsafe == (not m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_REFSAFE)


def test_a_parallel_jaw_presses_with_the_robot_files_grip_force() -> None:
    """robot=panda: the jaw actuator (on a tendon of coefficients 0.5) is limited to twice the
    Franka hand's 70 N, so each jaw presses with 70 N; its pads take the pad contact settings."""
    from graspbench.robot.description import load_robot

    cfg = ExecConfig()
    pm = build_physics_model(WorldSpec(object="pringles", robot="panda"), cfg)
    m = pm.model
    (a,) = pm.hand_ctrl
    assert load_robot("panda").gripper_force == (70.0,)
    np.testing.assert_allclose(m.actuator_forcerange[a], (-140.0, 140.0))
    assert m.actuator_forcelimited[a] == 1 and pm.finger_joints == ((0,), (1,)) and pm.hand_qpos.size == 2
    np.testing.assert_array_equal(pm.closed_hand, (0.0, 0.0))
    for g in pm.pad_geoms:
        assert m.geom_condim[g] == cfg.pad_condim and m.geom_priority[g] == 1
    np.testing.assert_allclose(pm.hand_ctrl_of([0.01, 0.03]), [0.02])


@pytest.mark.parametrize(("start", "ctrl"), [(0.0, 0.04), (0.04, 0.0)])
def test_the_franka_jaws_move_without_chatter(start: float, ctrl: float) -> None:
    """robot=panda, jaws alone in free space: driven open or closed they reach the set point within
    0.5 s and stay there. The jaws' damping sits on their joints, which implicitfast integrates
    implicitly whether the actuator's force is at its limit or not; as a velocity term of the
    force-limited actuator, MuJoCo 4.2 left the opening jaws chattering between two positions
    2 cm apart at 4.4 m/s (4.1 did not)."""
    pm = build_physics_model(WorldSpec(object="pringles", robot="panda"), ExecConfig())
    m = pm.model
    (a,) = pm.hand_ctrl
    assert m.actuator_biasprm[a, 2] == 0.0
    d = mujoco.MjData(m)
    mujoco.mj_resetData(m, d)
    jaws, dofs = pm.hand_qpos, pm.hand_dof
    d.qpos[jaws] = start
    mujoco.mj_forward(m, d)
    d.ctrl[a] = pm.hand_ctrl_of([ctrl, ctrl])[0]
    steps = round(0.5 / m.opt.timestep)
    late = []
    for i in range(2 * steps):
        mujoco.mj_step(m, d)
        if i >= steps:
            late.append((d.qpos[jaws].copy(), d.qvel[dofs].copy()))
    q = np.array([x for x, _ in late])
    v = np.array([y for _, y in late])
    np.testing.assert_allclose(q, ctrl, atol=1e-3)  # 1 mm of a 40 mm stroke
    assert np.abs(v).max() < 0.01  # m/s; the chatter ran at 4.4 m/s
