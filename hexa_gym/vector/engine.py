"""The vector engine's physics: N free rigid bodies with rotor lag, held in arrays (numpy, no Python loop per vehicle).

With numba installed, :func:`control_step` can instead run the same kernels compiled in one loop
(:mod:`hexa_gym.vector._numba`): about 1.5 times the env steps per second at N = 1024, after about 1 s
of compilation on first use (0.1 s once cached on disk).

State arrays are component-first, shape (k, N), so that unpacking gives one (N,) array per component and
the component kernels of :mod:`hexa_gym.model.kinematics`, :mod:`hexa_gym.model.dynamics` and :mod:`hexa_gym.model.motor`
run unchanged on a batch.

Integration: semi-implicit (symplectic) Euler at the physics rate, as Bullet integrates a free base
(``btMultiBody``): forces and the gyroscopic term at the current state give the accelerations; velocities are
stepped first, then the position with the new velocity and the attitude by the exact rotation
``q <- q exp(omega_b dt / 2)`` with the new body rates (:func:`hexa_gym.model.kinematics.integrate_quaternion`).
The rotor speeds step before the forces, with the exact first-order lag, as in the PyBullet env.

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
from hexa_gym.task.initial_state import GROUND_CLEARANCE

Array = NDArray[np.float64]

try:  # the optional compiled loop over the same kernels (pip install numba)
    from hexa_gym.vector import _numba
except ImportError:  # pragma: no cover - depends on the environment
    _numba = None

HAVE_NUMBA = _numba is not None
"""Whether the optional numba kernel is available (``engine="auto"`` then uses it)."""


@dataclass
class BatchState:
    """Rigid-body and rotor state of N vehicles (component-first arrays, mutated in place by :func:`control_step`).

    Attributes
    ----------
    position: (3, N) m, world. velocity: (3, N) m/s, world. quaternion: (4, N) body-to-world (x, y, z, w).
    omega_body: (3, N) rad/s, body. rotor_speeds: (n, N) rad/s. thrusts: (n, N) N (of the last sub-step).
    rotation: see below.
    """

    position: Array
    velocity: Array
    quaternion: Array
    omega_body: Array
    rotor_speeds: Array
    thrusts: Array
    rotation: tuple | None = None
    """The 9 row-major entries of each body-to-world matrix, (N,) each, of the current ``quaternion``, or None
    (not computed yet; whoever writes ``quaternion`` outside :func:`control_step` sets it to None)."""

    def rotation_matrix(self) -> tuple:
        """:attr:`rotation`, computed from ``quaternion`` if needed (:func:`matrix_from_quaternion`)."""
        if self.rotation is None:
            self.rotation = matrix_from_quaternion(self.quaternion)
        return self.rotation

    @classmethod
    def zeros(cls, num_envs: int, n_rotors: int) -> BatchState:
        q = np.zeros((4, num_envs))
        q[3] = 1.0
        z3 = np.zeros((3, num_envs))
        zn = np.zeros((n_rotors, num_envs))
        return cls(z3.copy(), z3.copy(), q, z3.copy(), zn.copy(), zn.copy())


@dataclass
class BatchModel:
    """What the physics needs of the true params, per vehicle (see :class:`~hexa_gym.vector.params.BatchParams`).

    ``allocation`` is one (6, n) matrix when every vehicle shares its geometry, else (6, n, N).
    """

    mass: Array  # (N,) kg
    inertia: Array  # (3, N) kg m^2, diagonal
    gain: Array  # (n, N) N s^2: k_f times rotor effectiveness
    decay_up: Array  # (N,)
    decay_down: Array  # (N,)
    allocation: Array
    g: float


def body_wrench(model: BatchModel, thrusts: Array) -> Array:
    """Body wrench (force N, torque N m), shape (..., 6, N), of rotor thrusts (..., n, N): ``F @ thrusts`` per vehicle."""
    F = model.allocation
    if F.ndim == 2:
        return F @ thrusts
    return np.einsum("ijn,...jn->...in", F, thrusts)


def control_step(
    state: BatchState,
    command: Array,
    model: BatchModel,
    force_world: Array,
    torque_body: Array,
    dt: float,
    substeps: int,
    use_numba: bool = False,
) -> None:
    """Advance every vehicle by ``substeps`` physics steps of ``dt`` s under held rotor commands (in place).

    ``command``: rotor speed commands (n, N) rad/s; ``force_world`` (3, N) N and ``torque_body`` (3, N) N m:
    the external wrench, held too. ``use_numba``: run the compiled loop of :mod:`hexa_gym.vector._numba` (the
    same kernels, needs numba) instead of the numpy array code.

    The numpy path first steps the rotors through every sub-step (their lag depends on the command only, not on
    the body), so that the thrusts and body wrenches of all sub-steps come from one call each, then steps the
    rigid bodies (:func:`rigid_body_step`).
    """
    decay = lag_decay(state.rotor_speeds, command, model.decay_up, model.decay_down)  # fixed while held
    if use_numba:
        F = model.allocation if model.allocation.ndim == 3 else model.allocation[:, :, None]
        s = state
        _numba.control_step_loop(
            s.position, s.velocity, s.quaternion, s.omega_body, s.rotor_speeds, s.thrusts, command,
            np.broadcast_to(decay, command.shape), model.gain, F, model.mass, model.inertia, force_world,
            torque_body, model.g, dt, substeps, GROUND_CLEARANCE,
        )  # fmt: skip
        state.rotation = None
        return
    speeds = np.empty((substeps,) + command.shape)
    w = state.rotor_speeds
    for k in range(substeps):
        w = speeds[k] = first_order_lag(w, command, decay)
    thrusts = rotor_thrust(model.gain, speeds)  # (substeps, n, N)
    wrenches = body_wrench(model, thrusts)  # (substeps, 6, N)
    state.rotor_speeds, state.thrusts = speeds[-1], thrusts[-1]
    torques = wrenches[:, 3:] + torque_body if torque_body.any() else wrenches[:, 3:]  # external torque: body axes
    external = force_world if force_world.any() else None
    for k in range(substeps):
        rigid_body_step(state, wrenches[k, :3], torques[k], model, external, dt)


def rigid_body_step(
    state: BatchState, force_body: Array, torque_body: Array, model: BatchModel, force_world: Array | None, dt: float
) -> None:
    """Advance every rigid body by one physics step of ``dt`` s (in place), under the rotors' body force (3, N),
    the total body torque (3, N) N m and the external world force (3, N) N (None: zero): semi-implicit Euler, then
    the ground rule."""
    gx, gy, gz = rotate(state.rotation_matrix(), *force_body)
    if force_world is not None:
        gx += force_world[0]
        gy += force_world[1]
        gz += force_world[2]
    lin, ang = rigid_body_accelerations((gx, gy, gz), torque_body, state.omega_body, model.mass, model.inertia, model.g)
    state.position, state.velocity = semi_implicit_euler(state.position, state.velocity, np.array(lin), dt)
    omega = state.omega_body
    omega += np.multiply(ang, dt)
    q = integrate_quaternion(state.quaternion, *omega, dt)
    quat = state.quaternion
    for k in range(4):
        quat[k] = q[k]
    state.rotation = matrix_from_quaternion(quat)  # for the next sub-step and the observation
    below = state.position[2] < GROUND_CLEARANCE
    if below.any():
        state.position[2, below] = GROUND_CLEARANCE
        state.velocity[:, below] = 0.0
        state.omega_body[:, below] = 0.0
