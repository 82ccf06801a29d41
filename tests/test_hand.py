"""The three-finger hand: preshape for an aperture, measured aperture, servo behaviour."""

from __future__ import annotations

import warnings

import mujoco
import numpy as np
import pytest

from graspbench.errors import ConfigError, UnknownNameError
from graspbench.paths import lwa4_dir
from graspbench.robot.hand import (
    APERTURE_RANGE_M,
    HAND_JOINTS,
    aperture_of,
    closed_hand_qpos,
    hand_geometry,
    hand_qpos_for_aperture,
    open_hand_qpos,
)

APERTURES = np.linspace(*APERTURE_RANGE_M, 15)


def _posed(model: mujoco.MjModel, q_hand: np.ndarray, rng: np.random.Generator) -> mujoco.MjData:
    data = mujoco.MjData(model)
    data.qpos[:7] = rng.uniform(*model.jnt_range[:7].T)
    data.qpos[7:] = q_hand
    mujoco.mj_kinematics(model, data)
    return data


def test_hand_joints_follow_the_arm_in_qpos(model: mujoco.MjModel) -> None:
    assert len(HAND_JOINTS) == 6
    assert [model.jnt_qposadr[model.joint(n).id] for n in HAND_JOINTS] == list(range(7, 13))


def test_aperture_round_trip(model: mujoco.MjModel) -> None:
    rng = np.random.default_rng(0)
    for a in APERTURES:
        data = _posed(model, hand_qpos_for_aperture(a), rng)  # any arm pose: the measure is hand-relative
        assert aperture_of(model, data) == pytest.approx(a, abs=1e-9)


def test_opening_is_centred_on_the_approach_axis(model: mujoco.MjModel) -> None:
    rng = np.random.default_rng(1)
    for a in APERTURES:
        data = _posed(model, hand_qpos_for_aperture(a), rng)
        site = data.site("grasp_site")
        R = site.xmat.reshape(3, 3)
        fingers = 0.5 * (data.site("finger1_tip").xpos + data.site("finger2_tip").xpos)
        mid = 0.5 * (data.site("thumb_tip").xpos + fingers)
        local = R.T @ (mid - site.xpos)
        np.testing.assert_allclose(local[:2], 0.0, atol=1e-9)


def test_preshapes_are_within_limits_and_free(model: mujoco.MjModel) -> None:
    lo, hi = hand_geometry().joint_range.T
    data = mujoco.MjData(model)
    for a in APERTURES:
        q = hand_qpos_for_aperture(a)
        assert np.all((q >= lo) & (q <= hi))
        data.qpos[:] = model.key("home").qpos
        data.qpos[7:] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_collision(model, data)
        assert data.ncon == 0


def test_aperture_grows_monotonically() -> None:
    q_finger = np.array([hand_qpos_for_aperture(a)[0] for a in APERTURES])
    q_thumb = np.array([hand_qpos_for_aperture(a)[4] for a in APERTURES])
    assert np.all(np.diff(q_finger) < 0) and np.all(np.diff(q_thumb) < 0)  # opening = less flexion


def test_open_and_closed_are_the_range_ends() -> None:
    np.testing.assert_allclose(closed_hand_qpos(), hand_qpos_for_aperture(APERTURE_RANGE_M[0]))
    np.testing.assert_allclose(open_hand_qpos(), hand_qpos_for_aperture(APERTURE_RANGE_M[1]))
    assert closed_hand_qpos().shape == open_hand_qpos().shape == (6,)


@pytest.mark.parametrize("aperture", [-0.001, APERTURE_RANGE_M[1] + 0.001, float("nan"), float("inf")])
def test_out_of_range_raises(aperture: float) -> None:
    with pytest.raises(ConfigError, match="outside the valid range"):
        hand_qpos_for_aperture(aperture)


def test_servos_reach_a_preshape(model: mujoco.MjModel) -> None:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    for a in (0.03, 0.12):
        data.ctrl[7:] = hand_qpos_for_aperture(a)
        for _ in range(500):
            mujoco.mj_step(model, data)
        assert aperture_of(model, data) == pytest.approx(a, abs=2e-3)


def test_aperture_of_with_prefix_and_unknown_site() -> None:
    child = mujoco.MjSpec.from_file(str(lwa4_dir() / "lwa4.xml"))
    parent = mujoco.MjSpec()
    parent.option.integrator = child.option.integrator  # no attach conflict, nothing logged
    parent.worldbody.add_frame(pos=[0.3, 0.0, 1.0]).attach_body(child.body("base"), "left/", "")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = parent.compile()
    d = mujoco.MjData(m)
    d.qpos[7:] = hand_qpos_for_aperture(0.07)
    mujoco.mj_kinematics(m, d)
    assert aperture_of(m, d, prefix="left/") == pytest.approx(0.07, abs=1e-9)
    with pytest.raises(UnknownNameError, match="valid sites are"):
        aperture_of(m, d)
