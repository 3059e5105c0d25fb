"""The component kernels of :mod:`hexa_gym.model.kinematics` and :mod:`hexa_gym.model.dynamics`, callable from
numba-compiled loops (optional: importing this module fails without numba).

A kernel picks its functions by its argument's type (:func:`~hexa_gym.model.kinematics.ops`: ``math`` for a float,
numpy for an array). In compiled code :func:`~hexa_gym.model.kinematics.ops` resolves to ``math``'s functions and
the scalar ``clip`` and floor, and each kernel listed here is compiled where a loop calls it
(``numba.extending.register_jitable``): a loop over vehicles computes, operation for operation, what the single env
and ``predict`` compute with floats. Nothing is written a second time; the loops that use this are
:mod:`hexa_gym.vector._numba`, :mod:`hexa_gym.controllers._numba` and :func:`rotate_back_rows` here (the RL
policies' world-to-body rotation of a batch).
"""

from __future__ import annotations

import math
import types

import numba
import numpy as np
from numba.extending import overload, register_jitable

from hexa_gym.model import dynamics, kinematics

_SCALAR_OPS = types.ModuleType("hexa_gym.model._numba_kernels.scalar_ops")
for _name in ("sin", "cos", "atan2", "asin", "sqrt"):
    setattr(_SCALAR_OPS, _name, getattr(math, _name))
_SCALAR_OPS.clip = numba.njit(kinematics._ScalarOps.clip)  # type: ignore[attr-defined]
_SCALAR_OPS.floor_abs = numba.njit(kinematics._ScalarOps.floor_abs)  # type: ignore[attr-defined]


@overload(kinematics.ops)
def _ops(x):  # type: ignore[no-untyped-def]
    return lambda x: _SCALAR_OPS


KERNELS = (
    kinematics.euler_sincos, kinematics.matrix_from_sincos, kinematics.matrix_from_euler, kinematics.omega_times, kinematics.omega_solve,
    kinematics._sincos_phi_theta, kinematics.rotate, kinematics.rotate_back, kinematics.matrix_from_quaternion,
    kinematics.euler_from_matrix, kinematics.euler_rates_from_body_components, dynamics.wrench_from_acceleration,
    dynamics.acceleration_from_wrench,
)  # fmt: skip
"""The kernels compiled where a loop calls them."""
for _kernel in KERNELS:
    register_jitable(_kernel)


@numba.njit(cache=True)
def rotate_back_rows(euler, v):  # noqa: ANN001, ANN201
    """``R_b(eta)^T v`` for each row: world vectors ``v`` (N, 3) in body axes at the Euler angles ``euler`` (N, 3)
    rad (:func:`~hexa_gym.model.kinematics.rotate_back` of :func:`~hexa_gym.model.kinematics.matrix_from_euler`);
    returns (N, 3)."""
    out = np.empty((v.shape[0], 3))
    for i in range(v.shape[0]):
        r = kinematics.matrix_from_euler(euler[i, 0], euler[i, 1], euler[i, 2])
        out[i, 0], out[i, 1], out[i, 2] = kinematics.rotate_back(r, v[i, 0], v[i, 1], v[i, 2])
    return out
