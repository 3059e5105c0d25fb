"""Kinematics (eq. 16 and Omega) against independent computations."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from hexa_gym.kinematics import (
    euler_from_rotation,
    euler_rate_matrix,
    euler_rate_matrix_dot,
    euler_rates_from_body_rates,
    rot_x,
    rot_y,
    rot_z,
    rotation_matrix,
    skew,
    wrap_angle,
)

RNG = np.random.default_rng(7)
ETAS = [np.zeros(3), np.array([0.1, -0.2, 0.3]), *RNG.uniform([-1.2, -1.2, -3.0], [1.2, 1.2, 3.0], (4, 3))]


@pytest.mark.parametrize("eta", ETAS, ids=lambda e: np.array2string(e, precision=2))
def test_rotation_is_orthonormal_and_zyx(eta: np.ndarray) -> None:
    R = rotation_matrix(eta)
    assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    assert_allclose(R, rot_z(eta[2]) @ rot_y(eta[1]) @ rot_x(eta[0]), atol=1e-12)
    assert_allclose(euler_from_rotation(R), eta, atol=1e-10)


@pytest.mark.parametrize("eta", ETAS, ids=lambda e: np.array2string(e, precision=2))
def test_omega_maps_euler_rates_to_body_rates(eta: np.ndarray) -> None:
    """Body rates from R^T R_dot (finite differences) equal Omega(eta) eta_dot."""
    eta_dot = np.array([0.3, -0.5, 0.7])
    h = 1e-6
    R_dot = (rotation_matrix(eta + h * eta_dot) - rotation_matrix(eta - h * eta_dot)) / (2 * h)
    W = rotation_matrix(eta).T @ R_dot
    w = np.array([W[2, 1], W[0, 2], W[1, 0]])
    assert_allclose(euler_rate_matrix(eta) @ eta_dot, w, atol=1e-8)
    assert_allclose(euler_rates_from_body_rates(eta, w), eta_dot, atol=1e-7)


@pytest.mark.parametrize("eta", ETAS, ids=lambda e: np.array2string(e, precision=2))
def test_omega_dot_matches_finite_difference(eta: np.ndarray) -> None:
    eta_dot = np.array([-0.4, 0.6, 0.2])
    h = 1e-6
    num = (euler_rate_matrix(eta + h * eta_dot) - euler_rate_matrix(eta - h * eta_dot)) / (2 * h)
    assert_allclose(euler_rate_matrix_dot(eta, eta_dot), num, atol=1e-8)


def test_skew_and_wrap() -> None:
    v, w = np.array([1.0, -2.0, 0.5]), np.array([0.3, 0.1, -0.7])
    assert_allclose(skew(v) @ w, np.cross(v, w))
    assert_allclose(wrap_angle([np.pi + 0.1, -np.pi - 0.1, 0.2]), [-np.pi + 0.1, np.pi - 0.1, 0.2], atol=1e-12)


def test_component_kernels_serve_one_state_and_a_batch_alike():
    """Floats (one vehicle) and (N,) arrays (a batch) give the same numbers from the one formula."""
    from hexa_gym.kinematics import (
        body_rates_from_euler_rates,
        euler_from_matrix,
        euler_rates_from_body_components,
        matrix_from_quaternion,
        quaternion_from_euler,
    )

    etas = np.array(ETAS).T  # (3, N)
    rates = RNG.uniform(-1, 1, etas.shape)
    q_batch = quaternion_from_euler(*etas)
    R_batch = matrix_from_quaternion(q_batch)
    eul_batch = euler_from_matrix(R_batch)
    body_batch = body_rates_from_euler_rates(etas[0], etas[1], *rates)
    back_batch = euler_rates_from_body_components(etas[0], etas[1], *body_batch)
    for i, eta in enumerate(ETAS):
        q = quaternion_from_euler(*eta.tolist())
        assert_allclose(np.array(R_batch)[:, i], matrix_from_quaternion(q), atol=1e-14)
        assert_allclose(np.array(matrix_from_quaternion(q)).reshape(3, 3), rotation_matrix(eta), atol=1e-12)
        assert_allclose(np.array(eul_batch)[:, i], eta, atol=1e-10)
        assert_allclose(np.array(body_batch)[:, i], euler_rate_matrix(eta) @ rates[:, i], atol=1e-12)
        assert_allclose(np.array(back_batch)[:, i], rates[:, i], atol=1e-10)


def test_quaternion_from_euler_matches_pybullet():
    import pybullet as p

    from hexa_gym.kinematics import quaternion_from_euler

    for eta in ETAS:
        assert_allclose(quaternion_from_euler(*eta.tolist()), p.getQuaternionFromEuler(eta.tolist()), atol=1e-12)


@pytest.mark.parametrize("rates", [(3.0, -5.0, 8.0), (1e-5, 2e-5, -1e-5)])
def test_integrate_quaternion_is_the_exact_rotation(rates):
    """q exp(omega dt / 2) equals R(q) expm([omega]_x dt) (Rodrigues), for large and tiny rates."""
    from hexa_gym.kinematics import integrate_quaternion, matrix_from_quaternion, quaternion_from_euler
    from hexa_gym.linalg import expm

    q0 = quaternion_from_euler(0.3, -0.2, 1.0)
    dt = 0.01
    q1 = integrate_quaternion(q0, *rates, dt)
    R0 = np.array(matrix_from_quaternion(q0)).reshape(3, 3)
    R1 = np.array(matrix_from_quaternion(q1)).reshape(3, 3)
    assert_allclose(R1, R0 @ expm(skew(rates) * dt), atol=1e-12)


def test_rotate_and_rotate_back_are_R_and_R_transpose():
    from hexa_gym.kinematics import matrix_from_quaternion, quaternion_from_euler, rotate, rotate_back

    v = np.array([0.3, -1.2, 2.0])
    for eta in ETAS:
        r = matrix_from_quaternion(quaternion_from_euler(*eta.tolist()))
        assert_allclose(rotate(r, *v), rotation_matrix(eta) @ v, atol=1e-12)
        assert_allclose(rotate_back(r, *v), rotation_matrix(eta).T @ v, atol=1e-12)
