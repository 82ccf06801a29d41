"""Property checks of graspbench.spatial on random rigid transforms (fixed seeds)."""

from __future__ import annotations

import numpy as np
import pytest

from graspbench import spatial
from graspbench.errors import InvalidPoseError

N = 500


def random_R(rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` rotation matrices (n, 3, 3), uniform over SO(3) (normalized Gaussian quaternions)."""
    q = rng.normal(size=(n, 4))
    return spatial.quat_to_R(q / np.linalg.norm(q, axis=1, keepdims=True))


def random_T(rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` rigid transforms (n, 4, 4) with translations within ±2 m."""
    return spatial.make_T(random_R(rng, n), rng.uniform(-2.0, 2.0, size=(n, 3)))


def test_compose_with_inverse_is_identity() -> None:
    rng = np.random.default_rng(0)
    T = random_T(rng, N)
    eye = np.broadcast_to(np.eye(4), T.shape)
    np.testing.assert_allclose(T @ spatial.inv_T(T), eye, atol=1e-12)
    np.testing.assert_allclose(spatial.inv_T(T) @ T, eye, atol=1e-12)
    np.testing.assert_allclose(spatial.inv_T(spatial.inv_T(T)), T, atol=1e-12)
    for i in range(20):  # a single (4, 4) transform agrees with the stacked call
        np.testing.assert_array_equal(spatial.inv_T(T[i]), spatial.inv_T(T)[i])


def test_inverse_of_a_composition_reverses_the_order() -> None:
    rng = np.random.default_rng(1)
    A, B = random_T(rng, N), random_T(rng, N)
    np.testing.assert_allclose(spatial.inv_T(A @ B), spatial.inv_T(B) @ spatial.inv_T(A), atol=1e-12)
    p = rng.uniform(-1.0, 1.0, size=(N, 3))  # frame names chain: T_a_c = T_a_b @ T_b_c
    hom = np.concatenate([p, np.ones((N, 1))], axis=1)[..., None]
    np.testing.assert_allclose((A @ (B @ hom))[:, :3, 0], ((A @ B) @ hom)[:, :3, 0], atol=1e-12)


def test_compositions_stay_rigid() -> None:
    rng = np.random.default_rng(2)
    T = random_T(rng, N)
    for _ in range(10):
        T = T @ random_T(rng, N)
    spatial.validate_T(T)


def test_quaternion_round_trip_wxyz() -> None:
    """R → q → R is exact to rounding; q → R → q returns q or −q, with w ≥ 0 and unit norm."""
    rng = np.random.default_rng(3)
    R = random_R(rng, N)
    for Ri in R:
        q = spatial.R_to_quat(Ri)
        assert q[0] >= 0.0 and np.linalg.norm(q) == pytest.approx(1.0, abs=1e-15)
        np.testing.assert_allclose(spatial.quat_to_R(q), Ri, atol=1e-12)
    q = rng.normal(size=(N, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q *= np.where(q[:, :1] < 0, -1.0, 1.0)  # the w >= 0 representative
    back = np.array([spatial.R_to_quat(Ri) for Ri in spatial.quat_to_R(q)])
    np.testing.assert_allclose(back, q, atol=1e-12)


def test_quaternion_order_is_mujocos_wxyz() -> None:
    """A turn by a about z is (cos a/2, 0, 0, sin a/2); near-180° turns (trace ≈ −1) stay exact."""
    for a in (0.3, -1.2, np.pi / 2):
        np.testing.assert_allclose(
            spatial.R_to_quat(spatial.rot_z(a)), [np.cos(a / 2), 0.0, 0.0, np.sin(a / 2)], atol=1e-15
        )
    for R in (spatial.rot_x(np.pi), spatial.rot_y(np.pi), spatial.rot_z(np.pi - 1e-9)):
        np.testing.assert_allclose(spatial.quat_to_R(spatial.R_to_quat(R)), R, atol=1e-12)
    np.testing.assert_allclose(spatial.quat_to_R([2.0, 0.0, 0.0, 0.0]), np.eye(3))  # normalized first


def test_rpy_is_urdf_fixed_axes() -> None:
    rng = np.random.default_rng(4)
    for r, p, y in rng.uniform(-np.pi, np.pi, size=(50, 3)):
        expected = spatial.rot_z(y) @ spatial.rot_y(p) @ spatial.rot_x(r)
        np.testing.assert_array_equal(spatial.rpy_to_R(r, p, y), expected)


def test_validate_T_accepts_rigid_stacks_and_returns_them() -> None:
    rng = np.random.default_rng(5)
    T = random_T(rng, 7).reshape(7, 1, 4, 4)
    np.testing.assert_array_equal(spatial.validate_T(T), T)
    np.testing.assert_array_equal(spatial.validate_T(np.eye(4)), np.eye(4))
    assert spatial.validate_T(np.zeros((0, 4, 4))).shape == (0, 4, 4)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_validate_T_rejects_non_finite_entries(bad: float) -> None:
    rng = np.random.default_rng(6)
    T = random_T(rng, 20)
    for i, j in ((0, 0), (1, 3), (2, 1)):
        U = T.copy()
        U[5, i, j] = bad
        with pytest.raises(InvalidPoseError, match="non-finite") as e:
            spatial.validate_T(U, "T_probe")
        assert "T_probe" in str(e.value) and "\n" not in str(e.value)


def test_validate_T_rejects_non_rigid_matrices() -> None:
    rng = np.random.default_rng(7)
    T = random_T(rng, 20)
    scaled = T.copy()
    scaled[3, :3, :3] *= 1.01
    sheared = T.copy()
    sheared[4, 0, 1] += 1e-3
    mirrored = T.copy()
    mirrored[5, :3, 0] *= -1.0  # orthonormal but det = -1
    projective = T.copy()
    projective[6, 3, 0] = 1e-3
    for U in (scaled, sheared, mirrored, projective):
        with pytest.raises(InvalidPoseError, match="not a rigid transform"):
            spatial.validate_T(U)
    tiny = T.copy()
    tiny[2, 0, 0] += 0.1 * spatial.RIGID_TOL  # below tolerance: still rigid
    spatial.validate_T(tiny)
    for shape in ((3, 3), (4, 3), (2, 3, 4)):
        with pytest.raises(InvalidPoseError, match="shape"):
            spatial.validate_T(np.zeros(shape))


def test_translation_and_make_T_broadcast() -> None:
    T = spatial.translation([1.0, 2.0, 3.0])
    np.testing.assert_array_equal(T[:3, 3], [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(T[:3, :3], np.eye(3))
    stack = spatial.make_T(np.eye(3), np.arange(12.0).reshape(4, 3))
    assert stack.shape == (4, 4, 4)
    np.testing.assert_array_equal(stack[:, 3], np.broadcast_to([0.0, 0.0, 0.0, 1.0], (4, 4)))


def test_axis_angle_rotvec_and_rotation_angle_agree() -> None:
    rng = np.random.default_rng(7)
    for _ in range(50):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = rng.uniform(0.0, np.pi - 1e-3)
        R = spatial.axis_angle_to_R(axis, angle)
        assert np.allclose(R.T @ R, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0)
        assert np.allclose(spatial.R_to_rotvec(R), angle * axis, atol=1e-9)
        assert np.isclose(spatial.rotation_angle(np.eye(3), R), angle, atol=1e-7)
        assert np.allclose(spatial.skew(axis) @ [1.0, 2.0, 3.0], np.cross(axis, [1.0, 2.0, 3.0]))
    stack = spatial.axis_angle_to_R([0.0, 0.0, 1.0], np.array([0.0, np.pi / 2]))
    assert stack.shape == (2, 3, 3) and np.allclose(stack[1] @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    assert np.allclose(spatial.R_to_rotvec(spatial.rot_x(np.pi)), [np.pi, 0.0, 0.0])
