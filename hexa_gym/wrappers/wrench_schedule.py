"""The general wrench schedule: a force or wrench given as ``fn(t)``, ``fn(t, state)`` or a table of times.

The pure pieces (:func:`accepts_state`, :func:`as_wrench`, :func:`checked_wrench`, :func:`table_wrench`,
:func:`check_table`) are shared with the batched :class:`~hexa_gym.wrappers.vector.VectorWrenchSchedule`.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike

from hexa_gym.protocol import State
from hexa_gym.validation import (
    MAX_FORCE_N,
    MAX_TORQUE_NM,
    as_float_array,
    check_finite,
    check_vector3,
)
from hexa_gym.wrappers.base import ZERO3, Array, WrenchWrapper

WrenchFunction = Callable[..., Any]
"""``f(t)`` or ``f(t, state)`` returning a force (3,), a wrench (6,) or ``(force, torque)``."""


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
