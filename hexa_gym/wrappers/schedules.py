"""Deterministic force schedules: the paper's wind shear (eq. 41), wind blow (eq. 42) and payload
(section 5.2). The general schedule of any wrench is :class:`~hexa_gym.wrappers.wrench_schedule.WrenchSchedule`.

The equations are pure functions (``wind_shear_force``, ``wind_blow_force``, ``payload_force``)
so that tests and plots can evaluate them without an env; the wrappers evaluate them at the
``sim_time`` at the start of each control step and hold the result for the step.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import partial
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike

from hexa_gym.protocol import State
from hexa_gym.validation import (
    MAX_FORCE_N,
    as_real,
    check_finite,
    check_nonnegative,
)
from hexa_gym.wrappers.base import ZERO3, Array, WrenchWrapper

DEFAULT_PERIOD_S = 4.0 * math.pi
"""Period of eqs. 41/42 in s: cos(t/2) repeats every 4 pi s."""


def active_window(t: ArrayLike, start: ArrayLike, duration: ArrayLike) -> Any:
    """True on the closed window ``start <= t <= start + duration`` (times in s); a bool for scalars, else a
    bool array of the broadcast shape (e.g. one window per vehicle: ``t``, ``start`` and ``duration`` of shape (N,))."""
    if np.ndim(t) == 0 and np.ndim(start) == 0 and np.ndim(duration) == 0:
        return bool(start <= t <= start + duration)
    tt = np.asarray(t, dtype=float)
    return (start <= tt) & (tt <= np.add(start, duration))


def _sign(x: float) -> float:
    return (x > 0.0) - (x < 0.0)


def _scalars(*values: Any) -> bool:
    return all(np.ndim(v) == 0 for v in values)


def _axes(amplitude: ArrayLike, t: ArrayLike) -> tuple[Any, Any]:
    """``(A_x, A_y)`` of an amplitude in N: per axis when it has one trailing axis of 2 beyond the dimensions of
    ``t`` ((2,) for one time, (N, 2) for N vehicles' times), else one value for both axes (a number, or one per
    element of ``t``)."""
    a = np.asarray(amplitude, dtype=float)
    if a.ndim == np.ndim(t) + 1 and a.shape[-1] == 2:
        return a[..., 0], a[..., 1]
    return a, a


def wind_shear_force(
    t: ArrayLike,
    amplitude: ArrayLike = 0.5,
    start: ArrayLike = 31.0,
    duration: ArrayLike = 14.0,
    period: float = DEFAULT_PERIOD_S,
    phase: ArrayLike = 0.0,
) -> Array:
    """Eq. 41: square-wave wind shear, force in N (world frame).

    ``f = (A_x sign(cos(w t + phase)), A_y sign(sin(w t + phase)), 0)`` with ``w = 2 pi / period`` (rad/s) on
    ``start <= t <= start + duration`` (s), zero outside. The defaults (0.5 N on both axes, 31-45 s,
    ``w`` = 1/2 rad/s, no phase) are the paper's. ``t`` is a time in s (result shape (3,)) or an array of
    times (result shape ``t.shape + (3,)``); ``amplitude`` is one number, or per axis (x, y) with one trailing
    axis of 2 beyond the dimensions of ``t`` ((2,) for one time, (N, 2) for N vehicles), and it, ``phase``
    (rad), ``start`` and ``duration`` may carry the same leading shape as ``t`` (one episode per vehicle). A
    pure function, for plots, batched envs and domain randomization alike. (Scalars take a plain-float path:
    same formula, 5x faster.)
    """
    w = 2.0 * math.pi / period
    if _scalars(t, amplitude, start, duration, phase):
        if not active_window(t, start, duration):
            return np.zeros(3)
        arg = w * t + phase
        return np.array([amplitude * _sign(math.cos(arg)), amplitude * _sign(math.sin(arg)), 0.0])
    arg = w * np.asarray(t, dtype=float) + phase
    ax, ay = _axes(amplitude, t)
    return _planar(ax * np.sign(np.cos(arg)), ay * np.sign(np.sin(arg)), active_window(t, start, duration))


def wind_blow_force(
    t: ArrayLike,
    amplitude: ArrayLike = 0.5,
    start: ArrayLike = 22.0,
    duration: ArrayLike = 10.0,
    period: float = DEFAULT_PERIOD_S,
    phase: ArrayLike = 0.0,
) -> Array:
    """Eq. 42: rotating wind blow, force in N (world frame).

    ``f = (A_x cos(w t + phase), A_y sin(w t + phase), 0)`` with ``w = 2 pi / period`` (rad/s) on
    ``start <= t <= start + duration`` (s), zero outside. The defaults (0.5 N, 22-32 s, ``w`` = 1/2 rad/s,
    no phase) are the paper's. Arguments as in :func:`wind_shear_force`.
    """
    w = 2.0 * math.pi / period
    if _scalars(t, amplitude, start, duration, phase):
        if not active_window(t, start, duration):
            return np.zeros(3)
        arg = w * t + phase
        return np.array([amplitude * math.cos(arg), amplitude * math.sin(arg), 0.0])
    arg = w * np.asarray(t, dtype=float) + phase
    ax, ay = _axes(amplitude, t)
    return _planar(ax * np.cos(arg), ay * np.sin(arg), active_window(t, start, duration))


def payload_force(t: ArrayLike, start: ArrayLike, duration: ArrayLike = 12.0, force_z: ArrayLike = -5.0) -> Array:
    """Section 5.2: a constant vertical force ``force_z`` (N, world z, default -5 N) on
    ``start <= t <= start + duration`` (s), zero outside; shape (3,), or ``shape + (3,)`` for arrays
    (``force_z``, ``start`` and ``duration`` may carry a leading vehicle axis like ``t``)."""
    on, fz = np.broadcast_arrays(np.asarray(active_window(t, start, duration), dtype=float), np.asarray(force_z, float))
    out = np.zeros(on.shape + (3,))
    out[..., 2] = fz * on
    return out


def _planar(x: Array, y: Array, on: Array) -> Array:
    """Stack (x, y, 0) on a new last axis, zero where ``on`` is False (all three broadcast together)."""
    x, y, on = np.broadcast_arrays(x, y, np.asarray(on))
    return np.where(on[..., None], np.stack([x, y, np.zeros_like(x)], axis=-1), 0.0)  # off: 0, even for t = NaN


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
