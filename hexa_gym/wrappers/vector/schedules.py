"""Wrenches of time on every vehicle: the batched ``WrenchSchedule``, ``WindShear``, ``WindBlow``, ``Payload``.

Shells over the same disturbances as the single-env wrappers (:mod:`hexa_gym.disturbances.schedules`: eq. 41,
eq. 42, the section 5.2 payload; :mod:`hexa_gym.disturbances.wrench_schedule`), evaluated at each vehicle's
``sim_time`` at the start of the control step and held over the step; the arguments, defaults and checks are
the disturbances' own, so they are the single-env wrappers'.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from gymnasium.vector import VectorEnv

from hexa_gym.disturbances.schedules import PayloadModel, WindBlowModel, WindShearModel
from hexa_gym.disturbances.wrench_schedule import WrenchFunction, WrenchScheduleModel
from hexa_gym.wrappers.vector.base import VectorModelWrapper

_SHEAR, _BLOW = WindShearModel(), WindBlowModel()


class VectorWrenchSchedule(VectorModelWrapper):
    """Any wrench of time (and optionally of the true state), or a piecewise-constant table, on every vehicle at
    its own ``sim_time``: the batched :class:`~hexa_gym.wrappers.WrenchSchedule` (give exactly one of ``fn`` and
    ``table``; the same forms and checks).

    ``fn(t)`` is called once per distinct vehicle time; ``fn(t, state)`` (a function that accepts two positional
    arguments) once per vehicle, with that vehicle's time and :class:`~hexa_gym.protocol.State`, as the single
    env calls it (a Python loop over vehicles), or, with ``vectorized=True``, once with the times (N,) and the
    batched state (every field with a leading axis of N), returning forces (N, 3), wrenches (N, 6) or a pair of
    (N, 3). ``source``: the name of the wrench source (default the twin's, ``"WrenchSchedule"``).
    """

    def __init__(
        self,
        env: VectorEnv,
        fn: WrenchFunction | None = None,
        table: Sequence[Sequence[Any]] | None = None,
        source: str | None = None,
        vectorized: bool = False,
    ) -> None:
        super().__init__(env, WrenchScheduleModel(fn, table, vectorized), source)


class VectorWindShear(VectorModelWrapper):
    """Eq. 41 on every vehicle (the batched :class:`~hexa_gym.wrappers.WindShear`; same arguments)."""

    def __init__(
        self,
        env: VectorEnv,
        amplitude: float = _SHEAR.amplitude,
        start: float = _SHEAR.start,
        duration: float = _SHEAR.duration,
        period: float = _SHEAR.period,
        source: str | None = None,
    ) -> None:
        super().__init__(env, WindShearModel(amplitude, start, duration, period), source)


class VectorWindBlow(VectorModelWrapper):
    """Eq. 42 on every vehicle (the batched :class:`~hexa_gym.wrappers.WindBlow`; same arguments)."""

    def __init__(
        self,
        env: VectorEnv,
        amplitude: float = _BLOW.amplitude,
        start: float = _BLOW.start,
        duration: float = _BLOW.duration,
        period: float = _BLOW.period,
        source: str | None = None,
    ) -> None:
        super().__init__(env, WindBlowModel(amplitude, start, duration, period), source)


class VectorPayload(VectorModelWrapper):
    """The section 5.2 payload force on every vehicle (the batched :class:`~hexa_gym.wrappers.Payload`; the same
    arguments: ``start`` is required, as there)."""

    def __init__(
        self,
        env: VectorEnv,
        start: float,
        duration: float = PayloadModel.duration,
        force_z: float = PayloadModel.force_z,
        source: str | None = None,
    ) -> None:
        super().__init__(env, PayloadModel(start, duration, force_z), source)
