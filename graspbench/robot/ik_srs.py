"""Analytic inverse kinematics of a 7-DOF S-R-S arm over the arm angle (vectorized).

The arm is a spherical shoulder (joints 1-3), a revolute elbow (joint 4) and a spherical wrist
(joints 5-7) with no lateral offsets, as the Schunk LWA4D. The forward kinematics follows the URDF
joint convention of the LWA4D: for joint ``i``, translate ``(0, 0, z_i)``, rotate by the fixed
``rpy_i`` (``R = Rz(y) Ry(p) Rx(r)``), then rotate about the local ``+z`` by ``q_i``; the tool frame
is then ``translate(0, 0, d_wt)`` and the fixed rotation ``R_flange_tool``.

The inverse kinematics is the arm-angle method of Shimizu et al. (2008), written internally in the
equivalent standard DH convention (``alpha = [-pi/2, pi/2, pi/2, -pi/2, -pi/2, pi/2, 0]``, ``a = 0``,
``theta_DH = (q1, q2, q3, -q4, q5, q6, q7)``) and mapped back to URDF joint values.

Arm angle ``psi`` [rad]: the rotation, right-handed about the shoulder→wrist unit vector ``u``, of the
arm from its reference posture. The reference posture (``psi = 0``) has DH ``theta3 = 0``: the elbow
lies in the vertical plane spanned by the base ``z`` axis and ``u`` (the plane of azimuth
``atan2(u_y, u_x)``; azimuth 0, the base x-z plane, when ``u`` is parallel to base ``z``). For the
elbow sign ``GC4 = +1`` the upper arm is tilted from ``u`` away from the base ``+z`` axis (polar angle
of the upper arm = polar angle of ``u`` + elbow offset angle), for ``GC4 = -1`` towards it.

Global configurations: the signs ``GC2, GC4, GC6`` of the DH angles ``theta2, theta4, theta6``
(``theta4 = -q4``). Solution ``j`` of a pose is ``j = 8 * k + c`` with ``k`` the index of ``psi``
and ``c = 4 * b2 + 2 * b4 + b6``, where bit ``b = 0`` means sign ``+1`` and ``b = 1`` sign ``-1``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from graspbench.errors import ConfigError
from graspbench.spatial import rpy_to_R, validate_T

REACH_TOL = 1e-10
"""Distance [m] by which the shoulder-wrist distance may exceed the reachable interval and still be
solved (clipped to the boundary); farther out the pose is unreachable."""

N_CONFIGS = 8
"""Number of global configurations (signs of theta2, theta4, theta6)."""

# LWA4D link lengths [m]: base→shoulder, shoulder→elbow, elbow→wrist, wrist centre→flange.
LWA4D_D_BS = 0.240
LWA4D_D_SE = 0.328
LWA4D_D_EW = 0.323
LWA4D_D_WF = 0.0824

_HALF_PI = 0.5 * np.pi
# Fixed rotations (rpy) of the URDF joint origins j1..j7: j2, j4, j6 share one, j3, j5, j7 the other.
_R_FIXED = (
    np.eye(3),
    rpy_to_R(-_HALF_PI, -_HALF_PI, 0.0),
    rpy_to_R(_HALF_PI, 0.0, _HALF_PI),
    rpy_to_R(-_HALF_PI, -_HALF_PI, 0.0),
    rpy_to_R(_HALF_PI, 0.0, _HALF_PI),
    rpy_to_R(-_HALF_PI, -_HALF_PI, 0.0),
    rpy_to_R(_HALF_PI, 0.0, _HALF_PI),
)


def _signed_columns(F: np.ndarray) -> tuple[tuple[int, float], ...]:
    """Column ``j`` of ``M @ F`` is ``sign_j * M[:, k_j]`` for a signed permutation ``F``."""
    out = []
    for j in range(3):
        k = int(np.argmax(np.abs(F[:, j])))
        assert abs(abs(F[k, j]) - 1.0) < 1e-12
        out.append((k, float(np.sign(F[k, j]))))
    return tuple(out)


_FIXED_COLS = tuple(_signed_columns(F) for F in _R_FIXED)


def _eye3() -> np.ndarray:
    return np.eye(3)


@dataclass(frozen=True)
class SrsGeometry:
    """Link lengths of an offset-free S-R-S arm and its tool.

    Attributes:
        d_bs: Base → shoulder (joint 2 origin) along base z [m].
        d_se: Shoulder → elbow (joint 4 origin) [m].
        d_ew: Elbow → wrist centre (joint 6 origin) [m].
        d_wt: Wrist centre → tool point along the last joint axis [m] (flange 0.0824 plus the tool
            offset; 0.2324 for the grasp point of the SDH).
        R_flange_tool: Orientation (3, 3) of the tool frame in the last-joint frame. Not part of
            equality/hash comparisons.
    """

    d_bs: float
    d_se: float
    d_ew: float
    d_wt: float
    R_flange_tool: np.ndarray = field(default_factory=_eye3, compare=False)

    def __post_init__(self) -> None:
        for name in ("d_bs", "d_se", "d_ew", "d_wt"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0.0:
                raise ConfigError(f"SrsGeometry.{name} must be a finite length >= 0 [m], got {value!r}")
        if self.d_se <= 0.0 or self.d_ew <= 0.0:
            raise ConfigError(f"SrsGeometry needs d_se > 0 and d_ew > 0, got {self.d_se!r}, {self.d_ew!r}")
        R = np.array(self.R_flange_tool, dtype=float)
        if R.shape != (3, 3) or not np.all(np.isfinite(R)):
            raise ConfigError(f"SrsGeometry.R_flange_tool must be a finite (3, 3) rotation, got {R.shape}")
        if np.abs(R.T @ R - np.eye(3)).max() > 1e-9 or abs(np.linalg.det(R) - 1.0) > 1e-9:
            raise ConfigError("SrsGeometry.R_flange_tool is not a rotation (orthonormal, det +1)")
        R.setflags(write=False)
        object.__setattr__(self, "R_flange_tool", R)

    @staticmethod
    def lwa4d(tool_offset: float = 0.0, R_flange_tool: npt.ArrayLike | None = None) -> SrsGeometry:
        """LWA4D geometry with a tool ``tool_offset`` [m] beyond the flange along its z axis."""
        R = np.eye(3) if R_flange_tool is None else np.asarray(R_flange_tool, dtype=float)
        return SrsGeometry(LWA4D_D_BS, LWA4D_D_SE, LWA4D_D_EW, LWA4D_D_WF + tool_offset, R)


def wrap_angle(a: npt.ArrayLike) -> np.ndarray:
    """Angles [rad] wrapped to ``(-pi, pi]``."""
    a = np.asarray(a, dtype=float)
    w = np.pi - np.mod(np.pi - a, 2.0 * np.pi)
    return np.where(w <= -np.pi, w + 2.0 * np.pi, w)  # np.mod may round up to 2 pi itself


def psi_grid(step: float) -> np.ndarray:
    """Arm angles ``-pi, -pi + step, ...`` below ``pi`` [rad] (``2 pi / step`` of them when whole).

    Raises:
        ConfigError: if ``step`` is not a finite positive number.
    """
    step_f = float(step)
    if not np.isfinite(step_f) or step_f <= 0.0:
        raise ConfigError(f"arm-angle step must be a finite number > 0 [rad], got {step!r}")
    n = max(1, int(np.ceil(2.0 * np.pi / step_f - 1e-9)))
    return -np.pi + step_f * np.arange(n)


def within_limits(q: npt.ArrayLike, limits: npt.ArrayLike) -> np.ndarray:
    """Mask (...,) of joint vectors ``q`` (..., 7) [rad] inside ``limits`` (7, 2) = (lower, upper).

    NaN joints count as outside.

    Raises:
        ConfigError: if ``limits`` is not (7, 2) with lower <= upper.
    """
    lim = np.asarray(limits, dtype=float)
    if lim.shape != (7, 2) or not np.all(lim[:, 0] <= lim[:, 1]):
        raise ConfigError(f"joint limits must be (7, 2) rows (lower, upper), lower <= upper; got {lim.shape}")
    q = np.asarray(q, dtype=float)
    return np.all((q >= lim[:, 0]) & (q <= lim[:, 1]), axis=-1)


def srs_fk(geom: SrsGeometry, q: npt.ArrayLike) -> np.ndarray:
    """Tool pose(s) ``T_base_tool`` (..., 4, 4) of joint vectors ``q`` (..., 7) [rad], URDF convention."""
    q = np.asarray(q, dtype=float)
    if q.shape[-1:] != (7,):
        raise ConfigError(f"joint vectors must have shape (..., 7), got {q.shape}")
    z_offsets = (0.0, geom.d_bs, 0.0, geom.d_se, 0.0, geom.d_ew, 0.0)
    c, s = np.cos(q), np.sin(q)
    batch = q.shape[:-1]
    # Columns of the running rotation, each (..., 3); the fixed rotations are signed permutations.
    cols = [np.broadcast_to(e, (*batch, 3)) for e in np.eye(3)]
    p = np.zeros((*batch, 3))
    for i in range(7):
        if z_offsets[i] != 0.0:
            p = p + z_offsets[i] * cols[2]
        cols = [sign * cols[k] for k, sign in _FIXED_COLS[i]]
        ci, si = c[..., i, None], s[..., i, None]
        cols = [ci * cols[0] + si * cols[1], ci * cols[1] - si * cols[0], cols[2]]
    R = np.stack(cols, axis=-1)
    T = np.zeros((*batch, 4, 4))
    T[..., :3, :3] = R if np.array_equal(geom.R_flange_tool, np.eye(3)) else R @ geom.R_flange_tool
    T[..., :3, 3] = p + geom.d_wt * cols[2]
    T[..., 3, 3] = 1.0
    return T


def _mm(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Batched 3x3 product written elementwise (bit-identical whatever the batch size)."""
    return (
        A[..., :, 0, None] * B[..., None, 0, :]
        + A[..., :, 1, None] * B[..., None, 1, :]
        + A[..., :, 2, None] * B[..., None, 2, :]
    )


def _unit_or_x(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Angle ``atan2(y, x)`` and its cosine/sine, (0, 1, 0) where ``(x, y)`` vanishes."""
    h = np.sqrt(x * x + y * y)
    ok = h > 1e-200
    h_safe = np.where(ok, h, 1.0)
    return np.arctan2(y, x), np.where(ok, x / h_safe, 1.0), np.where(ok, y / h_safe, 0.0)


def _reference_R03(u: np.ndarray, phi_signed: np.ndarray) -> np.ndarray:
    """DH ``R03`` (..., 3, 3) of the reference posture (theta3 = 0) for shoulder→wrist direction(s)
    ``u`` (..., 3) and signed shoulder angle(s) ``GC4 * phi`` (...) between ``u`` and the upper arm."""
    _, c1, s1 = _unit_or_x(u[..., 0], u[..., 1])
    polar = np.arctan2(np.sqrt(u[..., 0] ** 2 + u[..., 1] ** 2), u[..., 2])
    th2 = polar + phi_signed
    c2, s2 = np.cos(th2), np.sin(th2)
    c1, s1 = np.broadcast_to(c1, c2.shape), np.broadcast_to(s1, c2.shape)
    zero = np.zeros_like(c2)
    # R01(theta1) R12(theta2) R23(0).
    return np.stack(
        [
            np.stack([c1 * c2, c1 * s2, s1], -1),
            np.stack([s1 * c2, s1 * s2, -c1], -1),
            np.stack([-s2, c2, zero], -1),
        ],
        -2,
    )


def _r34(th4: np.ndarray) -> np.ndarray:
    """DH ``R34`` (..., 3, 3) of elbow angle(s) ``theta4`` (...) [rad]."""
    c4, s4 = np.cos(th4), np.sin(th4)
    zero = np.zeros_like(c4)
    return np.stack(
        [
            np.stack([c4, zero, -s4], -1),
            np.stack([s4, zero, c4], -1),
            np.stack([zero, np.full_like(c4, -1.0), zero], -1),
        ],
        -2,
    )


def _shoulder_phi(a: float, b: float, th4_abs: np.ndarray) -> np.ndarray:
    """Angle [rad] at the shoulder between the upper arm and the shoulder→wrist line."""
    return np.arctan2(b * np.sin(th4_abs), a + b * np.cos(th4_abs))


def srs_ik(
    geom: SrsGeometry, T_base_tool: npt.ArrayLike, psi: npt.ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """All IK solutions of tool poses over arm angles and the 8 global configurations.

    Args:
        geom: Arm and tool geometry.
        T_base_tool: Target tool pose(s) in the base frame, (P, 4, 4) or (4, 4).
        psi: Arm angles (K,) [rad] (see the module docstring for psi = 0).

    Returns:
        ``(q, valid)``: URDF joint vectors (P, K*8, 7) [rad] wrapped to ``(-pi, pi]`` (NaN where
        invalid), solution ``8 * k + c`` for ``psi[k]`` and configuration ``c``; and the mask (P, K*8)
        of solutions that exist (False where the wrist centre is out of the elbow's reach, beyond
        ``REACH_TOL``, or at the shoulder). Joint limits are not applied. A single (4, 4) pose gives
        P = 1. Singular postures (sin q2 = 0, sin q6 = 0, stretched elbow, wrist on the base z axis
        through the shoulder) still give valid solutions that reproduce the pose.

    Raises:
        InvalidPoseError: if a pose is non-finite or not rigid.
        ConfigError: if ``psi`` is not a finite 1-D array.
    """
    T = validate_T(T_base_tool, "T_base_tool")
    if T.ndim == 2:
        T = T[None]
    if T.ndim != 3:
        raise ConfigError(f"T_base_tool must be (4, 4) or (P, 4, 4), got {T.shape}")
    psi_a = np.asarray(psi, dtype=float)
    if psi_a.ndim == 0:
        psi_a = psi_a[None]
    if psi_a.ndim != 1 or not np.all(np.isfinite(psi_a)):
        raise ConfigError(f"psi must be a finite 1-D array of arm angles [rad], got shape {psi_a.shape}")
    n_pose, n_psi = T.shape[0], psi_a.shape[0]
    a, b = geom.d_se, geom.d_ew

    # Wrist centre and shoulder→wrist geometry (P,).
    R07 = _mm(T[:, :3, :3], np.broadcast_to(geom.R_flange_tool.T, (n_pose, 3, 3)))
    x_sw = T[:, :3, 3] - geom.d_wt * R07[:, :, 2]
    x_sw[:, 2] -= geom.d_bs
    L = np.sqrt(np.sum(x_sw * x_sw, axis=-1))
    reach_out = (a + b) - L  # >= 0 inside
    reach_in = L - abs(a - b)  # >= 0 inside
    reachable = (reach_out >= -REACH_TOL) & (reach_in >= -REACH_TOL) & (L > 1e-9)
    L_safe = np.where(L > 1e-9, L, 1.0)
    u = x_sw / L_safe[:, None]
    # Elbow angle |theta4| by the half-angle form (well conditioned at the stretched elbow).
    t_out = np.maximum(reach_out, 0.0) * ((a + b) + L)
    t_in = np.maximum(reach_in, 0.0) * (L + abs(a - b))
    th4 = 2.0 * np.arctan2(np.sqrt(t_out), np.sqrt(t_in))
    # Angle at the shoulder between u and the upper arm.
    phi = _shoulder_phi(a, b, th4)

    # Reference posture (theta3 = 0) for both elbow signs: (P, 2).
    g = np.array([1.0, -1.0])
    th4g = g * th4[:, None]
    R03v = _reference_R03(u[:, None, :], g * phi[:, None])
    R04v = _mm(R03v, _r34(th4g))
    # Rotation about u by psi: Rot = sin(psi) [u]x + cos(psi) (I - u u^T) + u u^T.
    ux, uy, uz = u[:, 0], u[:, 1], u[:, 2]
    zp = np.zeros(n_pose)
    U = np.stack([np.stack([zp, -uz, uy], -1), np.stack([uz, zp, -ux], -1), np.stack([-uy, ux, zp], -1)], -2)
    UU = u[:, :, None] * u[:, None, :]
    IUU = np.eye(3) - UU
    U2, UU2, IUU2 = (np.broadcast_to(M[:, None], (n_pose, 2, 3, 3)) for M in (U, UU, IUU))
    # R03 = As sin + Bs cos + Cs;  R47 = R04^T R07 = Aw sin + Bw cos + Cw.
    As, Bs, Cs = _mm(U2, R03v), _mm(IUU2, R03v), _mm(UU2, R03v)
    R04vT = np.swapaxes(R04v, -1, -2)
    R07_2 = np.broadcast_to(R07[:, None], (n_pose, 2, 3, 3))
    Aw = -_mm(R04vT, _mm(U2, R07_2))
    Bw = _mm(R04vT, _mm(IUU2, R07_2))
    Cw = _mm(R04vT, _mm(UU2, R07_2))

    sp, cp = np.sin(psi_a), np.cos(psi_a)

    def comb(A: np.ndarray, B: np.ndarray, C: np.ndarray, i: int, j: int) -> np.ndarray:
        return A[:, :, i, j, None] * sp + B[:, :, i, j, None] * cp + C[:, :, i, j, None]  # (P, 2, K)

    # Shoulder angles (GC2 = +1) from R03.
    r01, r11, r21 = comb(As, Bs, Cs, 0, 1), comb(As, Bs, Cs, 1, 1), comb(As, Bs, Cs, 2, 1)
    q1, c1k, s1k = _unit_or_x(r01, r11)
    q2 = np.arctan2(np.sqrt(r01 * r01 + r11 * r11), r21)
    # theta3 from row 2 of R13 = R01(theta1)^T R03 = (s3, 0, -c3): valid also where sin(theta2) = 0.
    r00, r10 = comb(As, Bs, Cs, 0, 0), comb(As, Bs, Cs, 1, 0)
    r02, r12 = comb(As, Bs, Cs, 0, 2), comb(As, Bs, Cs, 1, 2)
    q3 = np.arctan2(c1k * r10 - s1k * r00, s1k * r02 - c1k * r12)
    # Wrist angles (GC6 = +1) from R47.
    w02, w12, w22 = comb(Aw, Bw, Cw, 0, 2), comb(Aw, Bw, Cw, 1, 2), comb(Aw, Bw, Cw, 2, 2)
    q5, c5k, s5k = _unit_or_x(w02, w12)
    q6 = np.arctan2(np.sqrt(w02 * w02 + w12 * w12), w22)
    # theta7 from row 2 of R57 = R45(theta5)^T R47 = (s7, c7, 0): valid also where sin(theta6) = 0.
    w00, w10 = comb(Aw, Bw, Cw, 0, 0), comb(Aw, Bw, Cw, 1, 0)
    w01, w11 = comb(Aw, Bw, Cw, 0, 1), comb(Aw, Bw, Cw, 1, 1)
    q7 = np.arctan2(c5k * w10 - s5k * w00, c5k * w11 - s5k * w01)

    # Assemble (P, K, GC2, GC4, GC6, 7); GC2 = -1 is (q1 + pi, -q2, q3 + pi), GC6 = -1 likewise.
    # atan2 gives [-pi, pi] and q2, q6, |theta4| lie in [0, pi]: wrap to (-pi, pi] case by case.
    def t(x: np.ndarray) -> np.ndarray:  # (P, GC4, K) -> (P, K, 1, GC4, 1)
        return np.swapaxes(x, 1, 2)[:, :, None, :, None]

    def pos(x: np.ndarray) -> np.ndarray:  # [-pi, pi] -> (-pi, pi]
        return np.where(x <= -np.pi, np.pi, x)

    def flip(x: np.ndarray) -> np.ndarray:  # x + pi, for x in [-pi, pi] (tiny x > 0 rounds to -pi)
        return np.where(x > 0.0, np.where(x - np.pi <= -np.pi, np.pi, x - np.pi), x + np.pi)

    def neg(x: np.ndarray) -> np.ndarray:  # -x, for x in [0, pi]
        return np.where(x >= np.pi, np.pi, -x)

    out = np.empty((n_pose, n_psi, 2, 2, 2, 7))
    q1t, q2t, q3t, q5t, q6t, q7t = t(q1), t(q2), t(q3), t(q5), t(q6), t(q7)
    out[:, :, 0:1, :, :, 0] = pos(q1t)
    out[:, :, 1:2, :, :, 0] = flip(q1t)
    out[:, :, 0:1, :, :, 1] = q2t
    out[:, :, 1:2, :, :, 1] = neg(q2t)
    out[:, :, 0:1, :, :, 2] = pos(q3t)
    out[:, :, 1:2, :, :, 2] = flip(q3t)
    out[..., 3] = pos(-th4g)[:, None, None, :, None]  # URDF q4 = -theta4
    out[:, :, :, :, 0:1, 4] = pos(q5t)
    out[:, :, :, :, 1:2, 4] = flip(q5t)
    out[:, :, :, :, 0:1, 5] = q6t
    out[:, :, :, :, 1:2, 5] = neg(q6t)
    out[:, :, :, :, 0:1, 6] = pos(q7t)
    out[:, :, :, :, 1:2, 6] = flip(q7t)
    q = out.reshape(n_pose, n_psi * N_CONFIGS, 7)
    finite = np.isfinite(q1 + q2 + q3 + q5 + q6 + q7) & reachable[:, None, None]  # (P, GC4, K)
    valid = np.broadcast_to(t(finite), out.shape[:-1]).reshape(n_pose, n_psi * N_CONFIGS)
    if not valid.all():
        q[~valid] = np.nan
    return q, valid


def arm_angle(geom: SrsGeometry, q: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Arm angle and global configuration of joint vectors, the inverse of the ``srs_ik`` indexing.

    ``srs_ik(geom, srs_fk(geom, q), [psi])`` contains ``q`` as solution ``config`` (up to rounding and
    angle wrapping). A zero sign angle (theta2, theta4 or theta6 exactly 0) counts as sign ``+1``.

    Args:
        geom: Arm geometry.
        q: URDF joint vectors (..., 7) [rad].

    Returns:
        ``(psi, config)``: arm angles (...) [rad] in ``(-pi, pi]`` and configuration indices (...)
        in 0..7 (``4 * b2 + 2 * b4 + b6``, bit 1 for a negative DH angle).
    """
    q = np.asarray(q, dtype=float)
    if q.shape[-1:] != (7,):
        raise ConfigError(f"joint vectors must have shape (..., 7), got {q.shape}")
    th = wrap_angle(q)
    th4 = -th[..., 3]
    c1, s1, c2, s2 = np.cos(th[..., 0]), np.sin(th[..., 0]), np.cos(th[..., 1]), np.sin(th[..., 1])
    c3, s3 = np.cos(th[..., 2]), np.sin(th[..., 2])
    # DH R03 = R01 R12 R23.
    R03 = np.stack(
        [
            np.stack([c1 * c2 * c3 - s1 * s3, c1 * s2, c1 * c2 * s3 + s1 * c3], -1),
            np.stack([s1 * c2 * c3 + c1 * s3, s1 * s2, s1 * c2 * s3 - c1 * c3], -1),
            np.stack([-s2 * c3, c2, -s2 * s3], -1),
        ],
        -2,
    )
    x_sw = geom.d_se * R03[..., :, 1] + geom.d_ew * (-np.sin(th4)[..., None] * R03[..., :, 0])
    x_sw = x_sw + geom.d_ew * np.cos(th4)[..., None] * R03[..., :, 1]
    u = x_sw / np.linalg.norm(x_sw, axis=-1, keepdims=True)
    sign4 = np.where(th4 < 0.0, -1.0, 1.0)
    R03v = _reference_R03(u, sign4 * _shoulder_phi(geom.d_se, geom.d_ew, np.abs(th4)))
    M = _mm(R03, np.swapaxes(R03v, -1, -2))  # rotation about u by psi
    sin_psi = 0.5 * (
        u[..., 0] * (M[..., 2, 1] - M[..., 1, 2])
        + u[..., 1] * (M[..., 0, 2] - M[..., 2, 0])
        + u[..., 2] * (M[..., 1, 0] - M[..., 0, 1])
    )
    cos_psi = 0.5 * (M[..., 0, 0] + M[..., 1, 1] + M[..., 2, 2] - 1.0)
    psi = wrap_angle(np.arctan2(sin_psi, cos_psi))
    config = 4 * (th[..., 1] < 0.0) + 2 * (th4 < 0.0) + (th[..., 5] < 0.0)
    return psi, config.astype(np.int64)
