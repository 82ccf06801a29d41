"""The arm model: MJCF → joint limits, tool frame, shoulder point, FK by MuJoCo, and IK.

``load_arm("lwa4")`` compiles the robot mounted as in the default scene (without table or
objects), reads the S-R-S link lengths and the tool offset from the compiled model, and solves IK
analytically over the arm angle ψ (:mod:`graspbench.robot.ik_srs`).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import numpy.typing as npt

from graspbench import spatial
from graspbench.errors import AssetError, UnknownNameError
from graspbench.robot.ik_srs import SrsGeometry, psi_grid, srs_fk, srs_ik, within_limits

N_ARM = 7
DEFAULT_PSI_STEP = np.deg2rad(5.0)
"""Default arm-angle resolution [rad] (72 values over a full turn)."""

ARMS = ("lwa4",)


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def srs_geometry_from_model(model: mujoco.MjModel, tool_site: str = "grasp_site") -> SrsGeometry:
    """Read the S-R-S link lengths and the tool offset of a 7-joint arm from a compiled model.

    At q = 0 the joint centres of an S-R-S arm lie on one line (the base z axis). The shoulder is
    the origin of ``link2``, the elbow of ``link4``, the wrist of ``link6``.

    Raises:
        AssetError: if a body or site is missing or the chain is not an in-line S-R-S arm.
    """
    data = mujoco.MjData(model)
    try:
        ids = [model.body(n).id for n in ("base", "link2", "link4", "link6", "link7")]
        sid = model.site(tool_site).id
    except KeyError as exc:
        raise AssetError(f"arm model lacks a body/site of the S-R-S chain: {_first_line(exc)}") from exc
    data.qpos[:] = 0.0
    mujoco.mj_kinematics(model, data)
    p_base, p_s, p_e, p_w, _ = (data.xpos[i].copy() for i in ids)
    p_t = data.site_xpos[sid].copy()
    z0 = data.xmat[ids[0]].reshape(3, 3)[:, 2]
    d = [float(np.linalg.norm(b - a)) for a, b in ((p_base, p_s), (p_s, p_e), (p_e, p_w), (p_w, p_t))]
    for a, b in ((p_base, p_s), (p_base, p_e), (p_base, p_w), (p_base, p_t)):
        off = (b - a) - np.dot(b - a, z0) * z0
        if np.linalg.norm(off) > 1e-9:
            raise AssetError("arm model is not an in-line S-R-S chain at q = 0 (lateral offset found)")
    R_world_7 = data.xmat[ids[4]].reshape(3, 3)
    R_world_tool = data.site_xmat[sid].reshape(3, 3)
    return SrsGeometry(d_bs=d[0], d_se=d[1], d_ew=d[2], d_wt=d[3], R_flange_tool=R_world_7.T @ R_world_tool)


@dataclass(frozen=True)
class IkBatch:
    """IK solutions of many target poses.

    Attributes:
        q: Candidate joint vectors (P, M, 7) [rad], M = (number of ψ values) × 8.
        ok: (P, M) True where the candidate is a solution within the joint limits.
    """

    q: np.ndarray
    ok: np.ndarray


class Arm:
    """A 7-DOF S-R-S arm with a hand, mounted as in the default scene.

    Attributes:
        name: Registered arm name.
        model: MjModel of the mounted robot (no table or objects).
        joint_limits: (7, 2) lower/upper limits [rad].
        T_world_base: Pose of the base in the world [m].
        shoulder_point: World position of the shoulder (joint 1–3 intersection) [m].
        geometry: S-R-S link lengths and tool offset read from the model.
    """

    def __init__(self, name: str, model: mujoco.MjModel) -> None:
        self.name = name
        self.model = model
        self.data = mujoco.MjData(model)
        jids = [model.joint(f"joint{i}").id for i in range(1, N_ARM + 1)]
        if not np.array_equal(model.jnt_qposadr[jids], np.arange(N_ARM)):
            raise AssetError("arm joints joint1..joint7 must be the first 7 qpos entries")
        self.joint_limits = model.jnt_range[jids].copy()
        self.geometry = srs_geometry_from_model(model)
        self.grasp_site_id = model.site("grasp_site").id
        mujoco.mj_kinematics(model, self.data)
        b = model.body("base").id
        self.T_world_base = spatial.make_T(self.data.xmat[b].reshape(3, 3), self.data.xpos[b])
        self.T_base_world = spatial.inv_T(self.T_world_base)
        self.shoulder_point = self.T_world_base[:3, 3] + self.T_world_base[:3, 2] * self.geometry.d_bs

    def fk(self, q: npt.ArrayLike, site: str = "grasp_site") -> np.ndarray:
        """World pose (4, 4) of a site (default ``grasp_site``) at joint vector ``q`` (7,) [rad] by MuJoCo."""
        q = np.asarray(q, dtype=float)
        if q.shape != (N_ARM,) or not np.all(np.isfinite(q)):
            raise ValueError(f"q must be 7 finite joint values [rad], got shape {q.shape}")
        self.data.qpos[:N_ARM] = q
        mujoco.mj_kinematics(self.model, self.data)
        sid = self.grasp_site_id if site == "grasp_site" else self.model.site(site).id
        return spatial.make_T(self.data.site_xmat[sid].reshape(3, 3), self.data.site_xpos[sid])

    def fk_analytic(self, Q: npt.ArrayLike) -> np.ndarray:
        """World poses (..., 4, 4) of the tool for joint vectors (..., 7) by the closed-form chain."""
        return self.T_world_base @ srs_fk(self.geometry, Q)

    def ik_batch(self, T_world_grasp: npt.ArrayLike, psi: npt.ArrayLike) -> IkBatch:
        """All analytic IK candidates for P poses (P, 4, 4) over the arm angles ``psi``, limit-filtered."""
        T = spatial.validate_T(T_world_grasp, "T_world_grasp")
        single = T.ndim == 2
        T = T[None] if single else T.reshape(-1, 4, 4)
        q, valid = srs_ik(self.geometry, self.T_base_world @ T, psi)
        ok = valid & within_limits(q, self.joint_limits)
        return IkBatch(q=q, ok=ok)

    def ik(self, T_world_grasp: npt.ArrayLike, psi_step: float = DEFAULT_PSI_STEP) -> np.ndarray:
        """All IK solutions within the joint limits that put ``grasp_site`` at the pose.

        Args:
            T_world_grasp: Target pose (4, 4) of ``grasp_site`` in the world.
            psi_step: Arm-angle grid resolution [rad].

        Returns:
            (n, 7) joint vectors [rad]; empty (0, 7) when the pose is unreachable. No collision filter.

        Raises:
            InvalidPoseError: for a non-finite or non-rigid pose.
            ConfigError: for a non-positive ψ step.
        """
        T = spatial.validate_T(T_world_grasp, "T_world_grasp")
        if T.shape != (4, 4):
            raise ValueError(f"T_world_grasp must be one (4, 4) pose, got {T.shape}; use ik_batch for many")
        res = self.ik_batch(T, psi_grid(psi_step))
        return res.q[0][res.ok[0]]


def _mounted_model(name: str) -> mujoco.MjModel:
    from graspbench.world.scene import SceneConfig, mounted_robot_spec

    spec = mounted_robot_spec(SceneConfig())
    try:
        return spec.compile()
    except Exception as exc:
        raise AssetError(f"robot model {name!r} does not compile: {_first_line(exc)}") from exc


def load_arm(name: str = "lwa4") -> Arm:
    """The named arm, mounted as in the default scene.

    Raises:
        UnknownNameError: for an unknown arm name.
    """
    if name not in ARMS:
        raise UnknownNameError("arm", name, ARMS)
    return Arm(name, _mounted_model(name))
