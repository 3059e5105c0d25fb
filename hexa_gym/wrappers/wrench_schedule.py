"""The general wrench schedule as a wrapper: a shell over :class:`hexa_gym.disturbances.wrench_schedule.WrenchScheduleModel`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym

from hexa_gym.disturbances.wrench_schedule import WrenchFunction, WrenchScheduleModel
from hexa_gym.wrappers.base import ModelWrapper


class WrenchSchedule(ModelWrapper, gym.utils.RecordConstructorArgs):
    """Any external wrench as a function of time (and optionally of the true state), or a
    piecewise-constant table.

    Give exactly one of ``fn`` and ``table``.

    Parameters
    ----------
    env:
        An env with ``sim_time`` and ``set_external_wrench`` (plus ``true_state`` for ``fn(t, state)``).
    fn:
        ``fn(t)`` or ``fn(t, state)`` with ``t`` in s and ``state`` a
        :class:`hexa_gym.protocol.State`; it returns a force (3,) in N (world frame), a wrench
        (6,) = (force N world, torque N m body), or a ``(force, torque)`` pair. A function that
        accepts two positional arguments is given the state. What it returns is checked at every step.
    table:
        Rows ``(t_start, force_xyz)`` or ``(t_start, force_xyz, torque_xyz)`` with strictly
        increasing ``t_start`` (s). Each row holds from its start until the next row's; the last
        holds for ever; before the first the wrench is zero. End with a zero row to stop.
    source:
        Name of this wrapper's external-wrench source (default ``"WrenchSchedule"``).

    Example
    -------
    >>> import numpy as np, gymnasium as gym, hexa_gym
    >>> from hexa_gym.wrappers import WrenchSchedule
    >>> gust = WrenchSchedule(gym.make("TiltedHexarotor-v0"), table=[(2.0, (1.0, 0, 0)), (3.0, (0, 0, 0))])
    >>> drag = WrenchSchedule(gust, fn=lambda t, s: -0.1 * s.velocity)   # linear drag, N
    """

    def __init__(
        self,
        env: gym.Env,
        fn: WrenchFunction | None = None,
        table: Sequence[Sequence[Any]] | None = None,
        source: str | None = None,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, fn=fn, table=table, source=source)
        ModelWrapper.__init__(self, env, WrenchScheduleModel(fn, table), source)
