"""Dynamics of eqs. 17-20 against independent computations (Newton-Euler, numerical derivatives)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from hexa_gym.model.dynamics import (
    coriolis_matrix,
    delta_1,
    euler_inertia_matrix,
    hover_authority,
    hover_wrench,
    input_matrix,
    input_matrix_inverse,
    lateral_acceleration_limit,
    state_derivative,
)
from hexa_gym.model.kinematics import euler_rate_matrix, rotation_matrix
from hexa_gym.model.params import HexarotorParams

P = HexarotorParams()
I_FULL = np.array([[0.03, 0.002, -0.001], [0.002, 0.05, 0.003], [-0.001, 0.003, 0.09]])
RNG = np.random.default_rng(3)
CASES = [(RNG.uniform(-1.0, 1.0, 3), RNG.uniform(-2.0, 2.0, 3)) for _ in range(5)]
IDS = [f"case{i}" for i in range(len(CASES))]


@pytest.mark.parametrize(("eta", "eta_dot"), CASES, ids=IDS)
@pytest.mark.parametrize("inertia", [P.inertia, I_FULL], ids=["diag", "full"])
def test_coriolis_against_numerical_derivative_of_m(eta, eta_dot, inertia) -> None:
    """Energy balance: eta_dot^T (M_dot - 2 C) eta_dot = 0 with M_dot from finite differences."""
    h = 1e-6
    M_dot = (euler_inertia_matrix(eta + h * eta_dot, inertia) - euler_inertia_matrix(eta - h * eta_dot, inertia)) / (
        2 * h
    )
    C = coriolis_matrix(eta, eta_dot, inertia)
    assert abs(eta_dot @ (M_dot - 2.0 * C) @ eta_dot) < 1e-7 * (1.0 + abs(eta_dot @ M_dot @ eta_dot))


@pytest.mark.parametrize(("eta", "eta_dot"), CASES, ids=IDS)
@pytest.mark.parametrize("inertia", [P.inertia, I_FULL], ids=["diag", "full"])
def test_euler_lagrange_form_equals_newton_euler(eta, eta_dot, inertia) -> None:
    """M eta_ddot + C eta_dot = Omega^T tau, with tau = I w_dot + w x I w from a numerical w_dot (docs/paper-notes.md#e7)."""
    I = np.diag(inertia) if np.ndim(inertia) == 1 else np.asarray(inertia)
    eta_ddot = np.array([0.5, -1.0, 0.3])

    def w(t: float) -> np.ndarray:
        e = eta + eta_dot * t + 0.5 * eta_ddot * t**2
        return euler_rate_matrix(e) @ (eta_dot + eta_ddot * t)

    h = 1e-6
    w0, w_dot = w(0.0), (w(h) - w(-h)) / (2 * h)
    tau = I @ w_dot + np.cross(w0, I @ w0)
    lhs = euler_inertia_matrix(eta, inertia) @ eta_ddot + coriolis_matrix(eta, eta_dot, inertia) @ eta_dot
    assert_allclose(lhs, euler_rate_matrix(eta).T @ tau, atol=1e-7)


@pytest.mark.parametrize(("eta", "eta_dot"), CASES, ids=IDS)
def test_input_matrix_and_inverse(eta, eta_dot) -> None:
    B2 = input_matrix(eta, P.mass, P.inertia)
    assert_allclose(B2 @ input_matrix_inverse(eta, P.mass, P.inertia), np.eye(6), atol=1e-12)
    assert_allclose(B2[:3, :3], rotation_matrix(eta) / P.mass)


@pytest.mark.parametrize(("eta", "eta_dot"), CASES, ids=IDS)
def test_state_derivative_is_b2_u_plus_delta1(eta, eta_dot) -> None:
    """Eq. 19: x2_dot = B2 u + delta_1 + delta_2 with delta_2 = (f/m, M^-1 Omega^T tau_ext)."""
    u = RNG.normal(0.0, 3.0, 6)
    f, t = np.array([0.5, -0.2, 0.1]), np.array([0.01, 0.02, -0.03])
    x1 = np.concatenate([[1.0, 2.0, 3.0], eta])
    x2 = np.concatenate([[0.1, 0.2, 0.3], eta_dot])
    _, x2_dot = state_derivative(x1, x2, u, P, f, t)
    B2 = input_matrix(eta, P.mass, P.inertia)
    delta_2 = B2 @ np.concatenate([rotation_matrix(eta).T @ f, t])
    assert_allclose(x2_dot, B2 @ u + delta_1(eta, eta_dot, P.mass, P.inertia, P.g) + delta_2, atol=1e-10)


def test_hover_wrench_balances_gravity() -> None:
    _, x2_dot = state_derivative(np.array([0, 0, 1, 0.1, -0.1, 0.5]), np.zeros(6), hover_wrench(P, (0.1, -0.1, 0.5)), P)
    assert_allclose(x2_dot, np.zeros(6), atol=1e-12)
    assert_allclose(
        delta_1(np.zeros(3), np.zeros(3), P.mass, P.inertia, P.g), [0, 0, -9.81, 0, 0, 0]
    )  # docs/paper-notes.md#e6


def test_authority_matches_closed_form() -> None:
    """Hover authority (docs/paper-notes.md#e8, #e11) against the allocation inverted by hand.

    Rotor k sits at zeta_k = k pi / 3 with tilt s_k alpha, s_k = (-1)^k. Per newton of thrust its
    force is (s_k sin(a) sin(zeta_k), -s_k sin(a) cos(zeta_k), cos(a)) and its moment, lever arm plus
    drag, is (P sin(zeta_k), -P cos(zeta_k), s_k Q) with P = L cos(a) + sigma sin(a) and
    Q = sigma cos(a) - L sin(a). On the six-point grid s_k sin(zeta_k) = -sin(2 zeta_k) and
    s_k cos(zeta_k) = cos(2 zeta_k), so the six rows of F are the orthogonal Fourier vectors
    sin 2z, cos 2z, 1, sin z, cos z, cos 3z, with squared norms 3, 3, 6, 3, 3, 6. Hence
    F^-1 = F^T (F F^T)^-1: column j of F^-1 is row j of F over its squared norm. Around level hover
    (thrust t_h = m g / (6 cos a) on every rotor, far below the maximum) the extra wrench along axis j
    is limited by the rotor whose thrust reaches zero first: t_h / max_k |F^-1[k, j]|. That gives
    x: 2 sqrt(3) sin(a) t_h, y: 3 sin(a) t_h, z: 6 cos(a) t_h = m g,
    roll: 2 sqrt(3) P t_h, pitch: 3 P t_h, yaw: 6 |Q| t_h.
    Default airframe: roll 2.60, pitch 2.25, yaw 1.41 N m; the weakest lateral direction (y) gives
    3 sin(a) t_h / m = g tan(a) / 2 = 1.79 m/s^2, half the g tan(a) bound.
    """
    a, sigma, L = P.alpha, P.sigma, P.arm_length
    t_h = P.mass * P.g / (6.0 * math.cos(a))
    p_arm = L * math.cos(a) + sigma * math.sin(a)
    q_arm = sigma * math.cos(a) - L * math.sin(a)
    s3 = math.sqrt(3.0)
    expected = [2 * s3 * math.sin(a) * t_h, 3 * math.sin(a) * t_h, 6 * math.cos(a) * t_h]
    expected += [2 * s3 * p_arm * t_h, 3 * p_arm * t_h, 6 * abs(q_arm) * t_h]
    assert_allclose(hover_authority(P), expected, rtol=1e-9)
    assert_allclose(expected[2], P.mass * P.g, rtol=1e-12)
    assert_allclose(min(hover_authority(P)[:2]) / P.mass, P.g * math.tan(a) / 2.0, rtol=1e-9)
    assert_allclose(lateral_acceleration_limit(P), 9.81 * math.tan(math.radians(20.0)))


def test_expm_matches_closed_forms():
    from hexa_gym.model.linalg import expm

    w, t = 3.0, 0.7  # rotation generator: exp gives the rotation matrix
    np.testing.assert_allclose(
        expm(np.array([[0.0, -w], [w, 0.0]]) * t),
        [[np.cos(w * t), -np.sin(w * t)], [np.sin(w * t), np.cos(w * t)]],
        atol=1e-13,
    )
    np.testing.assert_allclose(expm(np.diag([-50.0, 2.0])), np.diag(np.exp([-50.0, 2.0])), rtol=1e-12, atol=1e-30)
    np.testing.assert_allclose(expm(np.array([[0.0, 1.0], [0.0, 0.0]]) * 4.0), [[1.0, 4.0], [0.0, 1.0]], atol=1e-13)


def test_body_rate_newton_euler_agrees_with_the_euler_coordinate_model():
    """rigid_body_accelerations (I w_dot = tau - w x I w) and state_derivative (eq. 18, M eta_ddot + C eta_dot
    = Omega^T tau) describe the same motion: eta_ddot = Omega^-1 (w_dot - Omega_dot eta_dot)."""
    from hexa_gym.model.dynamics import rigid_body_accelerations, state_derivative
    from hexa_gym.model.kinematics import euler_rate_matrix, euler_rate_matrix_dot, rotation_matrix

    params = HexarotorParams()
    eta = np.array([0.2, -0.3, 0.7])
    eta_dot = np.array([0.5, -0.4, 1.1])
    u = np.array([0.3, -0.2, 22.0, 0.05, -0.03, 0.02])
    f_ext = np.array([0.4, 0.1, -0.3])
    x1 = np.concatenate([[0.0, 0.0, 1.0], eta])
    x2 = np.concatenate([[0.1, 0.2, 0.0], eta_dot])
    _, x2_dot = state_derivative(x1, x2, u, params, force_world=f_ext)
    Om = euler_rate_matrix(eta)
    w = Om @ eta_dot
    force = rotation_matrix(eta) @ u[:3] + f_ext
    lin, ang = rigid_body_accelerations(
        tuple(force.tolist()), tuple(u[3:].tolist()), tuple(w.tolist()), params.mass, params.inertia, params.g
    )
    assert_allclose(lin, x2_dot[:3], atol=1e-12)
    eta_ddot = np.linalg.solve(Om, np.array(ang) - euler_rate_matrix_dot(eta, eta_dot) @ eta_dot)
    assert_allclose(eta_ddot, x2_dot[3:], atol=1e-10)


def _reference_b2(eta: np.ndarray) -> np.ndarray:
    """Eq. 19 from its definition: ``blockdiag(m I, M)^-1 blockdiag(R_b, Omega^T)`` with ``M`` of eq. 18."""
    B2 = np.zeros((6, 6))
    B2[:3, :3] = rotation_matrix(eta) / P.mass
    Om = euler_rate_matrix(eta)
    B2[3:, 3:] = np.linalg.solve(euler_inertia_matrix(eta, P.inertia), Om.T)
    return B2


def _reference_delta_1(eta: np.ndarray, eta_dot: np.ndarray) -> np.ndarray:
    """Eq. 20 in acceleration units from ``M`` and ``C`` of eq. 18: ``(-g e3, -M^-1 C eta_dot)``."""
    M, C = euler_inertia_matrix(eta, P.inertia), coriolis_matrix(eta, eta_dot, P.inertia)
    return np.concatenate([[0.0, 0.0, -P.g], -np.linalg.solve(M, C @ eta_dot)])


def test_b2_and_delta_1_kernels_equal_the_matrix_definitions_for_floats_and_batches() -> None:
    """``B2 u``, ``B2^-1 a`` and ``delta_1`` component kernels (one state in floats, N states in (N,) arrays) and
    the matrix functions built on them equal eqs. 19-20 computed from M and C of eq. 18."""
    from hexa_gym.model.dynamics import acceleration_from_wrench, delta_1_components, wrench_from_acceleration
    from hexa_gym.model.kinematics import euler_sincos, matrix_from_sincos

    rng = np.random.default_rng(5)
    n = 30
    eta = rng.uniform([-1.2, -1.2, -np.pi], [1.2, 1.2, np.pi], (n, 3))
    eta_dot = rng.normal(0.0, 2.0, (n, 3))
    u = rng.normal(0.0, 5.0, (n, 6))
    a = rng.normal(0.0, 5.0, (n, 6))
    inertia = tuple(P.inertia)
    sc_b = euler_sincos(*eta.T)
    r_b = matrix_from_sincos(sc_b)
    bu_b = np.array(acceleration_from_wrench(r_b, sc_b, u.T, P.mass, inertia))  # (6, n)
    binv_a_b = np.array(wrench_from_acceleration(r_b, sc_b, a.T, P.mass, inertia))
    d1_b = np.array(np.broadcast_arrays(*delta_1_components(sc_b, *eta_dot.T, P.mass, inertia, P.g)))
    for i in range(n):
        e, ed = eta[i], eta_dot[i]
        B2 = _reference_b2(e)
        d1 = _reference_delta_1(e, ed)
        sc = euler_sincos(*e.tolist())
        r = matrix_from_sincos(sc)
        assert_allclose(
            acceleration_from_wrench(r, sc, u[i].tolist(), P.mass, inertia), B2 @ u[i], rtol=1e-12, atol=1e-12
        )
        assert_allclose(
            wrench_from_acceleration(r, sc, a[i].tolist(), P.mass, inertia),
            np.linalg.solve(B2, a[i]),
            rtol=1e-10,
            atol=1e-12,
        )
        assert_allclose(delta_1_components(sc, *ed.tolist(), P.mass, inertia, P.g), d1, rtol=1e-10, atol=1e-12)
        assert_allclose(bu_b[:, i], B2 @ u[i], rtol=1e-12, atol=1e-12)
        assert_allclose(binv_a_b[:, i], np.linalg.solve(B2, a[i]), rtol=1e-10, atol=1e-12)
        assert_allclose(d1_b[:, i], d1, rtol=1e-10, atol=1e-12)
        assert_allclose(input_matrix(e, P.mass, P.inertia), B2, rtol=1e-12, atol=1e-14)
        assert_allclose(input_matrix_inverse(e, P.mass, P.inertia), np.linalg.inv(B2), rtol=1e-10, atol=1e-12)
        assert_allclose(delta_1(e, ed, P.mass, P.inertia, P.g), d1, rtol=1e-10, atol=1e-12)


def test_delta_1_is_the_gyroscopic_euler_acceleration() -> None:
    """A spin about body z alone (phi = theta = 0, only psi_dot) has w x I w = 0: delta_1 is gravity only.

    At eta = 0 with eta_dot = (p, q, 0), derived by hand: w = (p, q, 0) (Omega is the identity), Euler's equation
    gives the body acceleration ``(0, 0, -(I_yy - I_xx) p q / I_zz)``, and ``Omega_dot eta_dot = (0, 0, -p q)``
    (from the (3, 2) entry ``-sin(phi)`` of Omega times theta_dot), so
    ``eta_ddot = Omega^-1 (w_dot - Omega_dot eta_dot) = (0, 0, -(I_yy - I_xx) p q / I_zz + p q)``.
    """
    assert_allclose(delta_1(np.zeros(3), [0.0, 0.0, 3.0], P.mass, P.inertia, P.g), [0, 0, -P.g, 0, 0, 0], atol=1e-15)
    p, q = 2.0, 1.5
    ixx, iyy, izz = P.inertia
    d1 = delta_1(np.zeros(3), [p, q, 0.0], P.mass, P.inertia, P.g)
    assert_allclose(d1, [0.0, 0.0, -P.g, 0.0, 0.0, -(iyy - ixx) * p * q / izz + p * q], atol=1e-12)


def test_b2_functions_reject_a_full_inertia_tensor() -> None:
    """The closed-form B2 and delta_1 are for the airframe's diagonal inertia; a full tensor gets a clear error."""
    with pytest.raises(ValueError, match="inertia must be the diagonal"):
        input_matrix(np.zeros(3), P.mass, I_FULL)
    with pytest.raises(ValueError, match="inertia must be the diagonal"):
        delta_1(np.zeros(3), np.ones(3), P.mass, I_FULL, P.g)
    assert_allclose(input_matrix(np.zeros(3), P.mass, np.diag(P.inertia)), input_matrix(np.zeros(3), P.mass, P.inertia))
