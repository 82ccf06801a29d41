"""Helpers shared by the arm tests: random in-limit configurations and MuJoCo's forward kinematics."""

from __future__ import annotations

import mujoco
import numpy as np

from graspbench.robot.arm import Arm


def random_q(arm: Arm, rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` joint vectors (n, 7) [rad] drawn uniformly within the arm's limits."""
    lim = arm.joint_limits
    return rng.uniform(lim[:, 0], lim[:, 1], size=(n, 7))


def mujoco_fk(arm: Arm, Q: np.ndarray, site: str = "grasp_site") -> np.ndarray:
    """World poses (n, 4, 4) of a site at joint vectors (n, 7) by mj_kinematics on a fresh MjData."""
    m = arm.model
    d = mujoco.MjData(m)
    sid = m.site(site).id
    T = np.zeros((Q.shape[0], 4, 4))
    T[:, 3, 3] = 1.0
    for i, q in enumerate(Q):
        d.qpos[:7] = q
        mujoco.mj_kinematics(m, d)
        T[i, :3, 3] = d.site_xpos[sid]
        T[i, :3, :3] = d.site_xmat[sid].reshape(3, 3)
    return T
