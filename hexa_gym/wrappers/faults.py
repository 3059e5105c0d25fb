"""Actuator faults as a wrapper: a shell over :class:`hexa_gym.disturbances.airframe.MotorFaultModel`."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from hexa_gym.disturbances.airframe import MotorFaultModel
from hexa_gym.protocol import State
from hexa_gym.wrappers.base import ZERO3, Array, DisturbanceWrapper, owned


class MotorFault(DisturbanceWrapper, gym.utils.RecordConstructorArgs):
    """Rotor ``rotor`` loses a fraction ``fraction`` of its thrust (and drag torque) from ``start``.

    At the first control step whose start time is >= ``start`` the wrapper multiplies the rotor's
    current effectiveness by ``1 - fraction`` (so faults stack); after ``duration`` it puts the
    value it found back. The controller is not told.

    Needs ``sim_time``, ``rotor_effectiveness`` and ``set_rotor_effectiveness`` and no airframe
    params: the rotor count is ``len(rotor_effectiveness)``, so any multirotor works.

    Parameters
    ----------
    env:
        An env with the protocol members in ``requires``, on ``env.unwrapped`` or on any
        wrapper of its chain (:mod:`hexa_gym.protocol`).
    rotor:
        0-based rotor index in ``[0, n_rotors - 1]`` (the paper's rotor i is index i - 1).
    fraction:
        Lost fraction of effectiveness in [0, 1] (1 = dead rotor).
    start:
        Time of the fault, s.
    duration:
        How long it lasts, s, in [0, inf] (default inf: permanent).
    source:
        Key in ``info["disturbance"]["sources"]`` (default ``"MotorFault"``), where ``"active"``,
        ``"rotor"``, ``"fraction"`` and ``"rotor_effectiveness"`` (n,) are reported.

    Example
    -------
    >>> import gymnasium as gym, hexa_gym
    >>> from hexa_gym.wrappers import MotorFault
    >>> env = MotorFault(gym.make("TiltedHexarotor-v0"), rotor=2, fraction=0.3, start=5.0)
    """

    uses_state = False
    requires = ("sim_time", "rotor_effectiveness", "set_rotor_effectiveness")

    def __init__(
        self,
        env: gym.Env,
        rotor: int = MotorFaultModel.rotor,
        fraction: float = MotorFaultModel.fraction,
        start: float = MotorFaultModel.start,
        duration: float = MotorFaultModel.duration,
        source: str | None = None,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, rotor=rotor, fraction=fraction, start=start, duration=duration, source=source
        )
        DisturbanceWrapper.__init__(self, env, source)
        self.model = MotorFaultModel(rotor, fraction, start, duration)
        self.model.check_rotors(len(np.asarray(self.base.rotor_effectiveness)))
        self.rotor, self.fraction = self.model.rotor, self.model.fraction
        self.state = self.model.init()

    @property
    def active(self) -> bool:
        """True while the fault is on."""
        return bool(self.state.active)

    def on_reset(self) -> dict[str, Any]:
        # env.reset restored the effectiveness given to the constructor.
        self.state = self.model.init()
        return self.detail()

    def apply(self, t: float, state: State | None) -> tuple[Array, Array, dict[str, Any]]:
        begin, end = self.model.transition(self.state, t)
        if begin or end:
            self.base.set_rotor_effectiveness(self.model.change(self.state, self.base.rotor_effectiveness, begin, end))
        return ZERO3, ZERO3, self.detail()

    def detail(self) -> dict[str, Any]:
        """Fault state for ``info``."""
        return {
            "active": bool(self.state.active),
            "rotor": self.rotor,
            "fraction": self.fraction,
            "rotor_effectiveness": owned(self.base.rotor_effectiveness),
        }
