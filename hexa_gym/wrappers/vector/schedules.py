"""Wrenches of time on every vehicle: the batched ``WrenchSchedule``, ``WindShear``, ``WindBlow``, ``Payload``.

They evaluate the single-env wrappers' pure functions (:func:`~hexa_gym.wrappers.wind_shear_force` eq. 41,
:func:`~hexa_gym.wrappers.wind_blow_force` eq. 42, :func:`~hexa_gym.wrappers.payload_force` section 5.2) at
each vehicle's ``sim_time`` at the start of the control step, once per distinct time, and hold the result over
the step; the arguments are the single-env wrappers' and are checked with their checks.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import fields
from functools import partial
from typing import Any

import numpy as np
from gymnasium.vector import VectorEnv

from hexa_gym.protocol import State
from hexa_gym.validation import MAX_FORCE_N, MAX_TORQUE_NM, check_finite
from hexa_gym.wrappers.schedules import (
    DEFAULT_PERIOD_S,
    check_period,
    check_window,
    payload_force,
    wind_blow_force,
    wind_shear_force,
)
from hexa_gym.wrappers.vector.base import Array, VectorDisturbance, per_vehicle_time
from hexa_gym.wrappers.wrench_schedule import WrenchFunction, accepts_state, check_table, checked_wrench, table_wrench


class VectorWrenchSchedule(VectorDisturbance):
    """Any wrench of time (and optionally of the true state), or a piecewise-constant table, on every vehicle at
    its own ``sim_time``: the batched :class:`~hexa_gym.wrappers.WrenchSchedule` (give exactly one of ``fn`` and
    ``table``; the same forms and checks, through its pure functions).

    ``fn(t)`` is called once per distinct vehicle time; ``fn(t, state)`` (a function that accepts two positional
    arguments) once per vehicle, with that vehicle's time and :class:`~hexa_gym.protocol.State`, as the single
    env calls it (a Python loop over vehicles), or, with ``vectorized=True``, once with the times (N,) and the
    batched state (every field with a leading axis of N), returning forces (N, 3), wrenches (N, 6) or a pair of
    (N, 3). It returns a force (3,) in N (world), a wrench (6,) or ``(force, torque)`` (torque in N m, body).
    ``table``: rows ``(t_start, force_xyz[, torque_xyz])`` as for the single env. The wrench is held over each
    control step. ``source``: the name of the wrench source (default the twin's, ``"WrenchSchedule"``).
    """

    twin = "WrenchSchedule"

    def __init__(
        self,
        env: VectorEnv,
        fn: WrenchFunction | None = None,
        table: Sequence[Sequence[Any]] | None = None,
        source: str | None = None,
        vectorized: bool = False,
    ) -> None:
        if (fn is None) == (table is None):
            raise ValueError("give exactly one of fn (a function of time) and table (piecewise constant)")
        if fn is not None and not callable(fn):
            raise TypeError(f"fn must be callable as fn(t) or fn(t, state), got {type(fn).__name__}")
        if not isinstance(vectorized, bool):
            raise TypeError(f"vectorized must be True or False, got {vectorized!r}")
        self._table = None if table is None else check_table(table)
        self._with_state = fn is not None and accepts_state(fn)
        if vectorized and not self._with_state:
            raise ValueError("vectorized=True needs fn(t, state) (a function of time alone is called per time)")
        self.requires = ("sim_time", "set_external_wrench") + (("true_state",) if self._with_state else ())
        super().__init__(env, source)
        self._fn, self._vectorized = fn, vectorized

    def apply(self) -> None:
        base = self.base
        t = np.asarray(base.sim_time, dtype=float)
        if self._table is not None:
            force, torque = table_wrench(*self._table, t)
        elif not self._with_state:
            force, torque = per_vehicle_time(self._fn, t)
        elif self._vectorized:
            force, torque = self._batch_wrench(t, base.true_state)
        else:
            state = base.true_state
            rows = [
                checked_wrench(
                    self._fn(float(t[i]), State(**{f.name: getattr(state, f.name)[i] for f in fields(state)})), t[i]
                )
                for i in range(len(t))
            ]
            force, torque = np.array([r[0] for r in rows]), np.array([r[1] for r in rows])
        self.set_wrench(np.asarray(force, dtype=float), np.asarray(torque, dtype=float))

    def _batch_wrench(self, t: Array, state: State) -> tuple[Array, Array]:
        """``fn(times, batched state)`` as (N, 3) force and torque, checked as the single env checks one."""
        n = len(t)
        value = self._fn(t, state)
        if isinstance(value, tuple | list) and len(value) == 2:
            force, torque = (np.asarray(v, dtype=float) for v in value)
        else:
            w = np.asarray(value, dtype=float)
            force, torque = (w[:, :3], w[:, 3:]) if w.shape == (n, 6) else (w, np.zeros((n, 3)))
        if force.shape != (n, 3) or torque.shape != (n, 3):
            raise ValueError(
                f"a vectorized fn must return forces ({n}, 3), wrenches ({n}, 6) or a pair of ({n}, 3), "
                f"got shapes {force.shape} and {torque.shape}"
            )
        if not (np.all(np.abs(force) <= MAX_FORCE_N) and np.all(np.abs(torque) <= MAX_TORQUE_NM)):
            raise ValueError(
                f"fn returned a non-finite or out-of-bounds wrench (each axis must be finite and within "
                f"{MAX_FORCE_N:g} N, {MAX_TORQUE_NM:g} N m)"
            )
        return force, torque


class _VectorPeriodicWind(VectorWrenchSchedule):
    force_fn: Callable[..., Any]

    def __init__(
        self, env: VectorEnv, amplitude: float, start: float, duration: float, period: float, source: str | None
    ) -> None:
        a = check_finite("amplitude", amplitude, "N", bound=MAX_FORCE_N)
        s, d = check_window(start, duration)
        fn = partial(type(self).force_fn, amplitude=a, start=s, duration=d, period=check_period(period))
        super().__init__(env, fn=fn, source=source)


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
    """The section 5.2 payload force on every vehicle (the batched :class:`~hexa_gym.wrappers.Payload`; the same
    arguments: ``start`` is required, as there)."""

    twin = "Payload"

    def __init__(
        self,
        env: VectorEnv,
        start: float,
        duration: float = 12.0,
        force_z: float = -5.0,
        source: str | None = None,
    ) -> None:
        s, d = check_window(start, duration)
        fz = check_finite("force_z", force_z, "N", bound=MAX_FORCE_N)
        super().__init__(env, fn=partial(payload_force, start=s, duration=d, force_z=fz), source=source)
