"""Attitude kinematics: pure numpy, no engine.

Euler angles ``eta = (phi, theta, psi)`` are roll, pitch and yaw in the Z-Y-X convention:
``R_b(eta) = R_z(psi) R_y(theta) R_x(phi)`` (paper eq. 16) maps body vectors to the world frame.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def rot_x(angle: float) -> Array:
    """Rotation about x by ``angle`` rad, shape (3, 3)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> Array:
    """Rotation about y by ``angle`` rad, shape (3, 3)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> Array:
    """Rotation about z by ``angle`` rad, shape (3, 3)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_matrix(eta: ArrayLike) -> Array:
    """Body-to-world rotation ``R_b(eta)`` of eq. 16, shape (3, 3).

    Parameters
    ----------
    eta:
        Euler angles (phi, theta, psi) in rad.
    """
    phi, theta, psi = (float(v) for v in eta)
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return np.array(
        [
            [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
            [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
            [-st, ct * sf, ct * cf],
        ]
    )


def euler_from_rotation(R: ArrayLike) -> Array:
    """Inverse of :func:`rotation_matrix`: Euler angles (phi, theta, psi) in rad.

    ``theta`` is in [-pi/2, pi/2]; ``phi`` and ``psi`` in (-pi, pi].
    """
    R = np.asarray(R, dtype=float)
    theta = -math.asin(max(-1.0, min(1.0, R[2, 0])))
    phi = math.atan2(R[2, 1], R[2, 2])
    psi = math.atan2(R[1, 0], R[0, 0])
    return np.array([phi, theta, psi])


def euler_rate_matrix(eta: ArrayLike) -> Array:
    """``Omega(eta)`` of the paper: body angular velocity = ``Omega(eta) @ eta_dot``, shape (3, 3).

    Singular at theta = +-pi/2 (gimbal lock).
    """
    phi, theta = float(eta[0]), float(eta[1])
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    return np.array([[1.0, 0.0, -st], [0.0, cf, ct * sf], [0.0, -sf, ct * cf]])


def euler_rate_matrix_dot(eta: ArrayLike, eta_dot: ArrayLike) -> Array:
    """Time derivative of ``Omega(eta)`` along ``eta_dot``, shape (3, 3)."""
    phi, theta = float(eta[0]), float(eta[1])
    dphi, dtheta = float(eta_dot[0]), float(eta_dot[1])
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    return np.array(
        [
            [0.0, 0.0, -ct * dtheta],
            [0.0, -sf * dphi, -st * sf * dtheta + ct * cf * dphi],
            [0.0, -cf * dphi, -st * cf * dtheta - ct * sf * dphi],
        ]
    )


def euler_rates_from_body_rates(eta: ArrayLike, omega_body: ArrayLike) -> Array:
    """``eta_dot = Omega(eta)^-1 omega_body`` in rad/s (closed form, no matrix solve)."""
    phi, theta = float(eta[0]), float(eta[1])
    p, q, r = (float(v) for v in omega_body)
    cf, sf = math.cos(phi), math.sin(phi)
    ct, tt = math.cos(theta), math.tan(theta)
    return np.array([p + (q * sf + r * cf) * tt, q * cf - r * sf, (q * sf + r * cf) / ct])


def skew(v: ArrayLike) -> Array:
    """Skew-symmetric matrix ``[v]_x`` with ``[v]_x @ w == cross(v, w)``, shape (3, 3)."""
    x, y, z = (float(c) for c in v)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def wrap_angle(angle: ArrayLike) -> Array:
    """Wrap angles in rad to (-pi, pi]."""
    a = np.asarray(angle, dtype=float)
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def matrix_from_quaternion(q: tuple[float, float, float, float]) -> tuple[float, ...]:
    """Row-major body-to-world rotation matrix of a unit quaternion (x, y, z, w), as 9 plain floats.

    Plain floats rather than an array: the env calls it at every physics sub-step.
    """
    x, y, z, w = q
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    return (
        1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy),
        2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx),
        2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy),
    )  # fmt: skip
