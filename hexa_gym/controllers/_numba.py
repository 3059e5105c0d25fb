"""Optional numba loops of the classical policies' batch step: the body wrench for the law's accelerations and the
acceleration of the wrench achieved, vehicle by vehicle (importing this module fails without numba).

They call the component kernels the numpy path calls (:func:`~hexa_gym.model.kinematics.euler_sincos`,
:func:`~hexa_gym.model.kinematics.matrix_from_sincos`, :func:`~hexa_gym.model.dynamics.wrench_from_acceleration`,
:func:`~hexa_gym.model.dynamics.acceleration_from_wrench`), compiled on floats (:mod:`hexa_gym.model._numba_kernels`):
the same operations in the same order, with ``math``'s sine and cosine, which give numpy's to the bit. A batch
step makes about 60 numpy calls fewer. Compiled on first use and cached on disk (``cache=True``).
"""

from __future__ import annotations

import numba
import numpy as np

from hexa_gym.model import _numba_kernels  # noqa: F401  (the kernels below, callable from compiled loops)
from hexa_gym.model.dynamics import acceleration_from_wrench, wrench_from_acceleration
from hexa_gym.model.kinematics import euler_sincos, matrix_from_sincos


@numba.njit(cache=True)
def wrench_rows(eta, a, mass, ixx, iyy, izz):  # noqa: ANN001, ANN201
    """``u = B2(eta)^-1 a`` per vehicle (:meth:`ClassicalPolicy._wrench`): ``eta`` (3, n) rad and ``a`` (6, n)
    (m/s^2, rad/s^2) as rows, the nominal mass (kg) and inertia (kg m^2); returns (n, 6) (N, N m)."""
    n = eta.shape[1]
    out = np.empty((n, 6))
    for i in range(n):
        sc = euler_sincos(eta[0, i], eta[1, i], eta[2, i])
        u = wrench_from_acceleration(
            matrix_from_sincos(sc), sc, (a[0, i], a[1, i], a[2, i], a[3, i], a[4, i], a[5, i]), mass, (ixx, iyy, izz)
        )
        for k in range(6):
            out[i, k] = u[k]
    return out


@numba.njit(cache=True)
def acceleration_rows(eta, u, mass, ixx, iyy, izz):  # noqa: ANN001, ANN201
    """``B2(eta) u`` per vehicle (:meth:`ClassicalPolicy._accel`): ``eta`` (3, n) rad as rows, ``u`` (n, 6) (N, N m);
    returns (n, 6) (m/s^2, rad/s^2)."""
    n = eta.shape[1]
    out = np.empty((n, 6))
    for i in range(n):
        sc = euler_sincos(eta[0, i], eta[1, i], eta[2, i])
        acc = acceleration_from_wrench(
            matrix_from_sincos(sc), sc, (u[i, 0], u[i, 1], u[i, 2], u[i, 3], u[i, 4], u[i, 5]), mass, (ixx, iyy, izz)
        )
        for k in range(6):
            out[i, k] = acc[k]
    return out
