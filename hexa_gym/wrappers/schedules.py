"""Deterministic force schedules: the paper's wind shear (eq. 41), wind blow (eq. 42), payload
(section 5.2), and the general :class:`WrenchSchedule`.

The equations are pure functions (``wind_shear_force``, ``wind_blow_force``, ``payload_force``)
so that tests and plots can evaluate them without an env; the wrappers evaluate them at the
``sim_time`` at the start of each control step and hold the result for the step.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Iterable, Sequence
from functools import partial
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike

from hexa_gym.protocol import State
from hexa_gym.validation import (
    MAX_FORCE_N,
    MAX_TORQUE_NM,
    as_float_array,
    as_real,
    check_finite,
    check_nonnegative,
    check_vector3,
)
from hexa_gym.wrappers.base import ZERO3, Array, WrenchWrapper

WrenchFunction = Callable[..., Any]
"""``f(t)`` or ``f(t, state)`` returning a force (3,), a wrench (6,) or ``(force, torque)``."""

DEFAULT_PERIOD_S = 4.0 * math.pi
"""Period of eqs. 41/42 in s: cos(t/2) repeats every 4 pi s."""


def active_window(t: ArrayLike, start: float, duration: float) -> Any:
    """True on the closed window ``start <= t <= start + duration`` (times in s); a bool for a
    scalar ``t``, a bool array of the shape of ``t`` for an array."""
    if np.ndim(t) == 0:
        return bool(start <= t <= start + duration)
    tt = np.asarray(t, dtype=float)
    return (start <= tt) & (tt <= start + duration)


def _sign(x: float) -> float:
    return (x > 0.0) - (x < 0.0)


def wind_shear_force(
    t: ArrayLike,
    amplitude: float = 0.5,
    start: float = 31.0,
    duration: float = 14.0,
    period: float = DEFAULT_PERIOD_S,
) -> Array:
    """Eq. 41: square-wave wind shear, force in N (world frame).

    ``f = A (sign(cos(w t)), sign(sin(w t)), 0)`` with ``w = 2 pi / period`` (rad/s) on
    ``start <= t <= start + duration`` (s), zero outside. The defaults (0.5 N, 31-45 s,
    ``w`` = 1/2 rad/s) are the paper's. ``t`` is a time in s (result shape (3,)) or an array of
    times (result shape ``t.shape + (3,)``); a pure function, for plots, batched envs and domain
    randomization alike. (A scalar ``t`` takes a plain-float path: same formula, 5x faster.)
    """
    w = 2.0 * math.pi / period
    if np.ndim(t) == 0:
        if not active_window(t, start, duration):
            return np.zeros(3)
        return np.array([amplitude * _sign(math.cos(w * t)), amplitude * _sign(math.sin(w * t)), 0.0])
    tt = np.asarray(t, dtype=float)
    on = active_window(tt, start, duration)
    return _planar(amplitude * np.sign(np.cos(w * tt)), amplitude * np.sign(np.sin(w * tt)), on)


def wind_blow_force(
    t: ArrayLike,
    amplitude: float = 0.5,
    start: float = 22.0,
    duration: float = 10.0,
    period: float = DEFAULT_PERIOD_S,
) -> Array:
    """Eq. 42: rotating wind blow, force in N (world frame).

    ``f = A (cos(w t), sin(w t), 0)`` with ``w = 2 pi / period`` (rad/s) on
    ``start <= t <= start + duration`` (s), zero outside. The defaults (0.5 N, 22-32 s,
    ``w`` = 1/2 rad/s) are the paper's. ``t``: a time in s or an array of times, as in
    :func:`wind_shear_force`.
    """
    w = 2.0 * math.pi / period
    if np.ndim(t) == 0:
        if not active_window(t, start, duration):
            return np.zeros(3)
        return np.array([amplitude * math.cos(w * t), amplitude * math.sin(w * t), 0.0])
    tt = np.asarray(t, dtype=float)
    return _planar(amplitude * np.cos(w * tt), amplitude * np.sin(w * tt), active_window(tt, start, duration))


def payload_force(t: ArrayLike, start: float, duration: float = 12.0, force_z: float = -5.0) -> Array:
    """Section 5.2: a constant vertical force ``force_z`` (N, world z, default -5 N) on
    ``start <= t <= start + duration`` (s), zero outside; shape (3,), or ``t.shape + (3,)`` for
    an array of times."""
    on = np.asarray(active_window(t, start, duration), dtype=float)
    out = np.zeros(on.shape + (3,))
    out[..., 2] = force_z * on
    return out


def _planar(x: Array, y: Array, on: Array) -> Array:
    """Stack (x, y, 0) on a new last axis, zero where ``on`` is False."""
    return np.stack([x, y, np.zeros_like(x)], axis=-1) * on[..., None]


def check_window(start: Any, duration: Any) -> tuple[float, float]:
    """Validated ``(start, duration)`` of a time window in s: start finite, duration in [0, inf]."""
    return check_finite("start", start, "s"), check_nonnegative("duration", duration, "s", allow_inf=True)


MIN_PERIOD_S = 1e-9
"""Shortest period accepted by the periodic winds, s (keeps ``2 pi / period`` finite)."""


def check_period(period: Any) -> float:
    """Validated period in s: finite and >= :data:`MIN_PERIOD_S`."""
    p = as_real("period", period, "s")
    if not (math.isfinite(p) and p >= MIN_PERIOD_S):
        raise ValueError(f"period must be in [{MIN_PERIOD_S:g}, inf) s, got {period!r}")
    return p


class _WindowedForce(WrenchWrapper):
    """A force that depends on time only, on a window; subclasses set ``self._fn``."""

    _fn: Callable[[float], Array]
    uses_state = False
    requires = ("sim_time", "set_external_wrench")

    def wrench(self, t: float, state: State | None) -> tuple[Array, Array]:
        return self._fn(t), ZERO3


class _PeriodicWind(_WindowedForce, gym.utils.RecordConstructorArgs):
    """Shared constructor of the periodic wind presets: ``force_fn(t, amplitude, start, duration, period)``."""

    force_fn: Callable[..., Array]

    def __init__(
        self, env: gym.Env, amplitude: float, start: float, duration: float, period: float, source: str | None
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, amplitude=amplitude, start=start, duration=duration, period=period, source=source
        )
        WrenchWrapper.__init__(self, env, source)
        a = check_finite("amplitude", amplitude, "N", bound=MAX_FORCE_N)
        s, d = check_window(start, duration)
        p = check_period(period)
        self._fn = partial(self.force_fn, amplitude=a, start=s, duration=d, period=p)


class WindShear(_PeriodicWind):
    """Square-wave wind shear of eq. 41 as an external force in the world frame.

    Parameters
    ----------
    env:
        An env whose ``unwrapped`` implements :mod:`hexa_gym.protocol`.
    amplitude:
        Force amplitude ``A`` in N, within +-1e6 N. Default 0.5 N, the paper's, sized for its
        2.1 kg hexarotor (2.4 % of its weight): scale it to your airframe.
    start, duration:
        The force acts on ``start <= t <= start + duration`` (s); default 31 s and 14 s.
    period:
        Period of the square waves in s (default 4 pi s, i.e. sign(cos(t/2))).
    source:
        Name of this wrapper's external-wrench source (default ``"WindShear"``).

    Example
    -------
    >>> import gymnasium as gym, hexa_gym
    >>> from hexa_gym.wrappers import WindShear
    >>> env = WindShear(gym.make("TiltedHexarotor-v0"))            # the paper's case
    >>> env = WindShear(env, amplitude=1.0, start=5.0, duration=3.0)  # stacks: forces add
    """

    force_fn = staticmethod(wind_shear_force)

    def __init__(
        self,
        env: gym.Env,
        amplitude: float = 0.5,
        start: float = 31.0,
        duration: float = 14.0,
        period: float = DEFAULT_PERIOD_S,
        source: str | None = None,
    ) -> None:
        super().__init__(env, amplitude, start, duration, period, source)


class WindBlow(_PeriodicWind):
    """Rotating wind blow of eq. 42 as an external force in the world frame.

    Parameters are those of :class:`WindShear`; the defaults are the paper's 0.5 N (sized for its
    2.1 kg hexarotor) on 22-32 s
    (``start=22``, ``duration=10``) with period 4 pi s.

    Example
    -------
    >>> import gymnasium as gym, hexa_gym
    >>> from hexa_gym.wrappers import WindBlow
    >>> env = WindBlow(gym.make("TiltedHexarotor-v0"), amplitude=0.5)
    >>> obs, info = env.reset(seed=0)
    >>> # after each env.step: info["disturbance"]["force_world"] is the summed force in N
    """

    force_fn = staticmethod(wind_blow_force)

    def __init__(
        self,
        env: gym.Env,
        amplitude: float = 0.5,
        start: float = 22.0,
        duration: float = 10.0,
        period: float = DEFAULT_PERIOD_S,
        source: str | None = None,
    ) -> None:
        super().__init__(env, amplitude, start, duration, period, source)


class Payload(_WindowedForce, gym.utils.RecordConstructorArgs):
    """The paper's payload (section 5.2): a vertical force, by default -5 N for 12 s.

    This is a pure force in the world frame; :class:`~hexa_gym.wrappers.PayloadMass` instead
    changes the simulated mass (and optionally the centre of mass).

    Parameters
    ----------
    env:
        An env whose ``unwrapped`` implements :mod:`hexa_gym.protocol`.
    start:
        Time the load is picked up, s.
    duration:
        How long it is carried, s (>= 0; default 12 s).
    force_z:
        Vertical force in N, world z, within +-1e6 N (default -5 N, i.e. downwards: the paper's
        load for its 2.1 kg hexarotor, a quarter of its weight; scale it to your airframe).
    source:
        Name of this wrapper's external-wrench source (default ``"Payload"``).

    Example
    -------
    >>> import gymnasium as gym, hexa_gym
    >>> from hexa_gym.wrappers import Payload
    >>> env = Payload(gym.make("TiltedHexarotor-v0"), start=15.0)   # -5 N on 15-27 s
    """

    def __init__(
        self,
        env: gym.Env,
        start: float,
        duration: float = 12.0,
        force_z: float = -5.0,
        source: str | None = None,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, start=start, duration=duration, force_z=force_z, source=source)
        WrenchWrapper.__init__(self, env, source)
        s, d = check_window(start, duration)
        fz = check_finite("force_z", force_z, "N", bound=MAX_FORCE_N)
        self._fn = partial(payload_force, start=s, duration=d, force_z=fz)


def accepts_state(fn: WrenchFunction) -> bool:
    """True if ``fn`` can be called as ``fn(t, state)``."""
    try:
        inspect.signature(fn).bind(0.0, None)
    except TypeError:
        return False
    except ValueError:  # no signature (some builtins): call with time only
        return False
    return True


def as_wrench(value: Any) -> tuple[Array, Array]:
    """Turn a force (3,), a wrench (6,) or a ``(force, torque)`` pair into two (3,) arrays."""
    allowed = "fn must return a force of shape (3,), a wrench of shape (6,) or a (force, torque) pair of real numbers"
    try:
        if isinstance(value, tuple | list) and len(value) == 2:
            return as_float_array("fn's force", value[0]), as_float_array("fn's torque", value[1])
        v = as_float_array("fn's wrench", value)
    except TypeError:
        raise ValueError(f"{allowed}, got {value!r}") from None
    if v.shape == (3,):
        return v, ZERO3
    if v.shape == (6,):
        return v[:3], v[3:]
    raise ValueError(f"{allowed}, got shape {v.shape}")


def checked_wrench(value: Any, t: Any) -> tuple[Array, Array]:
    """:func:`as_wrench` of what ``fn`` returned at time ``t`` (s), with every axis finite and within
    :data:`~hexa_gym.validation.MAX_FORCE_N` N and :data:`~hexa_gym.validation.MAX_TORQUE_NM` N m."""
    force, torque = as_wrench(value)
    if force.shape == torque.shape == (3,) and not (
        np.all(np.abs(force) <= MAX_FORCE_N) and np.all(np.abs(torque) <= MAX_TORQUE_NM)
    ):
        raise ValueError(
            f"fn returned a non-finite or out-of-bounds wrench at t = {t} s: force {force.tolist()} N, "
            f"torque {torque.tolist()} N m (each axis must be finite and within {MAX_FORCE_N:g} N, "
            f"{MAX_TORQUE_NM:g} N m)"
        )
    return force, torque


def table_wrench(times: Array, forces: Array, torques: Array, t: ArrayLike) -> tuple[Any, Any]:
    """The wrench of a piecewise-constant table (:func:`check_table`) at time ``t`` (s) or at an array of times.

    Each row holds from its start until the next row's, the last for ever; before the first the wrench is zero.
    Returns ``(force, torque)``, (3,) each, or ``t.shape + (3,)`` each for an array of times.
    """
    i = np.searchsorted(times, t, side="right") - 1
    if np.ndim(t) == 0:
        return (ZERO3, ZERO3) if i < 0 else (forces[i], torques[i])
    on = (i >= 0)[..., None]
    j = np.maximum(i, 0)
    return np.where(on, forces[j], 0.0), np.where(on, torques[j], 0.0)


def check_table(table: Any) -> tuple[Array, Array, Array]:
    """Validated rows ``(t_start_s, force_xyz[, torque_xyz])`` of :class:`WrenchSchedule`'s ``table`` as
    ``(times (k,) s, forces (k, 3) N, torques (k, 3) N m)``; start times strictly increasing."""
    if isinstance(table, str | bytes) or not isinstance(table, Iterable):
        raise TypeError(f"table must be a sequence of rows (t_start_s, force_xyz[, torque_xyz]), got {table!r}")
    rows = list(table)
    if not rows:
        raise ValueError("table must hold at least one row (t_start_s, force_xyz[, torque_xyz])")
    times, forces, torques = [], [], []
    for i, row in enumerate(rows):
        if isinstance(row, str | bytes) or not isinstance(row, Sequence) or len(row) not in (2, 3):
            raise ValueError(f"table row {i} must be (t_start_s, force_xyz[, torque_xyz]), got {row!r}")
        times.append(check_finite(f"table[{i}] start time", row[0], "s"))
        forces.append(check_vector3(f"table[{i}] force", row[1], "N", bound=MAX_FORCE_N))
        torques.append(
            check_vector3(f"table[{i}] torque", row[2], "N m", bound=MAX_TORQUE_NM) if len(row) == 3 else ZERO3
        )
    t = np.array(times)
    if np.any(np.diff(t) <= 0.0):
        raise ValueError(f"table start times must be strictly increasing, got {t.tolist()} s")
    return t, np.array(forces), np.array(torques)


class WrenchSchedule(WrenchWrapper, gym.utils.RecordConstructorArgs):
    """Any external wrench as a function of time (and optionally of the true state), or a
    piecewise-constant table.

    Give exactly one of ``fn`` and ``table``.

    Parameters
    ----------
    env:
        An env whose ``unwrapped`` implements :mod:`hexa_gym.protocol`.
    fn:
        ``fn(t)`` or ``fn(t, state)`` with ``t`` in s and ``state`` a
        :class:`hexa_gym.protocol.State`; it returns a force (3,) in N (world frame), a wrench
        (6,) = (force N world, torque N m body), or a ``(force, torque)`` pair. A function that
        accepts two positional arguments is given the state.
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
        if (fn is None) == (table is None):
            raise ValueError("give exactly one of fn (a function of time) and table (piecewise constant)")
        self._fn = fn
        if fn is not None:
            if not callable(fn):
                raise TypeError(f"fn must be callable as fn(t) or fn(t, state), got {type(fn).__name__}")
            self._with_state = accepts_state(fn)
        else:
            self._with_state = False
            self._times, self._forces, self._torques = check_table(table)  # type: ignore[arg-type]
        self.uses_state = self._with_state
        needs = ("sim_time", "set_external_wrench") + (("true_state",) if self._with_state else ())
        WrenchWrapper.__init__(self, env, source, requires=needs)

    def wrench(self, t: float, state: State | None) -> tuple[Array, Array]:
        if self._fn is not None:
            return checked_wrench(self._fn(t, state) if self._with_state else self._fn(t), t)
        return table_wrench(self._times, self._forces, self._torques, t)
