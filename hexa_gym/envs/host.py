"""Hosting the wrappers in an env of one's own: the external-wrench registry and PyBullet glue.

:class:`WrenchRegistry` holds the external wrench of every source and sums them;
:class:`ExternalWrenchMixin` gives an env (or a ``gymnasium.Wrapper`` adapter) the protocol's
``set_external_wrench``, ``clear_external_wrench`` and ``external_wrench`` backed by one.
The env then has two duties:

1. **apply the sum at every physics sub-step**: PyBullet clears applied forces after each
   ``stepSimulation``, so applying once per control step delivers only ``1 / substeps`` of the
   force. For PyBullet that is one line before each ``stepSimulation``:
   ``self.external_wrenches.apply_pybullet(body_id, client_id)``;
2. **clear it on reset**: ``self.external_wrenches.clear()``.

Frame conventions (those of :mod:`hexa_gym.protocol`): the force is in the **world** frame (ENU,
z up, gravity along -z) and acts at the centre of mass; the torque is in the **body** frame
(forward-left-up). :meth:`WrenchRegistry.apply_pybullet` rotates the torque to the world frame
itself and applies both with ``WORLD_FRAME`` (PyBullet's ``LINK_FRAME`` torque on a base has
not been reliable across versions). :func:`pybullet_true_state` reads a PyBullet base as a
:class:`~hexa_gym.protocol.State` with Z-Y-X Euler angles. PyBullet is imported only inside
these two functions; the rest is engine-free.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from hexa_gym.model.kinematics import euler_from_rotation, euler_rates_from_body_rates
from hexa_gym.protocol import State
from hexa_gym.validation import Array, vector_floats


class WrenchRegistry:
    """External wrenches by source: ``set`` replaces a source's wrench, ``total`` is the sum.

    Example
    -------
    >>> from hexa_gym.envs.host import WrenchRegistry
    >>> reg = WrenchRegistry()
    >>> reg.set("wind", force_world=(1.0, 0.0, 0.0))
    >>> reg.set("load", force_world=(0.0, 0.0, -5.0), torque_body=(0.0, 0.1, 0.0))
    >>> force, torque = reg.total
    >>> force.tolist(), torque.tolist()
    ([1.0, 0.0, -5.0], [0.0, 0.1, 0.0])
    >>> reg.clear()
    >>> reg.total[0].tolist()
    [0.0, 0.0, 0.0]
    """

    def __init__(self) -> None:
        self._sources: dict[str, tuple[float, ...]] = {}  # per source: fx, fy, fz (world), tx, ty, tz (body)
        self._sum_floats: tuple[float, ...] | None = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # None: to sum when read

    def set(
        self, source: str, force_world: ArrayLike = (0.0, 0.0, 0.0), torque_body: ArrayLike = (0.0, 0.0, 0.0)
    ) -> None:
        """Set the force (N, world frame) and torque (N m, body frame) of ``source``; ``ValueError`` if not finite (3,)."""
        if not isinstance(source, str):
            raise TypeError(f"source must be a string, got {source!r}")
        f = vector_floats(f"force_world of {source!r}", force_world, "N")
        t = vector_floats(f"torque_body of {source!r}", torque_body, "N m")
        self._sources[source] = (*f, *t)
        self._sum_floats = None

    def set_checked(self, source: str, force_world: Array, torque_body: Array) -> None:
        """:meth:`set` without its checks, for a layer that checked what it computes from (a wrapper's model,
        every step): ``force_world`` and ``torque_body`` are finite float64 arrays of shape (3,)."""
        self._sources[source] = (*force_world.tolist(), *torque_body.tolist())
        self._sum_floats = None  # summed once when read, after all the sources of a step are set

    def clear(self, source: str | None = None) -> None:
        """Remove the wrench of ``source``, or of every source when ``source`` is None."""
        if source is None:
            self._sources.clear()
        else:
            self._sources.pop(source, None)
        self._sum_floats = None

    @property
    def sources(self) -> dict[str, tuple[Array, Array]]:
        """A copy of the per-source ``(force_world, torque_body)``."""
        return {k: (np.array(v[:3]), np.array(v[3:])) for k, v in self._sources.items()}

    @property
    def total(self) -> tuple[Array, Array]:
        """Summed ``(force_world N, torque_body N m)``, new arrays of shape (3,) each."""
        s = self.total_floats
        return np.array(s[:3]), np.array(s[3:])

    @property
    def total_floats(self) -> tuple[float, ...]:
        """The sum as 6 plain floats ``(fx, fy, fz)`` N (world) and ``(tx, ty, tz)`` N m (body), for step loops."""
        if self._sum_floats is None:
            fx = fy = fz = tx = ty = tz = 0.0
            for a, b, c, d, e, f in self._sources.values():  # in the order the sources were first set
                fx, fy, fz, tx, ty, tz = fx + a, fy + b, fz + c, tx + d, ty + e, tz + f
            self._sum_floats = (fx, fy, fz, tx, ty, tz)
        return self._sum_floats

    def apply_pybullet(self, body: int, client: int = 0) -> None:
        """Apply the summed wrench to the base of PyBullet body ``body`` for the next physics step.

        Call it at **every physics sub-step**, right before ``pybullet.stepSimulation``. The force
        acts at the base's centre of mass, in the world frame; the body-frame torque is rotated
        to the world frame with the base's current orientation. Nothing is applied when the
        sum is zero.
        """
        s = self.total_floats
        if not any(s):
            return
        import pybullet as p  # the only engine code of the wrappers; imported on use

        pos, quat = p.getBasePositionAndOrientation(body, physicsClientId=client)
        rotation = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
        torque_world = rotation.dot(np.array(s[3:]))
        p.applyExternalForce(body, -1, list(s[:3]), pos, p.WORLD_FRAME, physicsClientId=client)
        p.applyExternalTorque(body, -1, torque_world.tolist(), p.WORLD_FRAME, physicsClientId=client)


class ExternalWrenchMixin:
    """The protocol's wrench members for any env class, backed by a :class:`WrenchRegistry`.

    Put it first among the bases (``class MyEnv(ExternalWrenchMixin, TheirEnv)``) or on a
    ``gymnasium.Wrapper`` adapter; then apply ``self.external_wrenches`` at every physics
    sub-step and clear it in ``reset`` (see the module doc). An env that caches the sum (as plain
    floats for its step loop, say) overrides :meth:`_external_wrench_changed`, called after every change.
    """

    def _external_wrench_changed(self) -> None:
        """Hook: the summed wrench has changed (``set_external_wrench`` or ``clear_external_wrench``)."""

    @property
    def external_wrenches(self) -> WrenchRegistry:
        """The registry (created on first use)."""
        reg = self.__dict__.get("_hexa_gym_wrenches")
        if reg is None:
            reg = self.__dict__["_hexa_gym_wrenches"] = WrenchRegistry()
        return reg

    def set_external_wrench(
        self, source: str, force_world: ArrayLike = (0.0, 0.0, 0.0), torque_body: ArrayLike = (0.0, 0.0, 0.0)
    ) -> None:
        """Set the force (N, world frame) and torque (N m, body frame) of ``source``.

        It persists until this source sets it again or :meth:`clear_external_wrench`; the wrenches of
        different sources add up.
        """
        self.external_wrenches.set(source, force_world, torque_body)
        self._external_wrench_changed()

    def set_checked_external_wrench(self, source: str, force_world: Array, torque_body: Array) -> None:
        """:meth:`set_external_wrench` for hexa_gym's wrappers, whose models compute the wrench from checked
        arguments: finite float64 arrays of shape (3,), set without checking them again at every step."""
        self.external_wrenches.set_checked(source, force_world, torque_body)
        self._external_wrench_changed()

    def clear_external_wrench(self, source: str | None = None) -> None:
        """Remove the wrench of ``source``, or of every source when ``source`` is None."""
        self.external_wrenches.clear(source)
        self._external_wrench_changed()

    @property
    def external_wrench(self) -> tuple[Array, Array]:
        """Summed ``(force_world N, torque_body N m)``."""
        return self.external_wrenches.total


def pybullet_true_state(body: int, client: int = 0) -> State:
    """The true state of a PyBullet base as a :class:`~hexa_gym.protocol.State`.

    Position and linear velocity of the base's centre of mass in the world frame (m, m/s), Z-Y-X
    Euler angles from its orientation (rad), body angular velocity ``R^T omega_world`` (rad/s)
    and the Euler rates from it (rad/s).
    """
    import pybullet as p  # imported on use

    pos, quat = p.getBasePositionAndOrientation(body, physicsClientId=client)
    vel, ang = p.getBaseVelocity(body, physicsClientId=client)
    rotation = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
    euler = euler_from_rotation(rotation)
    omega_b = rotation.T.dot(np.asarray(ang, dtype=float))
    return State(
        position=np.asarray(pos, dtype=float),
        euler=euler,
        velocity=np.asarray(vel, dtype=float),
        euler_rates=euler_rates_from_body_rates(euler, omega_b),
        angular_velocity_body=omega_b,
        rotation=rotation,
    )
