"""The small protocol that disturbance wrappers use on ``env.unwrapped``.

Any environment can host hexa_gym's wrappers if its unwrapped env provides these members
(``TiltedHexarotorEnv`` does; ``tests/`` holds a toy env that implements only this):

==============================================  ===============================================
member                                          meaning
==============================================  ===============================================
``sim_time`` (float, read-only)                 simulated time in s since reset
``set_external_wrench(source, force_world,      set the force (N, world frame) and torque (N m,
torque_body)``                                  body frame) from ``source``; it persists until
                                                changed; different sources add up
``clear_external_wrench(source=None)``          remove one source, or all of them
``external_wrench`` (read-only)                 the summed ``(force_world, torque_body)``
``true_state`` (read-only)                      a :class:`State` of the true (noise-free) body
``true_params`` (read-only)                     the :class:`~hexa_gym.params.HexarotorParams`
                                                the engine simulates now
``set_true_params(params)``                     change the simulated airframe (mass, inertia,
                                                k_f, sigma, motor lags); controllers are not told
``rotor_effectiveness`` (read-only, (n,))       per-rotor thrust factor in [0, 1]
``set_rotor_effectiveness(values)``             set it (1 = healthy, 0 = dead rotor)
``np_random``                                   the env's seeded generator
==============================================  ===============================================

``reset`` clears every external wrench source, restores the params and effectiveness given to
the constructor; wrappers re-apply what they need after ``reset``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

PROTOCOL_MEMBERS: tuple[str, ...] = (
    "sim_time",
    "set_external_wrench",
    "clear_external_wrench",
    "external_wrench",
    "true_state",
    "true_params",
    "set_true_params",
    "rotor_effectiveness",
    "set_rotor_effectiveness",
    "np_random",
)


@dataclass(frozen=True)
class State:
    """True rigid-body state.

    Attributes
    ----------
    position:
        Centre of mass in the world frame, m, shape (3,).
    euler:
        (phi, theta, psi) in rad, Z-Y-X (eq. 16), shape (3,).
    velocity:
        Linear velocity in the world frame, m/s, shape (3,).
    euler_rates:
        Time derivative of ``euler``, rad/s, shape (3,).
    angular_velocity_body:
        Angular velocity in the body frame, rad/s, shape (3,).
    rotation:
        Body-to-world rotation matrix, shape (3, 3).
    """

    position: Array
    euler: Array
    velocity: Array
    euler_rates: Array
    angular_velocity_body: Array
    rotation: Array

    @property
    def x1(self) -> Array:
        """Paper's x1 = (p, eta), shape (6,)."""
        return np.concatenate([self.position, self.euler])

    @property
    def x2(self) -> Array:
        """Paper's x2 = (p-dot, eta-dot), shape (6,)."""
        return np.concatenate([self.velocity, self.euler_rates])


def check_protocol(env: Any) -> Any:
    """Return ``env.unwrapped`` if it implements the wrapper protocol, else raise ``TypeError``.

    The error names every missing member.
    """
    base = getattr(env, "unwrapped", env)
    missing = [name for name in PROTOCOL_MEMBERS if not hasattr(base, name)]
    if missing:
        raise TypeError(
            f"{type(base).__name__} does not implement the hexa_gym wrapper protocol: missing "
            f"{', '.join(missing)} (see hexa_gym.protocol)"
        )
    return base
