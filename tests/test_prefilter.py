"""Tests of the collision pre-filter (graspbench.world.prefilter).

Soundness is measured against MuJoCo's batched check (``CollisionChecker.free_mask``) on more than
100,000 configurations: random ones within the joint limits, IK solutions of hand poses just
above or under the table top, IK solutions of every grasp of three objects at their start pose
(what the arm metric m_a checks), with a closed box, an open box and a receiver in the scene, the
hand at several preshapes, a held object, and raised contact margins. Whenever the prefilter says
free, MuJoCo must say free: not one exception is allowed. The model behind it is checked too: the
numpy kinematics against MuJoCo's ``xpos``/``xmat``, and the geom pairs it tests against the pairs
MuJoCo's collision pipeline pairs up.
"""

from __future__ import annotations

import functools

import mujoco
import numpy as np
import pytest

from graspbench import spatial
from graspbench.errors import ConfigError
from graspbench.grasps import Grasp, generate_grasps
from graspbench.robot.arm import Arm
from graspbench.robot.hand import hand_qpos_for_aperture
from graspbench.robot.ik_srs import psi_grid
from graspbench.world.collision import CollisionChecker
from graspbench.world.prefilter import CollisionPrefilter, _pair_filter
from graspbench.world.scene import SceneConfig, World, WorldSpec, build_spec

SC = SceneConfig()
T_START = spatial.make_T(np.eye(3), [0.55, -0.35, SC.table_top_z + SC.clearance])
T_FIXTURE = spatial.make_T(spatial.rot_z(0.3), [0.42, -0.02, SC.table_top_z])
T_RECEIVER = spatial.make_T(np.eye(3), [0.72, 0.05, SC.table_top_z])
APERTURES = (0.0, 0.03, 0.07, 0.11, 0.14)
"""Preshape openings [m] the hand takes in the random and near-table sets."""


# ---------------------------------------------------------------------------- shared worlds
@functools.cache
def _world(obj: str, fixture: str = "none", receiver: str | None = None) -> World:
    return World(WorldSpec(object=obj, fixture=fixture, receiver=receiver))


def world(obj: str, fixture: str = "none", receiver: str | None = None) -> World:
    """A cached world in its standard state: object at its start pose, fixture and receiver placed."""
    w = _world(obj, fixture, receiver)
    if w.held:
        w.detach()
    w.set_object_pose(T_START)
    w.set_fixture_pose(T_FIXTURE if fixture != "none" else None)
    w.set_receiver_pose(T_RECEIVER if receiver else None)
    w.set_hand(hand_qpos_for_aperture(0.08))
    return w


@functools.cache
def _grasps(obj: str) -> tuple[Grasp, ...]:
    return tuple(generate_grasps(world(obj).object_model, hand_check=world(obj)))


def preshapes(n: int, seed: int) -> np.ndarray:
    """(n, 6) preshapes drawn from :data:`APERTURES`."""
    table = np.stack([hand_qpos_for_aperture(a) for a in APERTURES])
    return table[np.random.default_rng(seed).integers(0, len(table), n)]


def random_configurations(w: World, n: int, seed: int) -> np.ndarray:
    lim = w.joint_limits
    return np.random.default_rng(seed).uniform(lim[:, 0], lim[:, 1], size=(n, 7))


def near_table_configurations(arm: Arm, n_poses: int, seed: int) -> np.ndarray:
    """IK solutions (ψ every 10°) of hand poses from 1 cm under to 10 cm above the table top, half
    of them pointing down (the others at random): hand, forearm and elbow close to the table."""
    rng = np.random.default_rng(seed)
    p = np.column_stack(
        [
            rng.uniform(0.3, 0.9, n_poses),
            rng.uniform(-0.7, 0.3, n_poses),
            SC.table_top_z + rng.uniform(-0.01, 0.10, n_poses),
        ]
    )
    T = []
    for i in range(n_poses):
        if i % 2:
            R = spatial.rpy_to_R(np.pi + rng.normal(0, 0.4), rng.normal(0, 0.4), rng.uniform(-np.pi, np.pi))
        else:
            R = spatial.rpy_to_R(*rng.uniform(-np.pi, np.pi, 3))
        T.append(spatial.make_T(R, p[i]))
    ik = arm.ik_batch(np.stack(T), psi_grid(np.deg2rad(10.0)))
    gi, ci = np.nonzero(ik.ok)
    return ik.q[gi, ci]


def grasp_candidates(arm: Arm, obj: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """m_a's candidates at the start pose: IK solutions (ψ every 5°) of every grasp, their preshapes
    and grasp indices, in m_a's order (grouped by grasp)."""
    grasps = _grasps(obj)
    T_oh = np.stack([g.T_object_hand for g in grasps])
    pre = np.stack([g.preshape for g in grasps])
    ik = arm.ik_batch(T_START @ T_oh, psi_grid(np.deg2rad(5.0)))
    gi, ci = np.nonzero(ik.ok)
    return ik.q[gi, ci], pre[gi], gi


def assert_sound(w: World, Q: np.ndarray, H: np.ndarray, **kw: bool) -> tuple[np.ndarray, np.ndarray]:
    """Prefilter and MuJoCo on the same rows; no row may be free for the one and not the other."""
    proven = CollisionPrefilter(w).provably_free(Q, H, **kw)
    free = CollisionChecker(w).free_mask(Q, H)
    false = np.nonzero(proven & ~free)[0]
    if false.size:
        checker = CollisionChecker(w)
        hand = H if H.ndim == 2 else np.broadcast_to(H, (len(Q), H.size))
        i = int(false[0])
        w.set_hand(hand[i])
        contacts = checker.contacts(Q[i])
        pytest.fail(f"{false.size} of {len(Q)} colliding configurations called free, e.g. {contacts}")
    return proven, free


# ---------------------------------------------------------------------------- the model
def test_kinematics_match_mujoco() -> None:
    """The numpy chain puts every body (links, palm, fingers, held object) where mj_kinematics does,
    to 1e-9, at random arm and finger configurations; with a held object too."""
    w = world("mustard", "open_box", "white_cup")
    rng = np.random.default_rng(1)
    Q = random_configurations(w, 200, seed=2)
    H = rng.uniform(-1.5708, 1.5708, size=(200, 6))
    d = mujoco.MjData(w.model)
    for held in (False, True):
        if held:
            w.attach(_grasps("mustard")[0].T_object_hand)
        pf = CollisionPrefilter(w)
        T = pf.body_poses(Q, H)
        names = ("link1", "link7", "palm", "thumb_distal")
        assert set(pf.body_ids.tolist()) >= {w.model.body(n).id for n in names}
        assert w.held_body_id in pf.body_ids and w.model.body("object").id not in pf.body_ids
        for i in range(len(Q)):
            d.qpos[:7], d.qpos[w.hand_qpos_adr] = Q[i], H[i]
            mujoco.mj_kinematics(w.model, d)
            np.testing.assert_allclose(T[i, :, :3, 3], d.xpos[pf.body_ids], rtol=0, atol=1e-9)
            R = d.xmat[pf.body_ids].reshape(-1, 3, 3)
            np.testing.assert_allclose(T[i, :, :3, :3], R, rtol=0, atol=1e-9)
    w.detach()


@pytest.mark.parametrize("held", [False, True])
def test_pairs_are_those_mujoco_pairs_up(held: bool) -> None:
    """The geom pairs the prefilter tests are exactly those MuJoCo's collision pipeline pairs up
    (bits, welds, parent–child filter, excludes, static bodies): a copy of the scene with every
    margin at 10 m and the midphase off reports a contact for every such pair."""
    w = world("mustard", "open_box", "white_cup")
    if held:
        w.attach(_grasps("mustard")[0].T_object_hand)
    m = w.model
    oracle_model = build_spec(w.spec).compile()
    oracle_model.body_pos[:], oracle_model.body_quat[:] = m.body_pos, m.body_quat
    oracle_model.geom_contype[:], oracle_model.geom_conaffinity[:] = m.geom_contype, m.geom_conaffinity
    oracle_model.geom_margin[:] = 10.0
    oracle_model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_MIDPHASE)
    d = mujoco.MjData(oracle_model)
    d.mocap_pos[:], d.mocap_quat[:] = w.data.mocap_pos, w.data.mocap_quat
    mujoco.mj_kinematics(oracle_model, d)
    mujoco.mj_collision(oracle_model, d)
    oracle = {tuple(sorted((int(c.geom1), int(c.geom2)))) for c in d.contact[: d.ncon]}
    geoms = np.array([g for g in range(m.ngeom) if m.geom_contype[g] or m.geom_conaffinity[g]])
    pairs, _ = _pair_filter(m, geoms)
    mine = {tuple(sorted((int(geoms[i]), int(geoms[j])))) for i, j in pairs}
    assert len(oracle) > 500
    assert mine == oracle
    w.detach()


def test_margins_are_summed_as_mujoco_does() -> None:
    """MuJoCo reports a pair within the sum of the two geom margins: the prefilter's thresholds
    include it, so geoms with margins are never called apart when MuJoCo would report them."""
    m = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><geom type="box" size=".1 .1 .1" margin="0.01"/>'
        '<body pos="0 0 0.5"><freejoint/><geom type="sphere" size=".05" margin="0.005"/></body>'
        "</worldbody></mujoco>"
    )
    d = mujoco.MjData(m)
    d.qpos[:3] = (0.0, 0.0, 0.1 + 0.05 + 0.0145)  # 14.5 mm apart: beyond either margin, within their sum
    mujoco.mj_kinematics(m, d)
    mujoco.mj_collision(m, d)
    assert d.ncon == 1
    _, margin = _pair_filter(m, np.arange(m.ngeom))
    assert margin[0, 1] >= 0.015


# ---------------------------------------------------------------------------- soundness
def test_random_configurations() -> None:
    """30,000 random configurations, each with one of 5 preshapes, in a scene with an open box and
    a receiver: never free when MuJoCo finds a contact; nearly all free ones proven (measured
    99.9 %)."""
    w = world("mustard", "open_box", "white_cup")
    Q = random_configurations(w, 30_000, seed=10)
    proven, free = assert_sound(w, Q, preshapes(len(Q), seed=11))
    assert 0.5 < free.mean() < 0.95
    assert proven.sum() >= 0.95 * free.sum()


def test_random_configurations_with_a_parallel_jaw() -> None:
    """The Panda's sliding fingers are units of their own, on frames the kinematics computes
    lazily: 20,000 random configurations (a can and a cup in the scene) are never free when MuJoCo
    finds a contact (fingers or pads against the shoulder were, when those frames were read
    before they were computed), and nearly all free ones are proven (measured 98.6 %)."""
    w = World(WorldSpec(object="pringles", receiver="white_cup", robot="panda"))
    w.set_object_pose(T_START)
    w.set_receiver_pose(T_RECEIVER)
    Q = random_configurations(w, 20_000, seed=12)
    proven, free = assert_sound(w, Q, w.data.qpos[w.hand_qpos_adr].copy())
    assert 0.5 < free.mean() < 0.95
    assert proven.sum() >= 0.95 * free.sum()


def test_configurations_near_the_table(arm: Arm) -> None:
    """IK solutions of hand poses from 1 cm under to 10 cm above the table top (with the closed box
    and the can on it), each with one of 5 preshapes: never free when MuJoCo finds a contact; most
    free ones proven (measured 99 %)."""
    w = world("master_chef_can", "box")
    Q = near_table_configurations(arm, 250, seed=20)
    assert len(Q) > 10_000
    proven, free = assert_sound(w, Q, preshapes(len(Q), seed=21))
    assert 0.05 < free.mean() < 0.6  # both outcomes well represented
    assert proven.sum() >= 0.8 * free.sum()


@pytest.mark.parametrize("obj", ["master_chef_can", "mustard", "yellow_cone"])
def test_grasp_candidates_are_proven_free(arm: Arm, obj: str) -> None:
    """m_a's candidates (IK solutions of every grasp at the start pose, at the grasp's preshape): never
    free when MuJoCo finds a contact, and most free ones proven, with or without the hand checked
    apart by MuJoCo (measured: every free candidate proven, for the cylinder, the box-like mesh and
    the cone mesh)."""
    w = world(obj)
    Q, H, gi = grasp_candidates(arm, obj)
    assert len(Q) > 3000
    proven, free = assert_sound(w, Q, H)
    assert 0.5 < free.mean()
    assert proven.sum() >= 0.5 * free.sum()
    # The hand checked once per grasp by MuJoCo, the rest by the prefilter.
    pf = CollisionPrefilter(w)
    first = np.unique(gi, return_index=True)[1]
    hand_ok = np.zeros(gi.max() + 1, dtype=bool)
    hand_ok[gi[first]] = pf.hand_env_free(Q[first], H[first])
    split = pf.provably_free(Q, H, ignore_hand_env=True) & hand_ok[gi]
    assert not np.any(split & ~free)
    assert split.sum() >= 0.5 * free.sum()


def test_held_object(arm: Arm) -> None:
    """Holding the can (the held copy collides with all but the hand): random and near-table
    configurations are never free when MuJoCo finds a contact; released, the prefilter follows."""
    w = world("master_chef_can", "box")
    grasp = max(_grasps("master_chef_can"), key=lambda g: g.T_object_hand[2, 3])
    w.attach(grasp.T_object_hand)
    Q = np.concatenate(
        [random_configurations(w, 8000, seed=30), near_table_configurations(arm, 120, seed=31)]
    )
    held_proven, held_free = assert_sound(w, Q, grasp.preshape)
    assert held_proven.sum() >= 0.5 * held_free.sum()
    w.detach()
    w.set_object_pose(T_START)
    proven, _ = assert_sound(w, Q, grasp.preshape)
    assert np.any(proven & ~held_free)  # the held object is gone with it


def test_raised_margins() -> None:
    """With 1 cm margins on the environment and 5 mm on the palm (MuJoCo then reports contacts up
    to 15 mm apart), 20,000 random configurations are never free when MuJoCo finds a contact."""
    w = World(WorldSpec(object="master_chef_can", fixture="box"))
    w.set_object_pose(T_START)
    w.set_fixture_pose(T_FIXTURE)
    env = w.model.geom_contype == 2
    w.model.geom_margin[env] = 0.01
    w.model.geom_margin[w.model.geom("palm_collision").id] = 0.005
    w.version += 1  # a model edit: the prefilter rebuilds on a new version
    Q = random_configurations(w, 20_000, seed=40)
    proven, free = assert_sound(w, Q, preshapes(len(Q), seed=41))
    assert proven.sum() >= 0.8 * free.sum()


def test_joint_one_sweep_with_touching_base() -> None:
    """The base and link 1 cylinders touch face to face at every q1 (a pair left to MuJoCo): a dense
    sweep of q1 at a free posture is proven free where MuJoCo agrees, never elsewhere."""
    w = world("master_chef_can")
    Q = np.tile([0.0, 0.5, 0.0, 1.2, 0.0, 0.6, 0.0], (20_000, 1))
    Q[:, 0] = np.linspace(w.joint_limits[0, 0], w.joint_limits[0, 1], len(Q))
    proven, free = assert_sound(w, Q, hand_qpos_for_aperture(0.08))
    assert proven.sum() >= 0.9 * free.sum() > 0


# ---------------------------------------------------------------------------- world state
def link_frame(w: World, q: np.ndarray, geom: str) -> np.ndarray:
    d = mujoco.MjData(w.model)
    d.qpos[:7] = q
    d.qpos[w.hand_qpos_adr] = w.q_hand
    mujoco.mj_kinematics(w.model, d)
    g = w.model.geom(geom).id
    return spatial.make_T(d.geom_xmat[g].reshape(3, 3), d.geom_xpos[g])


@pytest.mark.parametrize("part", ["object", "fixture", "receiver"])
def test_follows_moved_parts(part: str) -> None:
    """Configurations proven free are no longer free once the object, the fixture or the receiver is
    moved onto one of their links (one prefilter for all calls), and are again once it is moved back."""
    w = world("mustard", "box", "white_cup")
    pf = CollisionPrefilter(w)
    checker = CollisionChecker(w)
    Q = random_configurations(w, 2000, seed=50)
    Q = Q[pf.provably_free(Q)][:40]
    assert len(Q) == 40
    move = {"object": w.set_object_pose, "fixture": w.set_fixture_pose, "receiver": w.set_receiver_pose}[part]
    home = {"object": T_START, "fixture": T_FIXTURE, "receiver": T_RECEIVER}[part]
    below = 0.002 if part == "receiver" else 0.03  # the receiver's bottom, or into the solid
    rng = np.random.default_rng(51)
    for k, q in enumerate(Q):
        link = ("forearm_collision", "upper_arm_collision", "palm_collision", "elbow_collision")[k % 4]
        T_link = link_frame(w, q, link)
        move(spatial.make_T(spatial.rot_z(rng.uniform(-np.pi, np.pi)), T_link[:3, 3] - [0.0, 0.0, below]))
        assert not checker.is_free(q)
        assert not pf.provably_free(q[None])[0]
        move(home)
        assert pf.provably_free(q[None])[0]


def test_attach_and_detach_rebuild() -> None:
    """Attaching the object (a model edit) is picked up by an existing prefilter, and so is the
    release: configurations where the held object hits the table are not proven free meanwhile."""
    w = world("master_chef_can")
    pf = CollisionPrefilter(w)
    grasp = _grasps("master_chef_can")[0]
    Q = random_configurations(w, 4000, seed=60)
    before = pf.provably_free(Q, grasp.preshape)
    w.attach(grasp.T_object_hand)
    held = pf.provably_free(Q, grasp.preshape)
    free = CollisionChecker(w).free_mask(Q, grasp.preshape)
    assert not np.any(held & ~free)
    assert np.any(before & ~free)  # some free ones collide once the can is held
    w.detach()
    w.set_object_pose(T_START)
    np.testing.assert_array_equal(pf.provably_free(Q, grasp.preshape), before)


# ---------------------------------------------------------------------------- interface
def test_rows_outside_the_limits_are_unknown_and_shapes_are_checked() -> None:
    w = world("master_chef_can")
    pf = CollisionPrefilter(w)
    q = np.array([[0.0, 0.5, 0.0, 1.2, 0.0, 0.6, 0.0]])
    assert pf.provably_free(q)[0]
    out = q.copy()
    out[0, 3] = w.joint_limits[3, 1] + 0.01
    assert not pf.provably_free(out)[0]
    wide = np.full(6, 1.6)  # beyond the finger limits
    assert not pf.provably_free(q, wide)[0]
    assert not pf.provably_free(np.array([[np.nan] * 7]))[0]
    assert pf.provably_free(np.zeros((0, 7))).shape == (0,)
    with pytest.raises(ConfigError):
        pf.provably_free(np.zeros((3, 6)))
    with pytest.raises(ConfigError):
        pf.provably_free(q, np.zeros(5))
    with pytest.raises(ConfigError):
        pf.provably_free(np.zeros((3, 7)), np.zeros((2, 6)))
    stats = pf.stats
    assert stats.n_asked == 4 and stats.n_proven == 1
    assert stats.n_pairs_dropped > 0 and stats.n_pairs_invariant > 0 and stats.n_units == 5
