"""The two rules of the vector engine that are its own, written once for its numpy and numba paths.

:func:`total_wrench` sums the rotors' wrench and the wrappers' external wrench; :func:`rest_on_ground` is the
ground rule. Both run vehicle by vehicle (the numba loop of :mod:`hexa_gym.vector._numba`) and on whole (N,) rows
(the numpy path of :mod:`hexa_gym.vector.engine`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def total_wrench(rotor_force_world, rotor_torque_body, force_world, torque_body) -> tuple:
    """``(force N world, torque N m body)`` on a body: the rotors' force (already rotated to the world by R_b,
    eq. 16) plus the external world force, the rotors' body torque plus the external body torque.

    Each argument is 3 indexable components (floats or (N,) rows)."""
    force = (
        rotor_force_world[0] + force_world[0],
        rotor_force_world[1] + force_world[1],
        rotor_force_world[2] + force_world[2],
    )
    torque = (
        rotor_torque_body[0] + torque_body[0],
        rotor_torque_body[1] + torque_body[1],
        rotor_torque_body[2] + torque_body[2],
    )
    return force, torque


def rest_on_ground(
    position: NDArray[np.float64], velocity: NDArray[np.float64], omega_body: NDArray[np.float64], index, clearance
) -> None:
    """The ground rule, in place on (3, N) arrays, for the vehicles ``index`` whose centre of mass is below
    ``clearance`` m: each is put back at that height at rest (velocity and body rates zero), as if it stood on its
    landing gear. ``index`` is one vehicle (the numba loop) or a bool mask of them (numpy)."""
    position[2, index] = clearance
    velocity[:, index] = 0.0
    omega_body[:, index] = 0.0
