"""The vector engine's physics: N free rigid bodies with rotor lag, held in arrays (numpy, no Python loop per vehicle).

One state object, :class:`BatchState`, holds everything that changes per vehicle; one function,
:func:`control_step`, advances it by a control step. With numba installed, :func:`control_step` can instead run
the same kernels compiled in one loop over the vehicles (:mod:`hexa_gym.vector._numba`), compiled on first use
and cached on disk.

State arrays are component-first, shape (k, N), so that unpacking gives one (N,) array per component and
the component kernels of :mod:`hexa_gym.model.kinematics`, :mod:`hexa_gym.model.dynamics` and
:mod:`hexa_gym.model.motor` run unchanged on a batch.

Integration: semi-implicit (symplectic) Euler at the physics rate, as Bullet integrates a free base
(``btMultiBody``): forces and the gyroscopic term at the current state give the accelerations; velocities are
stepped first, then the position with the new velocity and the attitude by the exact rotation
``q <- q exp(omega_b dt / 2)`` with the new body rates (:func:`hexa_gym.model.kinematics.integrate_quaternion`).
The rotor speeds step before the forces, with the exact first-order lag, as in the PyBullet env. The wrench
sum and the ground rule are written once for both paths (:mod:`hexa_gym.vector.kernels`).

Ground: the plane z = 0 is a rule, not a contact solver: a body whose centre of mass falls below
``GROUND_CLEARANCE`` is put back at that height at rest (velocity and angular velocity zero), as if it rested
on its landing gear. PyBullet resolves the same contact with its solver (friction, a little penetration).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hexa_gym.model.dynamics import rigid_body_accelerations, semi_implicit_euler
from hexa_gym.model.kinematics import integrate_quaternion, matrix_from_quaternion, rotate
from hexa_gym.model.motor import first_order_lag, lag_decay, rotor_thrust
from hexa_gym.model.params import GROUND_CLEARANCE
from hexa_gym.vector.kernels import rest_on_ground, total_wrench

Array = NDArray[np.float64]


@dataclass
class BatchState:
    """Everything that changes per vehicle, component-first, mutated in place by the vector env and
    :func:`control_step`.

    Attributes
    ----------
    position: (3, N) m, world. velocity: (3, N) m/s, world. quaternion: (4, N) body-to-world (x, y, z, w).
    omega_body: (3, N) rad/s, body. rotor_speeds: (n, N) rad/s. thrusts: (n, N) N (of the last sub-step).
    command: (n, N) rad/s, the rotor commands held over the control step. effectiveness: (n, N) in [0, 1],
    each rotor's thrust factor. force_world: (3, N) N and torque_body: (3, N) N m, the summed external wrench.
    steps: (N,) control steps since each vehicle's reset. took_off: (N,) bool (:mod:`hexa_gym.task.termination`).
    autoreset: (N,) bool, the vehicles the next step resets. n_clipped: (N,) and saturated: (N, n) bool, of the
    last action (:mod:`hexa_gym.task.info`). ever_reset: (N,) bool, the vehicles a reset has placed at a start.
    """

    position: Array
    velocity: Array
    quaternion: Array
    omega_body: Array
    rotor_speeds: Array
    thrusts: Array
    command: Array
    effectiveness: Array
    force_world: Array
    torque_body: Array
    steps: NDArray[np.int64]
    took_off: NDArray[np.bool_]
    autoreset: NDArray[np.bool_]
    n_clipped: NDArray[np.int64]
    saturated: NDArray[np.bool_]
    ever_reset: NDArray[np.bool_]

    def rotation(self) -> tuple:
        """The 9 row-major entries of each body-to-world matrix R_b (eq. 16), (N,) each, from ``quaternion``."""
        return matrix_from_quaternion(self.quaternion)

    @classmethod
    def zeros(cls, num_envs: int, n_rotors: int) -> BatchState:
        """N vehicles at the origin, level, at rest, rotors stopped and healthy, never reset."""
        quaternion = np.zeros((4, num_envs))
        quaternion[3] = 1.0
        three, rotors = (3, num_envs), (n_rotors, num_envs)
        counter, flag = np.zeros(num_envs, np.int64), np.zeros(num_envs, bool)
        return cls(
            position=np.zeros(three), velocity=np.zeros(three), quaternion=quaternion, omega_body=np.zeros(three),
            rotor_speeds=np.zeros(rotors), thrusts=np.zeros(rotors), command=np.zeros(rotors),
            effectiveness=np.ones(rotors), force_world=np.zeros(three), torque_body=np.zeros(three),
            steps=counter.copy(), took_off=flag.copy(), autoreset=flag.copy(), n_clipped=counter.copy(),
            saturated=np.zeros((num_envs, n_rotors), bool), ever_reset=flag.copy(),
        )  # fmt: skip


@dataclass
class BatchModel:
    """What the physics needs of the true params, per vehicle (see :class:`~hexa_gym.vector.params.BatchParams`).

    ``allocation`` is one (6, n) matrix when every vehicle shares its geometry, else (6, n, N).
    """

    mass: Array  # (N,) kg
    inertia: Array  # (3, N) kg m^2, diagonal
    k_f: Array  # (N,) N s^2
    decay_up: Array  # (N,)
    decay_down: Array  # (N,)
    allocation: Array
    g: float


def body_wrench(allocation: Array, thrusts: Array) -> Array:
    """Body wrench (force N, torque N m), shape (6, N), of rotor thrusts (n, N): ``F @ thrusts`` per vehicle."""
    if allocation.ndim == 2:
        return allocation @ thrusts
    return np.einsum("ijn,jn->in", allocation, thrusts)


try:  # the optional compiled loop over the same kernels (pip install numba)
    from hexa_gym.vector import _numba
except ImportError:  # pragma: no cover - depends on the environment
    _numba = None

HAVE_NUMBA = _numba is not None
"""Whether the optional numba kernel is available (``engine="auto"`` then uses it)."""


def control_step(state: BatchState, model: BatchModel, dt: float, substeps: int, use_numba: bool = False) -> None:
    """Advance every vehicle by ``substeps`` physics steps of ``dt`` s under its held rotor commands
    (``state.command``) and external wrench (``state.force_world``, ``state.torque_body``), in place.

    ``use_numba``: run the compiled loop of :mod:`hexa_gym.vector._numba` (the same kernels, needs numba) instead
    of the numpy array code. The control-step counter is the env's (it also runs the autoresets).
    """
    s = state
    gain = model.k_f * s.effectiveness  # (n, N): thrust gain of each rotor
    decay = lag_decay(s.rotor_speeds, s.command, model.decay_up, model.decay_down)  # fixed while held
    if use_numba:
        F = model.allocation if model.allocation.ndim == 3 else model.allocation[:, :, None]
        _numba.control_step_loop(
            s.position, s.velocity, s.quaternion, s.omega_body, s.rotor_speeds, s.thrusts, s.command,
            np.broadcast_to(decay, s.command.shape), gain, F, model.mass, model.inertia, s.force_world,
            s.torque_body, model.g, dt, substeps, GROUND_CLEARANCE,
        )  # fmt: skip
        return
    for _ in range(substeps):
        s.rotor_speeds = first_order_lag(s.rotor_speeds, s.command, decay)
        s.thrusts = rotor_thrust(gain, s.rotor_speeds)
        u = body_wrench(model.allocation, s.thrusts)
        force, torque = total_wrench(rotate(s.rotation(), *u[:3]), u[3:], s.force_world, s.torque_body)
        lin, ang = rigid_body_accelerations(force, torque, s.omega_body, model.mass, model.inertia, model.g)
        s.position, s.velocity = semi_implicit_euler(s.position, s.velocity, np.array(lin), dt)
        s.omega_body += np.multiply(ang, dt)
        s.quaternion[:] = integrate_quaternion(s.quaternion, *s.omega_body, dt)
        below = s.position[2] < GROUND_CLEARANCE
        if below.any():
            rest_on_ground(s.position, s.velocity, s.omega_body, below, GROUND_CLEARANCE)
