"""Optional numba kernel of :func:`hexa_gym.vector.engine.control_step`: the same kernels, compiled, one loop.

It compiles the very functions the numpy path calls (:mod:`hexa_gym.model.motor`, :mod:`hexa_gym.model.kinematics`,
:mod:`hexa_gym.model.dynamics`, :mod:`hexa_gym.vector.kernels`) with ``numba.njit`` and runs them per vehicle in one
compiled loop, so no formula is written a second time; only the loop order differs (vehicle by vehicle instead of
array by array). Compiled on first use and cached on disk (``cache=True``); importing this module fails without
numba, and the engine then uses numpy.
"""

from __future__ import annotations

import numba
import numpy as np

from hexa_gym.model import (
    _numba_kernels,  # noqa: F401  (the kinematics kernels, callable from the loops here)
    dynamics,
    kinematics,
    motor,
)
from hexa_gym.vector import kernels

_lag = numba.njit(motor.first_order_lag, cache=True)
_thrust = numba.njit(motor.rotor_thrust, cache=True)
_matrix = numba.njit(kinematics.matrix_from_quaternion, cache=True)
_rotate = numba.njit(kinematics.rotate, cache=True)
_accelerations = numba.njit(dynamics.rigid_body_accelerations, cache=True)
_euler_step = numba.njit(dynamics.semi_implicit_euler, cache=True)
_integrate = numba.njit(kinematics.integrate_quaternion, cache=True)
_total_wrench = numba.njit(kernels.total_wrench, cache=True, inline="always")
_ground = numba.njit(kernels.rest_on_ground, cache=True, inline="always")


@numba.njit(cache=True)
def control_step_loop(
    pos, vel, quat, omega, w, thrusts, cmd, decay, gain, F, mass, inertia, ef, et, g, dt, substeps, clearance
):  # noqa: E501
    """In place, for every vehicle i: ``substeps`` physics steps (see :func:`hexa_gym.vector.engine.control_step`).

    Arrays are component-first (k, N); ``F`` is (6, n, N) or (6, n, 1) when the geometry is shared.
    """
    n, N = w.shape
    per_vehicle = F.shape[2] > 1
    u = np.empty(6)
    for i in range(N):
        f = i if per_vehicle else 0
        for _ in range(substeps):
            u[:] = 0.0
            for j in range(n):
                wj = _lag(w[j, i], cmd[j, i], decay[j, i])
                tj = _thrust(gain[j, i], wj)
                w[j, i] = wj
                thrusts[j, i] = tj
                for k in range(6):
                    u[k] += F[k, j, f] * tj
            r = _matrix((quat[0, i], quat[1, i], quat[2, i], quat[3, i]))
            force, torque = _total_wrench(
                _rotate(r, u[0], u[1], u[2]), (u[3], u[4], u[5]), (ef[0, i], ef[1, i], ef[2, i]),
                (et[0, i], et[1, i], et[2, i]),
            )  # fmt: skip
            lin, ang = _accelerations(
                force, torque, (omega[0, i], omega[1, i], omega[2, i]), mass[i],
                (inertia[0, i], inertia[1, i], inertia[2, i]), g,
            )  # fmt: skip
            for k in range(3):
                pos[k, i], vel[k, i] = _euler_step(pos[k, i], vel[k, i], lin[k], dt)
                omega[k, i] = omega[k, i] + ang[k] * dt
            q = _integrate((quat[0, i], quat[1, i], quat[2, i], quat[3, i]), omega[0, i], omega[1, i], omega[2, i], dt)
            for k in range(4):
                quat[k, i] = q[k]
            if pos[2, i] < clearance:
                _ground(pos, vel, omega, i, clearance)


@numba.njit(cache=True)
def attitude_rows(quat, omega, obs, euler_row, rates_row):  # noqa: ANN001
    """In place, for every vehicle i: the Euler angles (rad) of ``quat[:, i]`` into ``obs[euler_row:euler_row + 3,
    i]`` and their rates (rad/s) from the body rates ``omega[:, i]`` into ``obs[rates_row:rates_row + 3, i]``
    (:func:`~hexa_gym.model.kinematics.euler_from_matrix` of :func:`~hexa_gym.model.kinematics.matrix_from_quaternion`,
    :func:`~hexa_gym.model.kinematics.euler_rates_from_body_components`, on floats)."""
    for i in range(quat.shape[1]):
        r = kinematics.matrix_from_quaternion((quat[0, i], quat[1, i], quat[2, i], quat[3, i]))
        phi, theta, psi = kinematics.euler_from_matrix(r)
        rates = kinematics.euler_rates_from_body_components(phi, theta, omega[0, i], omega[1, i], omega[2, i])
        obs[euler_row, i], obs[euler_row + 1, i], obs[euler_row + 2, i] = phi, theta, psi
        obs[rates_row, i], obs[rates_row + 1, i], obs[rates_row + 2, i] = rates
