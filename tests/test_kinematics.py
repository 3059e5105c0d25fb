"""Kinematics (eq. 16 and Omega) against independent computations."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from hexa_gym.model.kinematics import (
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
    from hexa_gym.model.kinematics import (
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

    from hexa_gym.model.kinematics import quaternion_from_euler

    for eta in ETAS:
        assert_allclose(quaternion_from_euler(*eta.tolist()), p.getQuaternionFromEuler(eta.tolist()), atol=1e-12)


@pytest.mark.parametrize("rates", [(3.0, -5.0, 8.0), (1e-5, 2e-5, -1e-5)])
def test_integrate_quaternion_is_the_exact_rotation(rates):
    """q exp(omega dt / 2) equals R(q) expm([omega]_x dt) (Rodrigues), for large and tiny rates."""
    from hexa_gym.model.kinematics import integrate_quaternion, matrix_from_quaternion, quaternion_from_euler
    from hexa_gym.model.linalg import expm

    q0 = quaternion_from_euler(0.3, -0.2, 1.0)
    dt = 0.01
    q1 = integrate_quaternion(q0, *rates, dt)
    R0 = np.array(matrix_from_quaternion(q0)).reshape(3, 3)
    R1 = np.array(matrix_from_quaternion(q1)).reshape(3, 3)
    assert_allclose(R1, R0 @ expm(skew(rates) * dt), atol=1e-12)


def test_rotate_and_rotate_back_are_R_and_R_transpose():
    from hexa_gym.model.kinematics import matrix_from_quaternion, quaternion_from_euler, rotate, rotate_back

    v = np.array([0.3, -1.2, 2.0])
    for eta in ETAS:
        r = matrix_from_quaternion(quaternion_from_euler(*eta.tolist()))
        assert_allclose(rotate(r, *v), rotation_matrix(eta) @ v, atol=1e-12)
        assert_allclose(rotate_back(r, *v), rotation_matrix(eta).T @ v, atol=1e-12)


def _omega_by_finite_differences(eta: np.ndarray, eta_dot: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Body rates ``vee(R^T R_dot)`` with ``R = R_z R_y R_x`` (eq. 16) built from the elementary rotations."""

    def R(e: np.ndarray) -> np.ndarray:
        return rot_z(e[2]) @ rot_y(e[1]) @ rot_x(e[0])

    W = R(eta).T @ (R(eta + h * eta_dot) - R(eta - h * eta_dot)) / (2 * h)
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


def test_euler_kernels_match_independent_references_for_floats_and_batches():
    """R_b entries, Omega, Omega^-1 and Omega_dot from :func:`euler_sincos`, as floats and as (N,) arrays.

    References: ``R_z(psi) R_y(theta) R_x(phi)`` from the elementary rotations, the body rates ``vee(R^T R_dot)``
    by central differences, and ``d/dt Omega`` by central differences of ``Omega``.
    """
    from hexa_gym.model.kinematics import (
        euler_sincos,
        matrix_from_euler,
        matrix_from_sincos,
        omega_dot_times,
        omega_solve,
        omega_times,
    )

    rng = np.random.default_rng(21)
    n = 40
    eta = rng.uniform([-1.3, -1.3, -np.pi], [1.3, 1.3, np.pi], (n, 3))
    eta_dot = rng.normal(0.0, 2.0, (n, 3))
    v = rng.normal(0.0, 3.0, (n, 3))
    sc_b = euler_sincos(*eta.T)
    r_b = np.array(matrix_from_sincos(sc_b))  # (9, n)
    w_b = np.array(omega_times(sc_b, *eta_dot.T))
    back_b = np.array(omega_solve(sc_b, *v.T))
    wdot_b = np.array(omega_dot_times(sc_b, eta_dot[:, 0], eta_dot[:, 1], *v.T))
    h = 1e-6
    for i in range(n):
        e, ed = eta[i], eta_dot[i]
        sc = euler_sincos(*e.tolist())
        assert all(type(c) is float for c in sc)  # the one-state path stays in plain floats
        r = matrix_from_sincos(sc)
        assert_allclose(np.reshape(r, (3, 3)), rot_z(e[2]) @ rot_y(e[1]) @ rot_x(e[0]), atol=1e-14)
        assert_allclose(matrix_from_euler(*e.tolist()), r, atol=0.0)
        assert_allclose(r_b[:, i], r, atol=1e-15)
        w = omega_times(sc, *ed.tolist())
        assert_allclose(w, _omega_by_finite_differences(e, ed), atol=1e-7)
        assert_allclose(w_b[:, i], w, atol=1e-14)
        assert_allclose(omega_times(sc, *omega_solve(sc, *v[i].tolist())), v[i], atol=1e-11)
        assert_allclose(back_b[:, i], omega_solve(sc, *v[i].tolist()), rtol=1e-14, atol=1e-14)
        sc_p, sc_m = euler_sincos(*(e + h * ed).tolist()), euler_sincos(*(e - h * ed).tolist())
        num = (np.array(omega_times(sc_p, *v[i])) - np.array(omega_times(sc_m, *v[i]))) / (2 * h)
        assert_allclose(omega_dot_times(sc, ed[0], ed[1], *v[i].tolist()), num, atol=1e-7)
        assert_allclose(wdot_b[:, i], omega_dot_times(sc, ed[0], ed[1], *v[i].tolist()), atol=1e-14)


def test_omega_solve_stays_finite_at_gimbal_lock():
    """At theta = pi/2 the floor on |cos(theta)| keeps Omega^-1 finite, for a float and for an array."""
    from hexa_gym.model.kinematics import COS_THETA_FLOOR, euler_sincos, omega_solve

    sc = euler_sincos(0.2, np.pi / 2, 0.0)
    out = omega_solve(sc, 0.1, 0.2, 0.3)
    assert np.isfinite(out).all()
    assert abs(out[2]) <= (0.2 + 0.3) / COS_THETA_FLOOR
    out_b = omega_solve(euler_sincos(np.array([0.2, 0.2]), np.array([np.pi / 2, 0.0]), np.zeros(2)), 0.1, 0.2, 0.3)
    assert np.isfinite(np.array(out_b)).all()
    assert_allclose(np.array(out_b)[:, 0], out, rtol=1e-12)
