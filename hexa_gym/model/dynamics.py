"""Rigid-body dynamics of a fully actuated multirotor in Euler coordinates (eqs. 17-20): pure numpy.

With ``x1 = (p, eta)`` and ``x2 = (p_dot, eta_dot)`` the model is (docs/paper-notes.md#e6: z is up, so gravity
is ``-g e3``)

.. math::  m \\ddot p = -m g e_3 + R_b(\\eta) u_f + f_u
           \\qquad M(\\eta) \\ddot\\eta = -C(\\eta, \\dot\\eta) \\dot\\eta + \\Omega(\\eta)^T (u_\\tau + \\tau_u)

so that ``x2_dot = B2(eta) u + delta_1 + delta_2`` (eq. 19) with ``u = (u_f, u_tau)`` the body
force (N) and body torque (N m). Here ``tau_u`` is an external torque in the body frame, which is
what the env applies; the paper's ``tau_u`` in eq. 18 is ``Omega^T tau_u`` in our notation.

``M`` and ``C`` (eq. 18, :func:`euler_inertia_matrix`, :func:`coriolis_matrix`) are the reference, for any inertia
tensor, and :func:`state_derivative` integrates them. For the airframe's diagonal inertia the terms the
controllers use every step have component kernels (floats for one state, arrays (N,) for a batch, like those of
:mod:`hexa_gym.model.kinematics`): :func:`wrench_from_acceleration` (``B2^-1 a``), :func:`acceleration_from_wrench`
(``B2 u``) and :func:`delta_1_components`. The matrix forms :func:`input_matrix`, :func:`input_matrix_inverse` and
:func:`delta_1` are those kernels applied to the identity, so each formula is written once; the tests check the
kernels against ``M`` and ``C``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexa_gym.model.kinematics import (
    euler_rate_matrix,
    euler_rate_matrix_dot,
    euler_sincos,
    matrix_from_sincos,
    omega_dot_times,
    omega_solve,
    omega_times,
    rotate,
    rotate_back,
    rotation_matrix,
    skew,
)
from hexa_gym.model.params import HexarotorParams

Array = NDArray[np.float64]

E3 = np.array([0.0, 0.0, 1.0])
_EYE6 = tuple(np.eye(6))  # the identity's rows: a kernel applied to them gives its matrix


def _inertia(inertia: ArrayLike) -> Array:
    """Accept the diagonal (3,) or the full tensor (3, 3) in kg m^2."""
    arr = np.asarray(inertia, dtype=float)
    return np.diag(arr) if arr.shape == (3,) else arr


def euler_inertia_matrix(eta: ArrayLike, inertia: ArrayLike) -> Array:
    """``M(eta) = Omega^T I_b Omega`` of eq. 18, in kg m^2, shape (3, 3).

    Parameters
    ----------
    eta:
        Euler angles (phi, theta, psi) in rad.
    inertia:
        Body inertia: diagonal (3,) or tensor (3, 3), kg m^2.
    """
    Om = euler_rate_matrix(eta)
    return Om.T @ _inertia(inertia) @ Om


def coriolis_matrix(eta: ArrayLike, eta_dot: ArrayLike, inertia: ArrayLike) -> Array:
    """``C(eta, eta_dot)`` of eq. 18 with the corrected second term (docs/paper-notes.md#e7), shape (3, 3).

    .. math::  C = \\Omega^T [\\Omega \\dot\\eta]_\\times I_b \\Omega + \\Omega^T I_b \\dot\\Omega

    so that ``M eta_ddot + C eta_dot = Omega^T tau`` is Euler's equation
    ``I w_dot + w x I w = tau`` with ``w = Omega eta_dot``. The paper prints ``Omega^T I_b Omega``
    as the second term, which has the wrong units.
    """
    Om = euler_rate_matrix(eta)
    Om_dot = euler_rate_matrix_dot(eta, eta_dot)
    I = _inertia(inertia)
    w = Om @ np.asarray(eta_dot, dtype=float)
    return Om.T @ skew(w) @ I @ Om + Om.T @ I @ Om_dot


def _diagonal(inertia: ArrayLike) -> tuple[float, float, float]:
    """The diagonal ``(I_xx, I_yy, I_zz)`` in kg m^2 of a diagonal (3,) or a diagonal tensor (3, 3), else ``ValueError``."""
    arr = np.asarray(inertia, dtype=float)
    if arr.shape == (3, 3) and np.count_nonzero(arr - np.diag(np.diag(arr))) == 0:
        arr = np.diag(arr)
    if arr.shape != (3,):
        raise ValueError(
            "inertia must be the diagonal (I_xx, I_yy, I_zz) in kg m^2, shape (3,), or a diagonal (3, 3) tensor, "
            f"got {np.asarray(inertia).tolist()} (for a full tensor use euler_inertia_matrix and coriolis_matrix)"
        )
    ixx, iyy, izz = arr.tolist()
    return ixx, iyy, izz


def wrench_from_acceleration(r: tuple, sc: tuple, a, mass, inertia) -> tuple:
    """``u = B2(eta)^-1 a = (m R_b^T a_p, I_b Omega a_eta)``: the body wrench (N, N m) for an acceleration ``a``.

    Component kernel (eq. 19 inverted, closed form): ``a`` is 6 entries (m/s^2, rad/s^2), ``r`` the 9 entries of
    ``R_b`` (:func:`~hexa_gym.model.kinematics.matrix_from_sincos` of ``sc``) and ``sc``
    :func:`~hexa_gym.model.kinematics.euler_sincos` of the attitude, all floats or all arrays of one shape; ``mass`` in kg,
    ``inertia`` the diagonal ``(I_xx, I_yy, I_zz)`` in kg m^2. Returns 6 entries. Since
    ``M = Omega^T I_b Omega``, ``(M^-1 Omega^T)^-1 = I_b Omega``.
    """
    ax, ay, az, a_phi, a_theta, a_psi = a
    ixx, iyy, izz = inertia
    fx, fy, fz = rotate_back(r, ax, ay, az)
    p, q, rr = omega_times(sc, a_phi, a_theta, a_psi)
    return mass * fx, mass * fy, mass * fz, ixx * p, iyy * q, izz * rr


def acceleration_from_wrench(r: tuple, sc: tuple, u, mass, inertia) -> tuple:
    """``B2(eta) u = (R_b u_f / m, Omega^-1 I_b^-1 u_tau)``: the acceleration (m/s^2, rad/s^2) a body wrench gives.

    Component kernel of eq. 19 (gravity and Coriolis terms aside, see :func:`delta_1_components`); arguments as
    :func:`wrench_from_acceleration`, ``u`` the 6 entries of the wrench (N, N m).
    """
    fx, fy, fz, tx, ty, tz = u
    ixx, iyy, izz = inertia
    inv_m = 1.0 / mass
    ax, ay, az = rotate(r, fx, fy, fz)
    return (ax * inv_m, ay * inv_m, az * inv_m, *omega_solve(sc, tx / ixx, ty / iyy, tz / izz))


def delta_1_components(sc: tuple, dphi, dtheta, dpsi, mass, inertia, g: float) -> tuple:
    """``delta_1`` of eqs. 19-20 (m/s^2, rad/s^2) for a diagonal inertia: what the airframe does with no wrench.

    .. math::  \\delta_1 = \\begin{bmatrix} -g e_3 \\\\ -M^{-1} C \\dot\\eta \\end{bmatrix},
               \\qquad -M^{-1} C \\dot\\eta = \\Omega^{-1} (\\dot\\omega_0 - \\dot\\Omega \\dot\\eta)

    with ``w = Omega eta_dot`` and ``w_dot_0 = -I_b^-1 (w x I_b w)`` the body-rate acceleration at zero torque
    (:func:`rigid_body_accelerations` with no wrench; eq. 18 with ``u = 0``). Component kernel: ``sc`` from
    :func:`~hexa_gym.model.kinematics.euler_sincos` and the Euler rates (rad/s) are floats or arrays of one shape; ``mass``
    (kg) is passed through to :func:`rigid_body_accelerations` (the result does not depend on it). Returns 6 entries;
    the first three, ``-g e3``, are floats even for a batch (they broadcast).
    """
    w = omega_times(sc, dphi, dtheta, dpsi)
    lin, w_dot = rigid_body_accelerations((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), w, mass, inertia, g)
    c0, c1, c2 = omega_dot_times(sc, dphi, dtheta, dphi, dtheta, dpsi)
    return (*lin, *omega_solve(sc, w_dot[0] - c0, w_dot[1] - c1, w_dot[2] - c2))


def input_matrix(eta: ArrayLike, mass: float, inertia: ArrayLike) -> Array:
    """``B2(eta)`` of eq. 19, shape (6, 6): ``x2_dot = B2 u + ...`` for the body wrench ``u``.

    .. math::  B_2 = \\begin{bmatrix} m I_3 & 0 \\\\ 0 & M \\end{bmatrix}^{-1}
                     \\begin{bmatrix} R_b & 0 \\\\ 0 & \\Omega^T \\end{bmatrix}
                   = \\mathrm{blockdiag}(R_b / m,\\ M^{-1} \\Omega^T)

    :func:`acceleration_from_wrench` applied to the identity; ``inertia`` diagonal (3,) (or a diagonal tensor)
    in kg m^2. Invertible away from gimbal lock (theta = +-pi/2; assumption A1).
    """
    sc = euler_sincos(*(float(v) for v in eta))
    return np.array(acceleration_from_wrench(matrix_from_sincos(sc), sc, _EYE6, float(mass), _diagonal(inertia)))


def input_matrix_inverse(eta: ArrayLike, mass: float, inertia: ArrayLike) -> Array:
    """``B2(eta)^-1`` in closed form, shape (6, 6): ``blockdiag(m R_b^T, I_b Omega)``.

    :func:`wrench_from_acceleration` applied to the identity: a body torque that gives the Euler acceleration
    ``a`` (ignoring ``C``) is ``I_b Omega a``. ``inertia`` diagonal (3,) (or a diagonal tensor) in kg m^2.
    """
    sc = euler_sincos(*(float(v) for v in eta))
    return np.array(wrench_from_acceleration(matrix_from_sincos(sc), sc, _EYE6, float(mass), _diagonal(inertia)))


def delta_1(eta: ArrayLike, eta_dot: ArrayLike, mass: float, inertia: ArrayLike, g: float) -> Array:
    """Gravity and Coriolis terms of eqs. 19-20 in acceleration units, shape (6,) (:func:`delta_1_components`).

    .. math::  \\delta_1 = \\begin{bmatrix} -g e_3 \\\\ -M^{-1} C \\dot\\eta \\end{bmatrix}

    Eq. 20 prints ``B2^-1 [-g e3; -C eta_dot]``; eqs. 19 and 23 add ``delta_1`` straight to
    ``x2_dot`` and to ``v``, which only holds in acceleration units, so this reads eq. 20 as
    ``blockdiag(m I, M)^-1 [-m g e3; -C eta_dot]``. Gravity is ``-g e3`` (docs/paper-notes.md#e6). ``mass`` (kg)
    does not enter the result; ``inertia`` diagonal (3,) (or a diagonal tensor) in kg m^2.
    """
    sc = euler_sincos(float(eta[0]), float(eta[1]), 0.0)  # Omega does not read the yaw
    dphi, dtheta, dpsi = (float(v) for v in eta_dot)
    return np.array(delta_1_components(sc, dphi, dtheta, dpsi, float(mass), _diagonal(inertia), float(g)))


def state_derivative(
    x1: ArrayLike,
    x2: ArrayLike,
    wrench_body: ArrayLike,
    params: HexarotorParams,
    force_world: ArrayLike | None = None,
    torque_body: ArrayLike | None = None,
) -> tuple[Array, Array]:
    """Forward dynamics of eqs. 17-18: ``(x1_dot, x2_dot)``, shape (6,) each.

    Parameters
    ----------
    x1, x2:
        Pose (m, rad) and its rates (m/s, rad/s), shape (6,) each.
    wrench_body:
        Control wrench ``u = (u_f, u_tau)``: body force in N and body torque in N m.
    params:
        Airframe (mass, inertia, g).
    force_world, torque_body:
        External force (N, world frame) and torque (N m, body frame); default zero.
    """
    x1 = np.asarray(x1, dtype=float)
    x2 = np.asarray(x2, dtype=float)
    u = np.asarray(wrench_body, dtype=float)
    eta, eta_dot = x1[3:], x2[3:]
    f_ext = np.zeros(3) if force_world is None else np.asarray(force_world, dtype=float)
    t_ext = np.zeros(3) if torque_body is None else np.asarray(torque_body, dtype=float)
    Om = euler_rate_matrix(eta)
    M = euler_inertia_matrix(eta, params.inertia)
    C = coriolis_matrix(eta, eta_dot, params.inertia)
    x2_dot = np.empty(6)
    x2_dot[:3] = -params.g * E3 + (rotation_matrix(eta) @ u[:3] + f_ext) / params.mass
    x2_dot[3:] = np.linalg.solve(M, -C @ eta_dot + Om.T @ (u[3:] + t_ext))
    return x2.copy(), x2_dot


def hover_wrench(params: HexarotorParams, eta: ArrayLike = (0.0, 0.0, 0.0)) -> Array:
    """Body wrench (N, N m) that holds the airframe still at attitude ``eta``: ``m g R_b^T e3``."""
    out = np.zeros(6)
    out[:3] = params.mass * params.g * (rotation_matrix(eta).T @ E3)
    return out


def lateral_acceleration_limit(params: HexarotorParams) -> float:
    """``g tan(alpha)`` in m/s^2: the sideways acceleration a tilted airframe gives at zero roll/pitch.

    This is the bound of docs/paper-notes.md#e8 for the direction where all tilted thrust adds up; the weakest
    direction of the alternating-tilt hexarotor gives about half of it (:func:`hover_authority`
    divided by the mass: 2.1 and 1.8 m/s^2 along body x and y for the default airframe).
    """
    return params.g * math.tan(params.alpha)


def hover_authority(params: HexarotorParams) -> Array:
    """Largest extra wrench along each body axis, on top of the level-hover wrench, shape (6,).

    Entry ``j`` is the largest ``c`` (N for forces, N m for torques) such that the allocation
    ``F^+ (w_hover + c e_j)`` and ``F^+ (w_hover - c e_j)`` keeps every thrust in
    ``[0, k_f omega_max^2]`` (eqs. 38-39, no clipping). It is what a controller can ask for in one
    axis while holding hover (docs/paper-notes.md#e8, #e11).
    """
    from hexa_gym.model.allocation import Allocator  # local import: keeps dynamics importable alone

    alloc = Allocator(params)
    t_h = alloc.pinv @ hover_wrench(params)
    out = np.empty(6)
    for j in range(6):
        col = np.abs(alloc.pinv[:, j])
        room = np.minimum(t_h, params.max_thrust - t_h)  # both signs of c
        with np.errstate(divide="ignore"):
            out[j] = float(np.min(np.where(col > 1e-12, room / col, np.inf)))
    return out


def rigid_body_accelerations(force_world: tuple, torque_body: tuple, omega_body: tuple, mass, inertia: tuple, g: float):
    """Newton-Euler for one free rigid body with a diagonal inertia, component by component.

    .. math::  \\ddot p = F_w / m - g e_3, \\qquad I_b \\dot\\omega_b = \\tau_b - \\omega_b \\times I_b \\omega_b

    the body-rate form of eq. 18 (what PyBullet integrates, gyroscopic term included). Every component is a
    float (one vehicle) or an array of one shape (a batch); ``mass`` (kg) and the inertia diagonal
    ``(I_xx, I_yy, I_zz)`` (kg m^2) broadcast against them.

    Returns
    -------
    ``((ax, ay, az), (dp, dq, dr))``: world linear acceleration in m/s^2 and body angular acceleration in
    rad/s^2.
    """
    fx, fy, fz = force_world
    tx, ty, tz = torque_body
    p, q, r = omega_body
    ixx, iyy, izz = inertia
    return (
        (fx / mass, fy / mass, fz / mass - g),
        ((tx - (izz - iyy) * q * r) / ixx, (ty - (ixx - izz) * r * p) / iyy, (tz - (iyy - ixx) * p * q) / izz),
    )


def semi_implicit_euler(x, v, a, dt: float) -> tuple:
    """One semi-implicit (symplectic) Euler step: ``v' = v + a dt``, then ``x' = x + v' dt`` (as Bullet steps a body).

    Floats or arrays; returns ``(x', v')``.
    """
    v_new = v + a * dt
    return x + v_new * dt, v_new
