"""The arm model: MJCF → joint limits, tool frame, shoulder point, FK by MuJoCo, and IK.

``load_arm("lwa4")`` compiles the robot alone (no table or objects) with its ``base`` body at a
mounting pose (by default the right arm of the workcell's torso, :data:`DEFAULT_MOUNT_POS` and
:data:`DEFAULT_MOUNT_RPY`), reads the S-R-S link lengths and the tool offset from the compiled
model, and solves IK analytically over the arm angle ψ (:mod:`graspbench.robot.ik_srs`).

The world builds its scenes on :func:`robot_spec`, the same mounted robot description, so the arm
and every scene share one kinematic model; this package never imports :mod:`graspbench.world`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import numpy.typing as npt

from graspbench import spatial
from graspbench.errors import AssetError, InvalidPoseError, UnknownNameError
from graspbench.paths import iiwa14_dir, lwa4_dir
from graspbench.robot.ik_srs import SrsGeometry, psi_grid, srs_fk, srs_ik, within_limits

N_ARM = 7
"""Arm joints ``joint1..joint7``: the first 7 entries of qpos in every model holding the arm."""

DEFAULT_PSI_STEP = np.deg2rad(5.0)
"""Default arm-angle resolution [rad] (72 values over a full turn)."""

ARMS = ("lwa4", "iiwa14")
"""Registered arm names: the Schunk LWA4 and the KUKA LBR iiwa 14 R820, both with the same hand."""

DEFAULT_MOUNT_POS: tuple[float, float, float] = (0.0, -0.10, 1.02)
"""Position [m] of the arm's ``base`` body in the world: the paper's right arm on the torso."""

DEFAULT_MOUNT_RPY: tuple[float, float, float] = (-np.pi / 2, 0.0, np.pi)
"""Orientation of ``base`` (URDF roll, pitch, yaw) [rad]: joint 1 points along -y (sideways)."""


def mount_pose(
    pos: Sequence[float] = DEFAULT_MOUNT_POS, rpy: Sequence[float] = DEFAULT_MOUNT_RPY
) -> np.ndarray:
    """Pose ``T_world_base`` (4, 4) of the arm's base from a position [m] and URDF roll-pitch-yaw [rad]."""
    return spatial.make_T(spatial.rpy_to_R(*rpy), pos)


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def _mjcf_path(name: str) -> Path:
    if name not in ARMS:
        raise UnknownNameError("arm", name, ARMS)
    return iiwa14_dir() / "iiwa14.xml" if name == "iiwa14" else lwa4_dir() / "lwa4.xml"


def robot_spec(name: str = "lwa4", T_world_base: npt.ArrayLike | None = None) -> mujoco.MjSpec:
    """The robot's MjSpec (arm and hand, nothing else) with its ``base`` body at a mounting pose.

    Scenes are built by adding the workcell to this spec, so they keep the robot's options
    (integrator, timestep), defaults, exclusions and keyframe as they are in its MJCF.

    Args:
        name: Registered arm name (see :data:`ARMS`).
        T_world_base: Pose (4, 4) of ``base`` in the world [m]; :func:`mount_pose` () if omitted.

    Raises:
        UnknownNameError: for an unknown arm name.
        AssetError: if the MJCF file is missing, malformed or has no ``base`` body.
        InvalidPoseError: for a non-finite or non-rigid mounting pose.
    """
    path = _mjcf_path(name)
    T = spatial.validate_T(mount_pose() if T_world_base is None else T_world_base, "T_world_base")
    if T.shape != (4, 4):
        raise InvalidPoseError(f"T_world_base must be one (4, 4) pose, got shape {T.shape}")
    if not path.is_file():
        raise AssetError(f"robot model not found: {path}")
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # MuJoCo raises ValueError with a multi-line parser message.
        raise AssetError(f"malformed robot MJCF {path}: {_first_line(exc)}") from exc
    base = spec.body("base")
    if base is None:
        raise AssetError(f"robot model {path} has no body named 'base'")
    base.pos = list(T[:3, 3])
    base.quat = list(spatial.R_to_quat(T[:3, :3]))
    return spec


def arm_joint_ids(model: mujoco.MjModel) -> np.ndarray:
    """Ids of the joints ``joint1..joint7`` in a compiled model holding the arm.

    Raises:
        AssetError: if a joint is missing or the joints are not the first 7 qpos entries.
    """
    try:
        jids = np.array([model.joint(f"joint{i}").id for i in range(1, N_ARM + 1)])
    except KeyError as exc:
        raise AssetError(f"model lacks an arm joint: {_first_line(exc)}") from exc
    if not np.array_equal(model.jnt_qposadr[jids], np.arange(N_ARM)):
        raise AssetError("arm joints joint1..joint7 must be the first 7 qpos entries")
    return jids


def shoulder_point(T_world_base: np.ndarray, geometry: SrsGeometry) -> np.ndarray:
    """World position [m] of the shoulder (joint 1–3 intersection), ``d_bs`` up the base z axis."""
    return T_world_base[:3, 3] + T_world_base[:3, 2] * geometry.d_bs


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
    """A 7-DOF S-R-S arm with a hand, at a mounting pose.

    Args:
        name: Registered arm name.
        model: A compiled model holding the arm (``joint1..joint7`` first in qpos, bodies
            ``base``, ``link2``, ``link4``, ``link6``, ``link7``, site ``grasp_site``); usually the
            robot alone from :func:`robot_spec`.

    Attributes:
        name: Registered arm name.
        model: The MjModel it was built from.
        joint_limits: (7, 2) lower/upper limits [rad].
        T_world_base: Pose of the base in the world [m].
        shoulder_point: World position of the shoulder (joint 1–3 intersection) [m].
        geometry: S-R-S link lengths and tool offset read from the model.
    """

    def __init__(self, name: str, model: mujoco.MjModel) -> None:
        self.name = name
        self.model = model
        self.data = mujoco.MjData(model)
        self.joint_limits = model.jnt_range[arm_joint_ids(model)].copy()
        self.geometry = srs_geometry_from_model(model)
        self.grasp_site_id = model.site("grasp_site").id
        mujoco.mj_kinematics(model, self.data)
        b = model.body("base").id
        self.T_world_base = spatial.make_T(self.data.xmat[b].reshape(3, 3), self.data.xpos[b])
        self.T_base_world = spatial.inv_T(self.T_world_base)
        self.shoulder_point = shoulder_point(self.T_world_base, self.geometry)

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


def load_arm(name: str = "lwa4", T_world_base: npt.ArrayLike | None = None) -> Arm:
    """The named arm, compiled alone with its base at ``T_world_base``.

    Args:
        name: Registered arm name (see :data:`ARMS`).
        T_world_base: Pose (4, 4) of the base in the world [m]; the default mount
            (:func:`mount_pose` ()) if omitted. Pass the scene's ``T_world_base`` when it differs.

    Raises:
        UnknownNameError: for an unknown arm name.
        AssetError: if the robot model is missing or does not compile.
    """
    spec = robot_spec(name, T_world_base)
    try:
        model = spec.compile()
    except Exception as exc:
        raise AssetError(f"robot model {name!r} does not compile: {_first_line(exc)}") from exc
    return Arm(name, model)
