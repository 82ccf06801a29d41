"""The LWA4 MJCF model: conventions, kinematics against the URDF chain, dynamics, self-collision."""

from __future__ import annotations

import itertools
import re
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest

from graspbench.paths import lwa4_dir
from graspbench.spatial import inv_T, make_T, rot_z, rpy_to_R

ARM_JOINTS = tuple(f"joint{i}" for i in range(1, 8))
HAND_JOINTS = (
    "finger1_proximal",
    "finger1_distal",
    "finger2_proximal",
    "finger2_distal",
    "thumb_proximal",
    "thumb_distal",
)

# The public LWA4D URDF chain (reference/lwa4d.md): origin z [m], fixed rpy [rad], limit [rad], effort [N m].
URDF_Z = (0.0, 0.240, 0.0, 0.328, 0.0, 0.323, 0.0)
_A = (-np.pi / 2, -np.pi / 2, 0.0)
_B = (np.pi / 2, 0.0, np.pi / 2)
URDF_RPY = ((0.0, 0.0, 0.0), _A, _B, _A, _B, _A, _B)
URDF_LIMIT = (3.1216, 2.12, 3.1216, 2.16, 3.1216, 2.07, 2.94)
URDF_EFFORT = (216.0, 216.0, 81.5, 81.5, 20.7, 15.0, 15.0)
D_FLANGE = 0.0824
D_GRASP = 0.15
LINK_MASS = (3.6, 2.0, 2.0, 1.2, 1.2, 1.9, 0.05)
HAND_MASS = 1.95

CANONICAL_ORDER = (
    "compiler",
    "option",
    "default",
    "asset",
    "worldbody",
    "contact",
    "actuator",
    "keyframe",
)

# Same-group pairs: bodies around the spherical shoulder and the spherical wrist (with the hand).
SHOULDER_GROUP = ("base", "link1", "link2", "link3")
WRIST_GROUP = ("link5", "link6", "link7", "palm")


def _urdf_T_base_flange(q: np.ndarray) -> np.ndarray:
    """Flange poses ``(n, 4, 4)`` from the URDF chain for joint vectors ``q`` ``(n, 7)``."""
    T = np.broadcast_to(np.eye(4), (len(q), 4, 4)).copy()
    for i in range(7):
        T_fixed = make_T(rpy_to_R(*URDF_RPY[i]), [0.0, 0.0, URDF_Z[i]])
        T_joint = np.zeros((len(q), 4, 4))
        T_joint[:, :3, :3] = np.stack([rot_z(a) for a in q[:, i]])
        T_joint[:, 3, 3] = 1.0
        T = T @ T_fixed @ T_joint
    return T @ make_T(np.eye(3), [0.0, 0.0, D_FLANGE])


def _site_T(data: mujoco.MjData, name: str) -> np.ndarray:
    site = data.site(name)
    return make_T(site.xmat.reshape(3, 3), site.xpos)


def _body_T(data: mujoco.MjData, name: str) -> np.ndarray:
    body = data.body(name)
    return make_T(body.xmat.reshape(3, 3), body.xpos)


def _self_contacts(model: mujoco.MjModel, data: mujoco.MjData, q_arm: np.ndarray) -> set[tuple[str, str]]:
    data.qpos[:] = model.key("home").qpos
    data.qpos[:7] = q_arm
    mujoco.mj_kinematics(model, data)
    mujoco.mj_collision(model, data)
    pairs = set()
    for c in data.contact[: data.ncon]:
        a, b = (model.body(model.geom_bodyid[g]).name for g in (c.geom1, c.geom2))
        pairs.add((min(a, b), max(a, b)))
    return pairs


def test_file_follows_menagerie_conventions() -> None:
    root = ET.parse(lwa4_dir() / "lwa4.xml").getroot()
    assert root.tag == "mujoco" and root.get("model") == "lwa4"
    tags = [child.tag for child in root]
    assert tags == sorted(tags, key=CANONICAL_ORDER.index)
    compiler = root.find("compiler")
    assert compiler is not None
    assert compiler.get("angle") == "radian" and compiler.get("autolimits") == "true"
    base = root.find("worldbody/body")
    assert base is not None and base.get("name") == "base" and base.get("childclass") == "lwa4"
    assert base.get("pos") is None and base.get("quat") is None
    lines = (lwa4_dir() / "lwa4.xml").read_text().splitlines()
    assert all((len(s) - len(s.lstrip(" "))) % 2 == 0 and "\t" not in s for s in lines)


@pytest.mark.parametrize("path", sorted(Path(lwa4_dir()).glob("*.xml")), ids=lambda p: p.name)
def test_no_capsules_anywhere(path: Path) -> None:
    types = {g.get("type") for g in ET.parse(path).getroot().iter("geom")}
    assert "capsule" not in types


def test_names_and_qpos_layout(model: mujoco.MjModel) -> None:
    assert [model.joint(i).name for i in range(model.njnt)] == [*ARM_JOINTS, *HAND_JOINTS]
    assert model.nq == model.nv == 13
    assert [model.jnt_qposadr[model.joint(n).id] for n in (*ARM_JOINTS, *HAND_JOINTS)] == list(range(13))
    assert [model.actuator(i).name for i in range(model.nu)] == [
        *(f"actuator{i}" for i in range(1, 8)),
        *(f"hand_actuator{i}" for i in range(1, 7)),
    ]
    for i in range(model.nu):
        assert model.actuator_trnid[i, 0] == i  # actuator i drives qpos i
    for name in ("base", *(f"link{i}" for i in range(1, 8)), "palm"):
        model.body(name)
    for name in ("attachment_site", "grasp_site", "finger1_tip", "finger2_tip", "thumb_tip"):
        model.site(name)


def test_limits_efforts_and_masses(model: mujoco.MjModel) -> None:
    limits = np.array(URDF_LIMIT)
    np.testing.assert_allclose(model.jnt_range[:7], np.c_[-limits, limits])
    np.testing.assert_allclose(model.actuator_ctrlrange, model.jnt_range)
    np.testing.assert_allclose(model.actuator_forcerange[:7], np.c_[-np.array(URDF_EFFORT), URDF_EFFORT])
    assert np.all(model.actuator_forcerange[7:, 1] > 0)
    np.testing.assert_allclose([model.body(f"link{i}").mass[0] for i in range(1, 8)], LINK_MASS)
    hand = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "palm")
    hand_bodies = [b for b in range(model.nbody) if b == hand or model.body_parentid[b] >= hand]
    assert sum(model.body_mass[b] for b in hand_bodies) == pytest.approx(HAND_MASS)


def test_geom_classes(model: mujoco.MjModel) -> None:
    visual = model.geom_group == 2
    collision = model.geom_group == 3
    assert np.all(visual | collision)
    assert np.all(model.geom_contype[visual] == 0) and np.all(model.geom_conaffinity[visual] == 0)
    assert np.all(model.geom_contype[collision] == 1) and np.all(model.geom_conaffinity[collision] == 1)
    allowed = {mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_SPHERE}
    assert set(model.geom_type[collision].tolist()) <= {int(t) for t in allowed}


def test_fk_matches_urdf_chain(model: mujoco.MjModel) -> None:
    rng = np.random.default_rng(7)
    limits = np.array(URDF_LIMIT)
    q = rng.uniform(-limits, limits, size=(1000, 7))
    expected = _urdf_T_base_flange(q)
    T_flange_grasp = make_T(np.eye(3), [0.0, 0.0, D_GRASP])
    data = mujoco.MjData(model)
    for qi, T_ref in zip(q, expected, strict=True):
        data.qpos[:7] = qi
        mujoco.mj_kinematics(model, data)
        T_base_inv = inv_T(_body_T(data, "base"))
        T_flange = T_base_inv @ _site_T(data, "attachment_site")
        np.testing.assert_allclose(T_flange, T_ref, atol=1e-9)
        T_grasp = T_base_inv @ _site_T(data, "grasp_site")
        np.testing.assert_allclose(T_grasp, T_ref @ T_flange_grasp, atol=1e-9)


def test_body_frames_are_urdf_joint_frames(model: mujoco.MjModel) -> None:
    data = mujoco.MjData(model)
    q = np.random.default_rng(3).uniform(-1.0, 1.0, 7)
    data.qpos[:7] = q
    mujoco.mj_kinematics(model, data)
    T = np.eye(4)
    for i in range(7):
        T = T @ make_T(rpy_to_R(*URDF_RPY[i]), [0.0, 0.0, URDF_Z[i]]) @ make_T(rot_z(q[i]), [0, 0, 0])
        np.testing.assert_allclose(_body_T(data, f"link{i + 1}"), T, atol=1e-12)


@pytest.mark.parametrize("path", sorted(Path(lwa4_dir()).glob("*.xml")), ids=lambda p: p.name)
def test_scene_steps_without_warnings(path: Path) -> None:
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    rng = np.random.default_rng(0)
    home = m.key("home").ctrl.copy()
    lo, hi = m.actuator_ctrlrange.T
    for step in range(round(1.0 / m.opt.timestep)):
        if step % 50 == 0:
            d.ctrl[:] = np.clip(home + rng.normal(0.0, 0.05, m.nu), lo, hi)
        mujoco.mj_step(m, d)
    assert all(d.warning[i].number == 0 for i in range(len(d.warning)))
    assert np.all(np.isfinite(d.qpos))
    # Position servos track: the arm stays within a few centiradians of its (moving) set point.
    assert np.max(np.abs(d.qpos[:7] - d.ctrl[:7])) < 0.08


def test_servos_hold_home(model: mujoco.MjModel) -> None:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    for _ in range(1000):
        mujoco.mj_step(model, data)
    np.testing.assert_allclose(data.qpos, model.key("home").qpos, atol=0.02)
    assert np.max(np.abs(data.qvel)) < 1e-2


def test_home_is_within_limits(model: mujoco.MjModel) -> None:
    key = model.key("home")
    lo, hi = model.jnt_range.T
    assert np.all((key.qpos >= lo) & (key.qpos <= hi))
    np.testing.assert_allclose(key.ctrl, key.qpos)


def test_no_self_contact_at_zero_and_home(model: mujoco.MjModel) -> None:
    data = mujoco.MjData(model)
    assert _self_contacts(model, data, np.zeros(7)) == set()
    assert _self_contacts(model, data, model.key("home").qpos[:7]) == set()


@pytest.mark.parametrize(
    ("q_arm", "pair"),
    [
        ((0.0, 0.0, 0.0, 2.16, 0.0, 0.0, 0.0), ("link3", "link5")),  # elbow at its limit
        ((0.0, 0.0, 0.0, 2.1, 0.0, 2.0, 0.0), ("finger1_distal", "link2")),  # hand back on the shoulder
        ((0.0, 1.2, 0.0, 2.0, 0.0, 1.5, 0.0), ("base", "finger1_proximal")),  # hand into the base
    ],
)
def test_folded_configurations_self_collide(
    model: mujoco.MjModel, q_arm: tuple[float, ...], pair: tuple[str, str]
) -> None:
    assert pair in _self_contacts(model, mujoco.MjData(model), np.array(q_arm))


def test_random_self_contacts_are_real_foldings(model: mujoco.MjModel) -> None:
    data = mujoco.MjData(model)
    lo, hi = model.jnt_range[:7].T
    rng = np.random.default_rng(11)
    structural = set(itertools.combinations(sorted(SHOULDER_GROUP), 2))
    structural |= set(itertools.combinations(sorted(WRIST_GROUP), 2))
    n, n_contact = 3000, 0
    for _ in range(n):
        q = rng.uniform(lo, hi)
        pairs = _self_contacts(model, data, q)
        n_contact += bool(pairs)
        assert not pairs & structural, (q, pairs)
        if ("link3", "link5") in pairs:
            assert abs(q[3]) > 2.0  # upper arm and forearm meet only at extreme elbow flexion
    assert n_contact / n < 0.03


def test_the_wrist_needs_no_exclusion(model: mujoco.MjModel) -> None:
    """The shortened forearm clears the flange and the palm over the whole joint-6 range, at any
    joint 5 and 7: no pair of the wrist is excluded, and none touches."""
    assert model.nexclude == 0
    data = mujoco.MjData(model)
    forearm = model.geom("forearm_collision").id
    lim6 = model.jnt_range[model.joint("joint6").id, 1]
    rng = np.random.default_rng(4)
    gaps: dict[str, list[float]] = {"flange_collision": [], "palm_collision": []}
    for q6 in np.concatenate([np.linspace(-lim6, lim6, 41), [-lim6, lim6]]):
        for q5, q7 in rng.uniform(-2.9, 2.9, size=(4, 2)):
            q = np.array([0.3, 0.5, 0.2, 1.0, q5, q6, q7])
            assert not {p for p in _self_contacts(model, data, q) if set(p) <= set(WRIST_GROUP)}, q
            for name, gap in gaps.items():
                gap.append(mujoco.mj_geomDistance(model, data, forearm, model.geom(name).id, 0.5, None))
    assert min(gaps["flange_collision"]) > 0.004  # 4.9 mm at |q6| = 2.07 rad
    assert min(gaps["palm_collision"]) > 0.002  # 2.9 mm


def test_attaching_keeps_exclusions_and_actuators() -> None:
    """Attached into a new scene, the robot keeps its exclusions, actuators and keyframe. Attach does
    not carry the child's ``<option>`` over: a parent that sets the same integrator and timestep
    compiles without MuJoCo's attach-conflict warning (which would also write MUJOCO_LOG.TXT)."""
    child = mujoco.MjSpec.from_file(str(lwa4_dir() / "lwa4.xml"))
    parent = mujoco.MjSpec()
    parent.option.integrator = child.option.integrator
    parent.option.timestep = child.option.timestep
    frame = parent.worldbody.add_frame(pos=[0.0, -0.10, 1.02])
    frame.attach_body(child.body("base"), "right/", "")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = parent.compile()
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST and m.opt.timestep == 0.002
    reference = mujoco.MjModel.from_xml_path(str(lwa4_dir() / "lwa4.xml"))
    assert m.nexclude == reference.nexclude
    assert m.nu == reference.nu and m.key("right/home").qpos.shape == (13,)


def test_readme_states_one_minimum_mujoco_version_and_a_licence() -> None:
    """The model README names one minimum MuJoCo version, the one pyproject.toml requires, which the
    installed MuJoCo meets, and states the model's licence."""
    readme = (lwa4_dir() / "README.md").read_text(encoding="utf-8")
    found = set(re.findall(r"[Mm]inimum MuJoCo version:?\**:?\s*([0-9][0-9.x]*)", readme))
    assert len(found) == 1, found
    (minimum,) = found
    pyproject = (Path(__file__).resolve().parents[1] / "pyproject.toml").read_text(encoding="utf-8")
    assert f'"mujoco>={minimum}"' in pyproject
    installed = tuple(int(x) for x in mujoco.__version__.split(".")[:2])
    assert installed >= tuple(int(x) for x in minimum.split(".")[:2])
    assert "**Licence**" in readme and "Apache License 2.0" in readme
