"""Rigid transforms as 4x4 homogeneous matrices, and MuJoCo's wxyz quaternions.

Names spell out frames: ``T_world_hand`` is the pose of the hand frame expressed in the
world frame, so ``T_world_object @ T_object_hand == T_world_hand``. Functions accept a
single transform ``(4, 4)`` or a stack ``(..., 4, 4)`` where noted.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from graspbench.errors import InvalidPoseError

RIGID_TOL = 1e-6
"""Tolerance on ``R^T R - I`` and ``det R - 1`` for a matrix to count as a rotation."""


def make_T(R: npt.ArrayLike, p: npt.ArrayLike) -> np.ndarray:
    """Homogeneous transform(s) from rotation(s) ``(..., 3, 3)`` and translation(s) ``(..., 3)`` [m]."""
    R = np.asarray(R, dtype=float)
    p = np.asarray(p, dtype=float)
    shape = np.broadcast_shapes(R.shape[:-2], p.shape[:-1])
    T = np.zeros((*shape, 4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T


def inv_T(T: npt.ArrayLike) -> np.ndarray:
    """Inverse of rigid transform(s) ``(..., 4, 4)``."""
    T = np.asarray(T, dtype=float)
    R = T[..., :3, :3]
    p = T[..., :3, 3]
    Rt = np.swapaxes(R, -1, -2)
    return make_T(Rt, -np.einsum("...ij,...j->...i", Rt, p))


def translation(p: npt.ArrayLike) -> np.ndarray:
    """Pure translation [m]."""
    return make_T(np.eye(3), p)


def rot_x(a: float) -> np.ndarray:
    """Rotation matrix about x by ``a`` [rad]."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    """Rotation matrix about y by ``a`` [rad]."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    """Rotation matrix about z by ``a`` [rad]."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rpy_to_R(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF convention: ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)`` (fixed axes x, y, z) [rad]."""
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def quat_to_R(q_wxyz: npt.ArrayLike) -> np.ndarray:
    """Rotation matrix from a (not necessarily unit) quaternion in MuJoCo's wxyz order."""
    q = np.asarray(q_wxyz, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    R = np.empty((*q.shape[:-1], 3, 3))
    R[..., 0, 0] = 1 - 2 * (y * y + z * z)
    R[..., 0, 1] = 2 * (x * y - w * z)
    R[..., 0, 2] = 2 * (x * z + w * y)
    R[..., 1, 0] = 2 * (x * y + w * z)
    R[..., 1, 1] = 1 - 2 * (x * x + z * z)
    R[..., 1, 2] = 2 * (y * z - w * x)
    R[..., 2, 0] = 2 * (x * z - w * y)
    R[..., 2, 1] = 2 * (y * z + w * x)
    R[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def R_to_quat(R: npt.ArrayLike) -> np.ndarray:
    """Unit quaternion (wxyz, w >= 0) of a single rotation matrix ``(3, 3)``."""
    R = np.asarray(R, dtype=float)
    tr = np.trace(R)
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = np.array([0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s])
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = np.array([(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s])
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = np.array([(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s])
    else:
        s = 2.0 * np.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = np.array([(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s])
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def skew(v: npt.ArrayLike) -> np.ndarray:
    """The cross-product matrix ``[v]x`` (3, 3) of a vector (3,): ``skew(v) @ w == v × w``."""
    x, y, z = np.asarray(v, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def axis_angle_to_R(axis: npt.ArrayLike, angle: npt.ArrayLike) -> np.ndarray:
    """Rotation about a unit axis by ``angle`` [rad] (Rodrigues): (3, 3), or (n, 3, 3) for n angles."""
    K = skew(axis)
    a = np.asarray(angle, dtype=float)
    if a.ndim:
        a = a[:, None, None]
    return np.eye(3) + np.sin(a) * K + (1.0 - np.cos(a)) * (K @ K)


def R_to_rotvec(R: npt.ArrayLike) -> np.ndarray:
    """Rotation vector (3,) [rad] of a rotation matrix (robust near 0 and π)."""
    R = np.asarray(R, dtype=float)
    angle = float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-9:
        return 0.5 * w
    if np.pi - angle < 1e-6:  # axis from the symmetric part: R = 2 a a^T - I
        a = np.sqrt(np.maximum((np.diag(R) + 1.0) / 2.0, 0.0))
        i = int(np.argmax(a))
        a = (R[i] + R[:, i]) / (4.0 * a[i])
        return angle * a / np.linalg.norm(a)
    return angle * w / (2.0 * np.sin(angle))


def rotation_angle(R_a: npt.ArrayLike, R_b: npt.ArrayLike) -> float:
    """Angle [rad] of the rotation between two rotation matrices (trace(R_aᵀ R_b) = Σ R_a ∘ R_b)."""
    c = (float(np.sum(np.asarray(R_a) * np.asarray(R_b))) - 1.0) / 2.0
    return math.acos(min(1.0, max(-1.0, c)))


def validate_T(T: npt.ArrayLike, name: str = "pose") -> np.ndarray:
    """Check that ``T`` is a finite rigid transform ``(4, 4)`` or stack ``(..., 4, 4)``.

    Raises:
        InvalidPoseError: if the shape is wrong, a value is non-finite, the rotation part is
            not orthonormal with determinant +1, or the last row is not ``[0, 0, 0, 1]``.
    """
    T = np.asarray(T, dtype=float)
    if T.shape[-2:] != (4, 4):
        raise InvalidPoseError(f"{name} must have shape (4, 4) or (..., 4, 4), got {T.shape}")
    if not np.all(np.isfinite(T)):
        raise InvalidPoseError(f"{name} has non-finite entries (NaN or inf)")
    R = T[..., :3, :3]
    ortho = np.abs(np.swapaxes(R, -1, -2) @ R - np.eye(3)).max(initial=0.0)
    det = np.abs(np.linalg.det(R) - 1.0).max(initial=0.0) if R.size else 0.0
    last = np.abs(T[..., 3, :] - np.array([0.0, 0.0, 0.0, 1.0])).max(initial=0.0)
    if ortho > RIGID_TOL or det > RIGID_TOL or last > RIGID_TOL:
        raise InvalidPoseError(
            f"{name} is not a rigid transform (|R^T R - I| = {ortho:.2e}, |det R - 1| = {det:.2e}, "
            f"last row off by {last:.2e}; tolerance {RIGID_TOL:g})"
        )
    return T
