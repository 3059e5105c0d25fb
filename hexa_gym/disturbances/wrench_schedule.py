"""The general wrench schedule: a force or wrench given as ``fn(t)``, ``fn(t, state)`` or a table of times.

:class:`WrenchScheduleModel` holds the arguments and checks of ``WrenchSchedule`` and its vector twin; the
pure pieces (:func:`accepts_state`, :func:`as_wrench`, :func:`checked_wrench`, :func:`table_wrench`,
:func:`check_table`, :func:`per_vehicle_time`) are what its ``step`` is made of. A user's function is the one
input that arrives at every step, so what it returns is checked at every step (finite, within the bounds).
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from hexa_gym.disturbances.base import ZERO3, Array, Step, is_scalar, set_fields
from hexa_gym.validation import MAX_FORCE_N, MAX_TORQUE_NM, as_float_array, check_finite, check_flag, check_vector3

if TYPE_CHECKING:
    from hexa_gym.protocol import State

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
    if is_scalar(t):
        return (ZERO3, ZERO3) if i < 0 else (forces[i], torques[i])
    on = (i >= 0)[..., None]
    j = np.maximum(i, 0)
    return np.where(on, forces[j], 0.0), np.where(on, torques[j], 0.0)


def check_table(table: Any) -> tuple[Array, Array, Array]:
    """Validated rows ``(t_start_s, force_xyz[, torque_xyz])`` of :class:`WrenchScheduleModel`'s ``table`` as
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


def per_vehicle_time(fn: Callable[[float], Any], times: Array) -> tuple[Array, Array]:
    """``fn(t)`` (a force (3,), a wrench (6,) or ``(force, torque)``) at every vehicle's time, as (N, 3) arrays.

    ``fn`` is called once per distinct time (all vehicles share it unless autoreset desynchronised them); its
    results are checked by :func:`checked_wrench`.
    """
    uniq, inverse = np.unique(times, return_inverse=True)
    forces = np.empty((len(uniq), 3))
    torques = np.empty((len(uniq), 3))
    for j, t in enumerate(uniq.tolist()):
        forces[j], torques[j] = checked_wrench(fn(t), t)
    return forces[inverse], torques[inverse]


def batch_wrench(value: Any, n: int) -> tuple[Array, Array]:
    """What a vectorized ``fn(times, batched state)`` returned, as (n, 3) force and torque, checked as one."""
    if isinstance(value, tuple | list) and len(value) == 2:
        force, torque = (as_float_array("fn's force", v) for v in value)
    else:
        w = as_float_array("fn's wrench", value)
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


@dataclass(frozen=True)
class WrenchScheduleModel:
    """Any external wrench of time (and optionally of the true state), or a piecewise-constant table.

    Give exactly one of ``fn`` and ``table``. ``fn(t)`` or ``fn(t, state)`` (a function that accepts two
    positional arguments is given the :class:`~hexa_gym.protocol.State`) returns a force (3,) in N (world), a
    wrench (6,) = (force N world, torque N m body) or a ``(force, torque)`` pair. ``table``: rows
    ``(t_start, force_xyz[, torque_xyz])`` with strictly increasing ``t_start`` (s); each row holds until the
    next, the last for ever, zero before the first. ``vectorized`` (batched use only): ``fn(times (n,),
    batched state)`` is called once for all vehicles and returns (n, 3) forces, (n, 6) wrenches or a pair.
    """

    fn: WrenchFunction | None = None
    table: Sequence[Sequence[Any]] | None = None
    vectorized: bool = False
    name: ClassVar[str] = "WrenchSchedule"
    rows: tuple[Array, Array, Array] | None = field(init=False, repr=False, compare=False)
    uses_state: bool = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if (self.fn is None) == (self.table is None):
            raise ValueError("give exactly one of fn (a function of time) and table (piecewise constant)")
        if self.fn is not None and not callable(self.fn):
            raise TypeError(f"fn must be callable as fn(t) or fn(t, state), got {type(self.fn).__name__}")
        vectorized = check_flag("vectorized", self.vectorized)
        with_state = self.fn is not None and accepts_state(self.fn)
        if vectorized and not with_state:
            raise ValueError("vectorized=True needs fn(t, state) (a function of time alone is called per time)")
        rows = None if self.table is None else check_table(self.table)
        set_fields(self, vectorized=vectorized, rows=rows, uses_state=with_state)

    def init(self, rng: Any = None, n: int | None = None) -> None:
        """No state and no draws."""
        return None

    def reset(self, state: None, ids: Any) -> None:
        """Nothing to re-initialise."""
        return None

    def step(self, state: None, t: ArrayLike, true_state: State | None = None) -> Step:
        """The wrench at ``t`` (one time, or (n,) times with a batched ``true_state``)."""
        if self.rows is not None:
            force, torque = table_wrench(*self.rows, t)
        elif is_scalar(t):
            value = self.fn(t, true_state) if self.uses_state else self.fn(t)  # type: ignore[misc]
            force, torque = checked_wrench(value, t)
        elif not self.uses_state:
            force, torque = per_vehicle_time(self.fn, np.asarray(t))  # type: ignore[arg-type]
        elif self.vectorized:
            force, torque = batch_wrench(self.fn(t, true_state), len(t))  # type: ignore[misc, arg-type]
        else:
            rows = [
                checked_wrench(self.fn(float(ti), _vehicle(true_state, i)), ti)  # type: ignore[misc, arg-type]
                for i, ti in enumerate(np.asarray(t).tolist())
            ]
            force, torque = np.array([r[0] for r in rows]), np.array([r[1] for r in rows])
        return None, force, torque, {}


def _vehicle(state: State, i: int) -> State:
    """Vehicle ``i``'s :class:`State` of a batched one."""
    return type(state)(**{f.name: getattr(state, f.name)[i] for f in fields(state)})
