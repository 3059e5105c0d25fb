"""Argument checks shared by the env, the params, the policies and the wrappers: the one home of every check.

Each check names the argument, says what was wrong and what is allowed, and raises ``TypeError`` for
the wrong kind of value (a string, a complex number, a bool where a number is meant) and ``ValueError``
for the right kind with a bad value (NaN, out of range). Numpy scalars (``np.float32(2.0)``,
``np.int64(3)``) are numbers like any other.

Two families share the same type test (:func:`is_real_number`, and the dtype kinds of a real array):
:func:`real`, :func:`positive`, :func:`integer` and :func:`real_array` for the env and the params, and the
``check_*`` functions, which also name a unit and a bound, for the wrapper constructors. Besides
finiteness, forces, torques and noise levels are bounded by :data:`MAX_FORCE_N`, :data:`MAX_TORQUE_NM`
and :data:`MAX_NOISE`: far beyond any airframe, but small enough that nothing overflows to inf or NaN in
the engine or in an observation.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

_REAL_KINDS = "fiu"  # numpy dtype kinds that hold real numbers (bool 'b' and complex 'c' are not)


def is_real_number(value: Any) -> bool:
    """True for a real number: Python or numpy int/float, not a bool, not complex."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def real(name: str, value: Any, what: str = "a finite number") -> float:
    """``value`` as a finite float; ``TypeError`` unless a real number, ``ValueError`` if NaN or inf."""
    if not is_real_number(value):
        raise TypeError(f"{name} must be {what}, got {type(value).__name__} {value!r}")
    try:
        v = float(value)
    except OverflowError:  # an int beyond 1.8e308
        v = math.inf
    if not math.isfinite(v):
        raise ValueError(f"{name} must be {what}, got {value!r}")
    return v


def positive(name: str, value: Any, unit: str = "") -> float:
    """A finite float > 0 (``unit`` is named in the message)."""
    what = f"a finite number > 0{' ' + unit if unit else ''}"
    v = real(name, value, what)
    if v <= 0.0:
        raise ValueError(f"{name} must be {what}, got {value!r}")
    return v


def integer(name: str, value: Any, low: int, high: int, unit: str = "") -> int:
    """An int in ``[low, high]``; ``TypeError`` for a bool, a float or anything but an integer."""
    what = f"an integer in [{low}, {high}]{' ' + unit if unit else ''}"
    if not isinstance(value, numbers.Integral) or isinstance(value, bool | np.bool_):
        raise TypeError(f"{name} must be {what}, got {type(value).__name__} {value!r}")
    v = int(value)
    if not low <= v <= high:
        raise ValueError(f"{name} must be {what}, got {value!r}")
    return v


def real_array(name: str, value: Any, shape: tuple[int, ...] | None = None, allow_inf: bool = False) -> NDArray:
    """``value`` as a float64 array of ``shape``, every entry finite (or +-inf if ``allow_inf``).

    ``TypeError`` for entries that are not real numbers (strings, complex, bools, None),
    ``ValueError`` for the wrong shape or a NaN (or inf) entry.
    """
    try:
        raw = np.asarray(value)
    except (ValueError, TypeError) as exc:  # ragged nesting
        raise ValueError(f"{name} must be an array of shape {shape}, got {value!r} ({exc})") from None
    if raw.dtype.kind not in _REAL_KINDS:
        raise TypeError(f"{name} must hold real numbers, got dtype {raw.dtype} from {value!r}")
    arr = raw.astype(np.float64)
    if shape is not None and arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got shape {arr.shape} from {value!r}")
    bad = np.isnan(arr) if allow_inf else ~np.isfinite(arr)
    if bad.any():
        raise ValueError(
            f"{name} must be {'non-NaN' if allow_inf else 'finite'}; entries {np.flatnonzero(bad).tolist()} are not: "
            f"{arr.tolist()}"
        )
    return arr


# --- checks with a unit and a bound (the wrapper constructors use these) ---------------------------------------

MAX_FORCE_N = 1e6
"""Largest external force a wrapper accepts per axis, N (a sanity bound, not a physical one)."""
MAX_TORQUE_NM = 1e6
"""Largest external torque a wrapper accepts per axis, N m (a sanity bound)."""
MAX_NOISE = 1e6
"""Largest noise std, uniform half-width or bias per channel (m, rad, m/s, rad/s; a sanity bound)."""


def _in_unit(unit: str) -> str:
    return f" in {unit}" if unit else ""


def as_real(name: str, value: Any, unit: str = "") -> float:
    """``value`` as a float if it is a real number (not a bool), else ``TypeError``; overflow -> ``ValueError``."""
    if not is_real_number(value):
        raise TypeError(f"{name} must be a real number{_in_unit(unit)}, got {value!r}")
    try:
        return float(value)
    except OverflowError:
        raise ValueError(f"{name} is too large to be a float, got {value!r}") from None


def check_finite(name: str, value: Any, unit: str = "", bound: float = math.inf) -> float:
    """``value`` as a float if it is finite and ``|value| <= bound``, else ``ValueError`` (``TypeError`` if not real)."""
    v = as_real(name, value, unit)
    if not (math.isfinite(v) and abs(v) <= bound):
        allowed = "a finite number" if bound == math.inf else f"in [-{bound:g}, {bound:g}]"
        raise ValueError(f"{name} must be {allowed}{f' {unit}' if unit else ''}, got {value!r}")
    return v


def check_range(
    name: str, value: Any, low: float, high: float, unit: str = "", low_open: bool = False, high_open: bool = False
) -> float:
    """``value`` as a float if it lies in the interval, else ``ValueError`` naming it."""
    v = as_real(name, value, unit)
    ok = (v > low if low_open else v >= low) and (v < high if high_open else v <= high)
    if not ok or math.isnan(v):
        interval = f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
        raise ValueError(f"{name} must be in {interval}{f' {unit}' if unit else ''}, got {value!r}")
    return v


def check_nonnegative(name: str, value: Any, unit: str = "s", allow_inf: bool = False) -> float:
    """``value`` as a float if it is >= 0 (and finite unless ``allow_inf``), else ``ValueError``."""
    return check_range(name, value, 0.0, math.inf, unit, high_open=not allow_inf)


def as_float_array(name: str, value: Any, unit: str = "") -> Array:
    """``value`` as a float array, else ``TypeError`` naming it (no silent drop of imaginary parts)."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as err:
        raise TypeError(f"{name} must be numbers{_in_unit(unit)}, got {value!r} ({err})") from None
    if raw.dtype.kind not in _REAL_KINDS:
        raise TypeError(f"{name} must be real numbers{_in_unit(unit)}, got {value!r}")
    return raw.astype(float)


def check_vector(name: str, value: Any, unit: str, size: int = 3, bound: float = math.inf) -> Array:
    """``value`` as a finite float array of shape (size,) with entries in ``[-bound, bound]``, else an error naming it.

    The result is a new array (the caller may keep it). A float64 array of the right shape, the common case
    of a wrench set at every step, is checked on its entries as plain floats (no array temporaries).
    """
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (size,):
        entries = value.tolist()
        if all(-bound <= x <= bound and x - x == 0.0 for x in entries):  # NaN fails both, inf the second
            return np.array(entries)
    v = as_float_array(name, value, unit)
    if v.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},) in {unit}, got shape {v.shape}")
    if not np.all(np.isfinite(v)) or np.any(np.abs(v) > bound):
        allowed = "finite" if bound == math.inf else f"finite and within [-{bound:g}, {bound:g}]"
        raise ValueError(f"{name} must be {allowed} (in {unit}), got {v.tolist()}")
    return v


_FLOAT64 = np.dtype(np.float64)


def vector_floats(name: str, value: Any, unit: str, size: int = 3, bound: float = math.inf) -> list[float]:
    """:func:`check_vector` as a list of plain floats (for hot paths that go on in plain floats)."""
    if type(value) is np.ndarray and value.dtype is _FLOAT64 and value.shape == (size,):
        entries = value.tolist()
        if size == 3:  # a wrench at every step: no generator
            x, y, z = entries
            if -bound <= x <= bound and -bound <= y <= bound and -bound <= z <= bound and x - x + y - y + z - z == 0.0:
                return entries
        elif all(-bound <= x <= bound and x - x == 0.0 for x in entries):  # NaN fails both, inf the second
            return entries
    return check_vector(name, value, unit, size, bound).tolist()


def check_vector3(name: str, value: Any, unit: str, bound: float = math.inf) -> Array:
    """:func:`check_vector` with size 3."""
    return check_vector(name, value, unit, 3, bound)


def check_flag(name: str, value: Any) -> bool:
    """``value`` if it is a bool (or numpy bool), else ``TypeError`` naming it."""
    if not isinstance(value, bool | np.bool_):
        raise TypeError(f"{name} must be True or False, got {value!r}")
    return bool(value)


# --- a task's reference (the env samples it at every control step) ------------------------------------------

_REFERENCE_FIELDS = tuple(f"{part}[{i}]" for part in ("pose", "velocity", "acceleration") for i in range(6))


def reference_vector(ref: object, t: float) -> Array:
    """``ref``'s pose, velocity and acceleration as one finite float64 vector of shape (18,).

    ``t`` (s) is only named in the message. ``TypeError`` unless ``ref`` is a
    :class:`~hexa_gym.task.trajectories.Reference` (or has its three attributes) of real numbers; ``ValueError``
    for the wrong shapes or a NaN/inf entry, so a bad task is caught where it is sampled and never becomes a
    NaN observation.
    """
    try:
        parts = (np.asarray(ref.pose), np.asarray(ref.velocity), np.asarray(ref.acceleration))  # type: ignore[attr-defined]
    except AttributeError:
        raise TypeError(
            f"task.sample({t!r}) must return a Reference (pose, velocity, acceleration), got {type(ref).__name__}"
        ) from None
    if any(p.shape != (6,) for p in parts):
        raise ValueError(
            f"task.sample({t!r}) must return a Reference of three (6,) arrays, got shapes {[p.shape for p in parts]}"
        )
    if any(p.dtype.kind not in _REAL_KINDS for p in parts):
        raise TypeError(f"task.sample({t!r}) must return real numbers, got dtypes {[str(p.dtype) for p in parts]}")
    v = np.concatenate(parts).astype(np.float64)
    finite = np.isfinite(v)
    if not finite.all():
        bad = [_REFERENCE_FIELDS[i] for i in np.flatnonzero(~finite)]
        raise ValueError(f"task.sample({t!r}) returned a Reference with NaN or inf in {', '.join(bad)}")
    return v
