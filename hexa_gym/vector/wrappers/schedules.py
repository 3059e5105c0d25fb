"""Wrenches of time on every vehicle: the batched ``WrenchSchedule``, ``WindShear``, ``WindBlow``, ``Payload``.

They evaluate the single-env wrappers' pure functions (:func:`~hexa_gym.wrappers.wind_shear_force` eq. 41,
:func:`~hexa_gym.wrappers.wind_blow_force` eq. 42, :func:`~hexa_gym.wrappers.payload_force` section 5.2) at
each vehicle's ``sim_time`` at the start of the control step, once per distinct time, and hold the result over
the step; the arguments are the single-env wrappers' and are checked with their checks.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any

from gymnasium.vector import VectorEnv

from hexa_gym.vector.wrappers.base import VectorDisturbance, per_vehicle_time
from hexa_gym.wrappers import payload_force, wind_blow_force, wind_shear_force
from hexa_gym.wrappers.base import MAX_FORCE_N, check_finite
from hexa_gym.wrappers.schedules import DEFAULT_PERIOD_S, check_period, check_window


class VectorWrenchSchedule(VectorDisturbance):
    """A wrench ``fn(t)`` of time (s) on every vehicle, at its own ``sim_time``: the batched ``WrenchSchedule``.

    ``fn`` returns a force (3,) in N (world), a wrench (6,) or ``(force, torque)`` (torque in N m, body), as for
    :class:`~hexa_gym.wrappers.WrenchSchedule`; it is held over each control step. ``source``: the name of
    the wrench source (default the single-env twin's, ``"WrenchSchedule"``).
    """

    twin = "WrenchSchedule"

    def __init__(self, env: VectorEnv, fn: Callable[[float], Any], source: str | None = None) -> None:
        if not callable(fn):
            raise TypeError(f"fn must be callable as fn(t), got {type(fn).__name__}")
        super().__init__(env, source)
        self._fn = fn

    def apply(self) -> None:
        base = self.env.unwrapped
        force, torque = per_vehicle_time(self._fn, base.sim_time)
        base.set_external_wrench(self.source, force, torque)


class _VectorPeriodicWind(VectorWrenchSchedule):
    force_fn: Callable[..., Any]

    def __init__(
        self, env: VectorEnv, amplitude: float, start: float, duration: float, period: float, source: str | None
    ) -> None:
        a = check_finite("amplitude", amplitude, "N", bound=MAX_FORCE_N)
        s, d = check_window(start, duration)
        fn = partial(type(self).force_fn, amplitude=a, start=s, duration=d, period=check_period(period))
        super().__init__(env, fn, source)


class VectorWindShear(_VectorPeriodicWind):
    """Eq. 41 on every vehicle (the batched :class:`~hexa_gym.wrappers.WindShear`; same arguments)."""

    twin = "WindShear"
    force_fn = staticmethod(wind_shear_force)

    def __init__(
        self,
        env: VectorEnv,
        amplitude: float = 0.5,
        start: float = 31.0,
        duration: float = 14.0,
        period: float = DEFAULT_PERIOD_S,
        source: str | None = None,
    ) -> None:
        super().__init__(env, amplitude, start, duration, period, source)


class VectorWindBlow(_VectorPeriodicWind):
    """Eq. 42 on every vehicle (the batched :class:`~hexa_gym.wrappers.WindBlow`; same arguments)."""

    twin = "WindBlow"
    force_fn = staticmethod(wind_blow_force)

    def __init__(
        self,
        env: VectorEnv,
        amplitude: float = 0.5,
        start: float = 22.0,
        duration: float = 10.0,
        period: float = DEFAULT_PERIOD_S,
        source: str | None = None,
    ) -> None:
        super().__init__(env, amplitude, start, duration, period, source)


class VectorPayload(VectorWrenchSchedule):
    """The section 5.2 payload force on every vehicle (the batched :class:`~hexa_gym.wrappers.Payload`)."""

    twin = "Payload"

    def __init__(
        self,
        env: VectorEnv,
        start: float = 10.0,
        duration: float = 12.0,
        force_z: float = -5.0,
        source: str | None = None,
    ) -> None:
        s, d = check_window(start, duration)
        fz = check_finite("force_z", force_z, "N", bound=MAX_FORCE_N)
        super().__init__(env, partial(payload_force, start=s, duration=d, force_z=fz), source)
