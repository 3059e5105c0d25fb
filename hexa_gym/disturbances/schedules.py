"""Deterministic force schedules: the paper's wind shear (eq. 41), wind blow (eq. 42) and payload (section 5.2).

The equations are pure functions of time (:func:`wind_shear_force`, :func:`wind_blow_force`, :func:`payload_force`),
for one time or an array of times (one per vehicle). Each schedule is also a frozen parameter dataclass
(:class:`WindShearModel`, :class:`WindBlowModel`, :class:`PayloadModel`): the one place where its arguments,
defaults and checks live, with the ``init`` / ``step`` pair of :mod:`hexa_gym.disturbances.base` that both the
single-env wrapper and its vector twin call.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from hexa_gym.disturbances.base import Array, Step, set_fields, zero_wrench
from hexa_gym.validation import MAX_FORCE_N, as_real, check_finite, check_nonnegative

DEFAULT_PERIOD_S = 4.0 * math.pi
"""Period of eqs. 41/42 in s: cos(t/2) repeats every 4 pi s."""
MIN_PERIOD_S = 1e-9
"""Shortest period accepted by the periodic winds, s (keeps ``2 pi / period`` finite)."""


def active_window(t: ArrayLike, start: ArrayLike, duration: ArrayLike) -> Any:
    """True on the closed window ``start <= t <= start + duration`` (times in s); a bool for scalars, else a
    bool array of the broadcast shape (e.g. one window per vehicle: ``t``, ``start`` and ``duration`` of shape (N,))."""
    if _scalars(t, start, duration):
        return bool(start <= t <= start + duration)
    return _in_window(np.asarray(t, dtype=float), start, duration)


def _in_window(t: Array, start: ArrayLike, duration: ArrayLike) -> Array:
    """:func:`active_window` for an array of times (no scalar check: the vector shell's per-step test)."""
    return (start <= t) & (t <= np.add(start, duration))


def _sign(x: float) -> float:
    return (x > 0.0) - (x < 0.0)


def _scalars(*values: Any) -> bool:
    return all(type(v) is float or np.ndim(v) == 0 for v in values)


def _axes(amplitude: ArrayLike, t: ArrayLike) -> tuple[Any, Any]:
    """``(A_x, A_y)`` of an amplitude in N: per axis when it has one trailing axis of 2 beyond the dimensions of
    ``t`` ((2,) for one time, (N, 2) for N vehicles' times), else one value for both axes (a number, or one per
    element of ``t``)."""
    a = np.asarray(amplitude, dtype=float)
    if a.ndim == np.ndim(t) + 1 and a.shape[-1] == 2:
        return a[..., 0], a[..., 1]
    return a, a


def _planar(x: Array, y: Array, on: Array) -> Array:
    """Stack (x, y, 0) on a new last axis, zero where ``on`` is False (all three broadcast together)."""
    on = np.asarray(on)
    shape = np.broadcast_shapes(np.shape(x), np.shape(y), on.shape)
    out = np.zeros(shape + (3,))
    out[..., 0] = x
    out[..., 1] = y
    out[~np.broadcast_to(on, shape)] = 0.0  # off: 0, even for t = NaN
    return out


def _periodic_at(
    t: float, amplitude: float, start: float, duration: float, w: float, phase: float, square: bool
) -> Array:
    """Eq. 41 (``square``: the signs of cos and sin) or eq. 42 for one time and plain-float arguments (the scalar
    path of :func:`wind_shear_force` and :func:`wind_blow_force`)."""
    if not start <= t <= start + duration:
        return np.zeros(3)
    arg = w * t + phase
    cx, cy = math.cos(arg), math.sin(arg)
    if square:
        cx, cy = _sign(cx), _sign(cy)
    return np.array([amplitude * cx, amplitude * cy, 0.0])


def _periodic_batch(
    t: ArrayLike, amplitude: ArrayLike, start: ArrayLike, duration: ArrayLike, w: float, phase: ArrayLike, square: bool
) -> Array:
    """Eq. 41 (``square``) or eq. 42 for arrays of times (the array path of :func:`wind_shear_force` and
    :func:`wind_blow_force`). While no time is in its window (most steps of a case) the result is zeros, given
    without the trigonometry."""
    on = active_window(t, start, duration)
    ax, ay = _axes(amplitude, t)
    if not np.asarray(on).any():  # the array's own method: a third of np.any's cost on a few vehicles
        plain = type(amplitude) is float and type(phase) is float  # a model's checked fields: the shape is the times'
        shape = np.shape(on)
        return np.zeros((shape if plain else np.broadcast_shapes(shape, np.shape(ax), np.shape(phase))) + (3,))
    arg = w * np.asarray(t, dtype=float) + phase
    cx, cy = np.cos(arg), np.sin(arg)
    if square:
        cx, cy = np.sign(cx), np.sign(cy)
    return _planar(ax * cx, ay * cy, on)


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
    (rad), ``start`` and ``duration`` may carry the same leading shape as ``t`` (one episode per vehicle).
    Scalars take a plain-float path (the same formula).
    """
    w = 2.0 * math.pi / period
    if _scalars(t, amplitude, start, duration, phase):
        return _periodic_at(t, amplitude, start, duration, w, phase, square=True)  # type: ignore[arg-type]
    return _periodic_batch(t, amplitude, start, duration, w, phase, square=True)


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
        return _periodic_at(t, amplitude, start, duration, w, phase, square=False)  # type: ignore[arg-type]
    return _periodic_batch(t, amplitude, start, duration, w, phase, square=False)


def payload_force(t: ArrayLike, start: ArrayLike, duration: ArrayLike = 12.0, force_z: ArrayLike = -5.0) -> Array:
    """Section 5.2: a constant vertical force ``force_z`` (N, world z, default -5 N) on
    ``start <= t <= start + duration`` (s), zero outside; shape (3,), or ``shape + (3,)`` for arrays
    (``force_z``, ``start`` and ``duration`` may carry a leading vehicle axis like ``t``)."""
    z = np.asarray(force_z, dtype=float) * np.asarray(active_window(t, start, duration), dtype=float)
    out = np.zeros(z.shape + (3,))
    out[..., 2] = z
    return out


def check_window(start: Any, duration: Any) -> tuple[float, float]:
    """Validated ``(start, duration)`` of a time window in s: start finite, duration in [0, inf]."""
    return check_finite("start", start, "s"), check_nonnegative("duration", duration, "s", allow_inf=True)


def check_period(period: Any) -> float:
    """Validated period in s: finite and >= :data:`MIN_PERIOD_S`."""
    p = as_real("period", period, "s")
    if not (math.isfinite(p) and p >= MIN_PERIOD_S):
        raise ValueError(f"period must be in [{MIN_PERIOD_S:g}, inf) s, got {period!r}")
    return p


class _TimeSchedule:
    """``init`` / ``step`` of a force of time alone (no state, no draws): the force at the step's start time."""

    uses_state: ClassVar[bool] = False
    start: float
    duration: float

    def force(self, t: ArrayLike) -> Array:
        raise NotImplementedError

    def init(self, rng: Any = None, n: int | None = None) -> None:
        """No state and no draws."""
        return None

    def reset(self, state: None, ids: Any) -> None:
        """Nothing to re-initialise."""
        return None

    def step(self, state: None, t: ArrayLike, true_state: Any = None) -> Step:
        """``(None, force, zero torque, {})`` at time ``t`` (s; shapes follow ``t``)."""
        return None, self.force(t), zero_wrench(t), {}

    def quiet(self, t: Array) -> bool:
        """Whether :meth:`step` gives a zero wrench at every time of ``t`` (s, an array, one per vehicle): none is
        in the window ``start <= t <= start + duration`` (a NaN time is in none). The vector shell then keeps the
        zero wrench it set at the last quiet step instead of setting it again."""
        return not _in_window(t, self.start, self.duration).any()


class _PeriodicWind(_TimeSchedule):
    """The checks of eqs. 41/42's arguments: amplitude in N within +-1e6, the window in s, the period in s."""

    amplitude: float
    start: float
    duration: float
    period: float
    omega: float
    """``w = 2 pi / period``, rad/s."""

    def __post_init__(self) -> None:
        start, duration = check_window(self.start, self.duration)
        period = check_period(self.period)
        set_fields(
            self,
            amplitude=check_finite("amplitude", self.amplitude, "N", bound=MAX_FORCE_N),
            start=start,
            duration=duration,
            period=period,
            omega=2.0 * math.pi / period,
        )


@dataclass(frozen=True)
class WindShearModel(_PeriodicWind):
    """Eq. 41 (:func:`wind_shear_force`): amplitude in N within +-1e6 (default the paper's 0.5 N, sized for its
    2.1 kg hexarotor), the window ``start``/``duration`` in s (31 s, 14 s), ``period`` in s (4 pi)."""

    amplitude: float = 0.5
    start: float = 31.0
    duration: float = 14.0
    period: float = DEFAULT_PERIOD_S
    name: ClassVar[str] = "WindShear"

    def force(self, t: ArrayLike) -> Array:
        """Eq. 41 at ``t`` s, N (world)."""
        if type(t) is float:  # one vehicle's step: the checked fields are plain floats
            return _periodic_at(t, self.amplitude, self.start, self.duration, self.omega, 0.0, True)
        return wind_shear_force(t, self.amplitude, self.start, self.duration, self.period)


@dataclass(frozen=True)
class WindBlowModel(_PeriodicWind):
    """Eq. 42 (:func:`wind_blow_force`): as :class:`WindShearModel`, defaults 0.5 N on 22-32 s, period 4 pi s."""

    amplitude: float = 0.5
    start: float = 22.0
    duration: float = 10.0
    period: float = DEFAULT_PERIOD_S
    name: ClassVar[str] = "WindBlow"

    def force(self, t: ArrayLike) -> Array:
        """Eq. 42 at ``t`` s, N (world)."""
        if type(t) is float:  # one vehicle's step: the checked fields are plain floats
            return _periodic_at(t, self.amplitude, self.start, self.duration, self.omega, 0.0, False)
        return wind_blow_force(t, self.amplitude, self.start, self.duration, self.period)


@dataclass(frozen=True)
class PayloadModel(_TimeSchedule):
    """The section 5.2 payload force (:func:`payload_force`): ``start`` s (required), ``duration`` s (12 s),
    ``force_z`` N within +-1e6 (-5 N: the paper's load for its 2.1 kg hexarotor)."""

    start: float
    duration: float = 12.0
    force_z: float = -5.0
    name: ClassVar[str] = "Payload"

    def __post_init__(self) -> None:
        start, duration = check_window(self.start, self.duration)
        fz = check_finite("force_z", self.force_z, "N", bound=MAX_FORCE_N)
        set_fields(self, start=start, duration=duration, force_z=fz)

    def force(self, t: ArrayLike) -> Array:
        """The payload force at ``t`` s, N (world)."""
        return payload_force(t, self.start, self.duration, self.force_z)
