"""Attitude kinematics: pure numpy, no engine.

Euler angles ``eta = (phi, theta, psi)`` are roll, pitch and yaw in the Z-Y-X convention:
``R_b(eta) = R_z(psi) R_y(theta) R_x(phi)`` (paper eq. 16) maps body vectors to the world frame.

One state or many: the component kernels (:func:`matrix_from_euler`, :func:`omega_times`,
:func:`omega_solve`, :func:`omega_dot_times`, :func:`matrix_from_quaternion`, :func:`euler_from_matrix`,
:func:`quaternion_from_euler`, :func:`integrate_quaternion`, ...) take their inputs component by component.
Pass plain floats for one vehicle (the PyBullet env's and ``predict``'s hot paths, ``math`` functions, no array
overhead) or arrays of shape (N,) for N vehicles (the vector engine, batched ``predict``, numpy ufuncs). Each
formula is written once, in a kernel; the matrix functions (:func:`rotation_matrix`, :func:`euler_rate_matrix`,
:func:`euler_rate_matrix_dot`) apply those kernels to the columns of the identity.

The Euler-angle kernels take ``sc = euler_sincos(phi, theta, psi)``, the sines and cosines of the angles, so a
caller that needs ``R_b`` and ``Omega`` of one attitude (a controller step) evaluates them once.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

COS_THETA_FLOOR = 1e-9
"""Smallest ``|cos(theta)|`` used when dividing by it (the Euler-rate map is singular at theta = +-pi/2)."""

_EYE3 = tuple(np.eye(3))  # the identity's rows: a kernel applied to them gives its matrix


class _ScalarOps:
    """``math`` versions of the few functions the component kernels need (plain floats)."""

    sin = staticmethod(math.sin)
    cos = staticmethod(math.cos)
    atan2 = staticmethod(math.atan2)
    asin = staticmethod(math.asin)
    sqrt = staticmethod(math.sqrt)

    @staticmethod
    def clip(x: float, lo: float, hi: float) -> float:
        return lo if x < lo else (hi if x > hi else x)

    @staticmethod
    def floor_abs(x: float, floor: float) -> float:
        """``x``, or ``floor`` where ``|x| <= floor``."""
        return x if abs(x) > floor else floor


class _ArrayOps:
    """numpy versions of :class:`_ScalarOps` (arrays of any shape)."""

    sin = staticmethod(np.sin)
    cos = staticmethod(np.cos)
    atan2 = staticmethod(np.arctan2)
    asin = staticmethod(np.arcsin)
    sqrt = staticmethod(np.sqrt)
    clip = staticmethod(np.clip)

    @staticmethod
    def floor_abs(x: Array, floor: float) -> Array:
        return np.where(np.abs(x) > floor, x, floor)


def ops(x: object) -> type[_ScalarOps] | type[_ArrayOps]:
    """The function set for ``x``: ``math`` for a plain float, numpy for an array."""
    return _ScalarOps if isinstance(x, (float, int)) else _ArrayOps


def stack_components(parts: Sequence[Array]) -> Array:
    """The k components (n,) a component kernel returns for a batch, as the rows of one (n, k) array: the numbers of
    ``np.stack(parts, axis=1)``, with fewer numpy calls (a batched policy's step makes several)."""
    return np.array(parts).T.copy()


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


def euler_sincos(phi, theta, psi) -> tuple:
    """``sc = (sin phi, cos phi, sin theta, cos theta, sin psi, cos psi)`` of Euler angles in rad (floats or arrays).

    The input of the Euler-angle kernels (:func:`matrix_from_sincos`, :func:`omega_times`, :func:`omega_solve`,
    :func:`omega_dot_times`); ``Omega`` reads only the first four.
    """
    m = ops(phi)
    return m.sin(phi), m.cos(phi), m.sin(theta), m.cos(theta), m.sin(psi), m.cos(psi)


def matrix_from_sincos(sc: tuple) -> tuple:
    """The 9 row-major entries of ``R_b(eta) = R_z(psi) R_y(theta) R_x(phi)`` (eq. 16), from :func:`euler_sincos`.

    Floats or arrays, like ``sc``; the one closed form of ``R_b`` (:func:`rotation_matrix` is built on it).
    """
    sf, cf, st, ct, sp, cp = sc
    return (
        cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf,
        sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf,
        -st, ct * sf, ct * cf,
    )  # fmt: skip


def matrix_from_euler(phi, theta, psi) -> tuple:
    """The 9 row-major entries of ``R_b(eta)`` (eq. 16) from Euler angles in rad, floats or arrays.

    >>> r = matrix_from_euler(0.0, 0.0, math.pi / 2)  # yaw 90 deg: body x points along world y
    >>> tuple(round(v, 12) + 0.0 for v in r[0::3])  # R_b's first column: body x in world axes
    (0.0, 1.0, 0.0)
    """
    return matrix_from_sincos(euler_sincos(phi, theta, psi))


def rotation_matrix(eta: ArrayLike) -> Array:
    """Body-to-world rotation ``R_b(eta)`` of eq. 16, shape (3, 3) (:func:`matrix_from_euler` as a matrix).

    Parameters
    ----------
    eta:
        Euler angles (phi, theta, psi) in rad.
    """
    phi, theta, psi = (float(v) for v in eta)
    return np.array(matrix_from_euler(phi, theta, psi)).reshape(3, 3)


def euler_from_rotation(R: ArrayLike) -> Array:
    """Inverse of :func:`rotation_matrix`: Euler angles (phi, theta, psi) in rad.

    ``theta`` is in [-pi/2, pi/2]; ``phi`` and ``psi`` in (-pi, pi].
    """
    R = np.asarray(R, dtype=float)
    return np.array(euler_from_matrix(R.reshape(9).tolist()))


def euler_from_matrix(r: tuple) -> tuple:
    """Euler angles ``(phi, theta, psi)`` in rad from the 9 row-major entries of ``R_b`` (eq. 16 inverted).

    Entries are floats (one state) or arrays of one shape (a batch). ``theta`` is in [-pi/2, pi/2];
    ``phi`` and ``psi`` in (-pi, pi].
    """
    m = ops(r[0])
    r00, _, _, r10, _, _, r20, r21, r22 = r
    return m.atan2(r21, r22), -m.asin(m.clip(r20, -1.0, 1.0)), m.atan2(r10, r00)


def omega_times(sc: tuple, x, y, z) -> tuple:
    """``Omega(eta) (x, y, z)``: body rates from Euler rates (the paper's ``w = Omega eta_dot``), floats or arrays.

    .. math::  \\Omega(\\eta) = \\begin{bmatrix} 1 & 0 & -s_\\theta \\\\ 0 & c_\\phi & c_\\theta s_\\phi
               \\\\ 0 & -s_\\phi & c_\\theta c_\\phi \\end{bmatrix}

    ``sc`` from :func:`euler_sincos` (``sin psi`` and ``cos psi`` are not read).
    """
    sf, cf, st, ct, _, _ = sc
    return x - st * z, cf * y + ct * sf * z, -sf * y + ct * cf * z


def omega_solve(sc: tuple, x, y, z) -> tuple:
    """``Omega(eta)^-1 (x, y, z)``: Euler rates from body rates (closed form, no solve), floats or arrays.

    ``cos(theta)`` is floored at :data:`COS_THETA_FLOOR` in magnitude, so the result stays finite at gimbal lock.
    """
    sf, cf, st, ct, _, _ = sc
    ct = ops(ct).floor_abs(ct, COS_THETA_FLOOR)
    k = (y * sf + z * cf) / ct
    return x + k * st, y * cf - z * sf, k


def omega_dot_times(sc: tuple, dphi, dtheta, x, y, z) -> tuple:
    """``Omega_dot(eta, eta_dot) (x, y, z)``, the time derivative of ``Omega`` along the Euler rates, floats or arrays.

    ``dphi, dtheta`` in rad/s (``Omega`` does not depend on psi); ``sc`` from :func:`euler_sincos`.
    """
    sf, cf, st, ct, _, _ = sc
    return (
        -ct * dtheta * z,
        -sf * dphi * y + (-st * sf * dtheta + ct * cf * dphi) * z,
        -cf * dphi * y + (-st * cf * dtheta - ct * sf * dphi) * z,
    )


def _sincos_phi_theta(phi, theta) -> tuple:
    """:func:`euler_sincos` without the yaw, which ``Omega`` does not read (zero yaw in its place)."""
    m = ops(phi)
    return m.sin(phi), m.cos(phi), m.sin(theta), m.cos(theta), 0.0, 1.0


def euler_rate_matrix(eta: ArrayLike) -> Array:
    """``Omega(eta)`` of the paper: body angular velocity = ``Omega(eta) @ eta_dot``, shape (3, 3).

    :func:`omega_times` applied to the identity's columns. Singular at theta = +-pi/2 (gimbal lock).
    """
    return np.array(omega_times(_sincos_phi_theta(float(eta[0]), float(eta[1])), *_EYE3))


def euler_rate_matrix_dot(eta: ArrayLike, eta_dot: ArrayLike) -> Array:
    """Time derivative of ``Omega(eta)`` along ``eta_dot``, shape (3, 3) (:func:`omega_dot_times` as a matrix)."""
    sc = _sincos_phi_theta(float(eta[0]), float(eta[1]))
    return np.array(omega_dot_times(sc, float(eta_dot[0]), float(eta_dot[1]), *_EYE3))


def euler_rates_from_body_rates(eta: ArrayLike, omega_body: ArrayLike) -> Array:
    """``eta_dot = Omega(eta)^-1 omega_body`` in rad/s (closed form, no matrix solve)."""
    p, q, r = (float(v) for v in omega_body)
    return np.array(euler_rates_from_body_components(float(eta[0]), float(eta[1]), p, q, r))


def euler_rates_from_body_components(phi, theta, p, q, r) -> tuple:
    """``eta_dot = Omega(eta)^-1 (p, q, r)`` in rad/s from the angles, component by component (floats or arrays).

    :func:`omega_solve`; ``cos(theta)`` is floored at :data:`COS_THETA_FLOOR` in magnitude.
    """
    return omega_solve(_sincos_phi_theta(phi, theta), p, q, r)


def rotate(r: tuple, x, y, z) -> tuple:
    """``R v``: a body vector (x, y, z) in world axes, from the 9 row-major entries of ``R_b`` (floats or arrays)."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    return r00 * x + r01 * y + r02 * z, r10 * x + r11 * y + r12 * z, r20 * x + r21 * y + r22 * z


def rotate_back(r: tuple, x, y, z) -> tuple:
    """``R^T v``: a world vector (x, y, z) in body axes (floats or arrays)."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    return r00 * x + r10 * y + r20 * z, r01 * x + r11 * y + r21 * z, r02 * x + r12 * y + r22 * z


body_rates_from_world = rotate_back
"""Body angular velocity ``R_b^T omega_world`` (an alias of :func:`rotate_back`)."""


def body_rates_from_euler_rates(phi, theta, dphi, dtheta, dpsi) -> tuple:
    """``Omega(eta) eta_dot``: body rates (p, q, r) in rad/s from Euler rates, component by component (:func:`omega_times`)."""
    return omega_times(_sincos_phi_theta(phi, theta), dphi, dtheta, dpsi)


def skew(v: ArrayLike) -> Array:
    """Skew-symmetric matrix ``[v]_x`` with ``[v]_x @ w == cross(v, w)``, shape (3, 3)."""
    x, y, z = (float(c) for c in v)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


_PI = math.pi
_TWO_PI = 2.0 * math.pi


def wrap_angle(angle: ArrayLike) -> Array:
    """Wrap angles in rad to (-pi, pi]: the project's one convention (``pi`` stays ``pi``, ``-pi`` becomes ``pi``).

    A plain number (a Python or numpy float or int) gives a Python float through ``math``, and an angle already
    in range comes back unchanged (the per-step laws of :mod:`hexa_gym.controllers` wrap plain floats: this path
    buys a fifth of a policy's ``predict``, ``experiments/fastpath_check.py``); anything else gives a float64 array
    of its shape.

    >>> wrap_angle(3.0 * math.pi), wrap_angle(-math.pi), wrap_angle(0.5)
    (3.141592653589793, 3.141592653589793, 0.5)
    >>> wrap_angle([math.pi + 0.5, -math.pi - 0.5]).round(6).tolist()
    [-2.641593, 2.641593]
    """
    if isinstance(angle, (float, int)) and not isinstance(angle, bool):
        if -_PI < angle <= _PI:
            return float(angle)  # type: ignore[return-value]
        return _PI - (_PI - float(angle)) % _TWO_PI  # type: ignore[return-value]
    a = np.asarray(angle, dtype=float)
    return np.pi - np.mod(np.pi - a, _TWO_PI)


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


def quaternion_from_euler(phi, theta, psi) -> tuple:
    """Unit quaternion ``(x, y, z, w)`` of ``R_b(eta)`` (eq. 16, Z-Y-X), as PyBullet's ``getQuaternionFromEuler``."""
    m = ops(phi)
    cr, sr = m.cos(0.5 * phi), m.sin(0.5 * phi)
    cp, sp = m.cos(0.5 * theta), m.sin(0.5 * theta)
    cy, sy = m.cos(0.5 * psi), m.sin(0.5 * psi)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def integrate_quaternion(q: tuple, p, qr, r, dt: float) -> tuple:
    """Rotate the body quaternion ``q = (x, y, z, w)`` by the body rates (p, q, r) rad/s held for ``dt`` s.

    ``q <- q * exp(omega_b dt / 2)``, the exact rotation by ``|omega| dt`` about ``omega`` (what Bullet does
    for a free base), then renormalised. The half-angle sine is taken as ``(dt / 2) sin(h) / h`` with
    ``h = |omega| dt / 2 + 1e-300``, exact to rounding for every rate, zero included (no 0 / 0, no branch).
    """
    x, y, z, w = q  # numpy functions: floats, arrays, and numba (the vector engine's optional kernel) alike
    half = 0.5 * dt * np.sqrt(p * p + qr * qr + r * r) + 1e-300
    s = 0.5 * dt * np.sin(half) / half
    c = np.cos(half)
    dx, dy, dz = p * s, qr * s, r * s
    nx = w * dx + x * c + y * dz - z * dy
    ny = w * dy - x * dz + y * c + z * dx
    nz = w * dz + x * dy - y * dx + z * c
    nw = w * c - x * dx - y * dy - z * dz
    inv = 1.0 / np.sqrt(nx * nx + ny * ny + nz * nz + nw * nw)
    return nx * inv, ny * inv, nz * inv, nw * inv
