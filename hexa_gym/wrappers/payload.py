"""A payload as a change of the simulated airframe, not a pure force: a shell over
:class:`hexa_gym.disturbances.airframe.PayloadMassModel` (the load, its checks, and the params with it on)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike

from hexa_gym.disturbances.airframe import (
    LOAD_RULE,
    PayloadMassModel,
    airframe_default,
    gravity_of,
    payload_torque_body,
)
from hexa_gym.protocol import State
from hexa_gym.wrappers.base import ZERO3, Array, WrenchWrapper, airframe_mass


class PayloadMass(WrenchWrapper, gym.utils.RecordConstructorArgs):
    """The payload of section 5.2 as extra mass in the engine for a time window.

    The default ``mass`` is 5 N / g = 0.51 kg, the load whose weight is the paper's -5 N (a
    quarter of the weight of its 2.1 kg hexarotor: give your airframe's load). At the
    start of the window the wrapper reads the current true params, adds the load (see
    :func:`~hexa_gym.disturbances.airframe.payload_params`) and sets them; at its end it takes the load
    off again. An offset load adds its gravity torque about the centre of mass. The controller's nominal
    params are untouched.

    Parameters
    ----------
    env:
        An env with the protocol members in ``requires``, on ``env.unwrapped`` or on any
        wrapper of its chain (:mod:`hexa_gym.protocol`).
    start:
        Time the load is picked up, s.
    duration:
        How long it is carried, s (>= 0, default 12 s).
    mass:
        Load mass in kg, in (0, 1e6]. Default 0.51 kg; if the env's ``true_params.mass`` is more than
        3 x off 2.1 kg, the same fraction of its mass (a quarter of its weight), with a warning that says so
        (:func:`~hexa_gym.disturbances.airframe.airframe_default`).
    com_offset:
        Load position relative to the centre of mass, m, body frame, shape (3,), each within
        +-100 m; default at the centre of mass (no torque).
    source:
        Name of this wrapper's external-wrench source (default ``"PayloadMass"``).

    Needs ``sim_time``, ``set_external_wrench``, ``true_state``, ``true_params`` and
    ``set_true_params``; the params may be of any type with ``mass`` and ``inertia`` (and ``g``,
    else :data:`hexa_gym.model.params.GRAVITY`), see :mod:`hexa_gym.disturbances.airframe`.

    ``info["disturbance"]["sources"][source]`` holds ``added_mass_kg`` and
    ``gravity_force_world`` (N, the load's weight while carried: what an observer should see,
    though it is not an external force of the protocol), beside the torque actually set.

    Example
    -------
    >>> import gymnasium as gym, hexa_gym
    >>> from hexa_gym.wrappers import PayloadMass
    >>> env = PayloadMass(gym.make("TiltedHexarotor-v0"), start=15.0, com_offset=(0.05, 0.0, -0.1))
    """

    requires = ("sim_time", "set_external_wrench", "true_state", "true_params", "set_true_params")

    def __init__(
        self,
        env: gym.Env,
        start: float,
        duration: float = PayloadMassModel.duration,
        mass: float | None = None,
        com_offset: ArrayLike = PayloadMassModel.com_offset,
        source: str | None = None,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, start=start, duration=duration, mass=mass, com_offset=com_offset, source=source
        )
        if mass is None:
            mass = airframe_default("PayloadMass", "mass", PayloadMassModel.mass, airframe_mass(env), 1.0, LOAD_RULE)
        self.model = PayloadMassModel(start, duration, mass, com_offset)
        WrenchWrapper.__init__(self, env, source)
        self.model.check_airframe(self.base.true_params)
        self._before: Any = None
        self._loaded: Any = None

    @property
    def carrying(self) -> bool:
        """True while the load is on."""
        return self._loaded is not None

    def on_reset(self) -> dict[str, Any]:
        # env.reset restored the constructor params: the load is off.
        self._before = self._loaded = None
        return self.wrench_detail()

    def wrench(self, t: float, state: State) -> tuple[Array, Array]:
        m = self.model
        on = m.carried(t)
        if on and self._loaded is None:
            self._before = self.base.true_params
            self._loaded = m.loaded(self._before)
            self.base.set_true_params(self._loaded)
        elif not on and self._loaded is not None:
            self.base.set_true_params(m.unloaded(self.base.true_params, self._before, self._loaded))
            self._before = self._loaded = None
        if self._loaded is None or not np.any(m.com_offset):
            return ZERO3, ZERO3
        return ZERO3, payload_torque_body(state.rotation, m.mass, m.com_offset, gravity_of(self._loaded))

    def wrench_detail(self) -> dict[str, Any]:
        m = self.model.mass if self.carrying else 0.0
        g = gravity_of(self.base.true_params)
        return {"added_mass_kg": m, "gravity_force_world": np.array([0.0, 0.0, -m * g])}
