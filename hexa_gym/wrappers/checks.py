"""Argument checks of the wrapper constructors: every bad value raises ``ValueError`` or
``TypeError`` naming the argument, its unit and what is allowed.

Besides finiteness, forces, torques and noise levels are bounded by :data:`MAX_FORCE_N`,
:data:`MAX_TORQUE_NM` and :data:`MAX_NOISE`: far beyond any airframe, but small enough that
nothing overflows to inf or NaN in the engine or in an observation.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

MAX_FORCE_N = 1e6
"""Largest external force a wrapper accepts per axis, N (a sanity bound, not a physical one)."""
MAX_TORQUE_NM = 1e6
"""Largest external torque a wrapper accepts per axis, N m (a sanity bound)."""
MAX_NOISE = 1e6
"""Largest noise std, uniform half-width or bias per channel (m, rad, m/s, rad/s; a sanity bound)."""


def as_real(name: str, value: Any, unit: str = "") -> float:
    """``value`` as a float if it is a real number (not a bool), else ``TypeError``; overflow -> ``ValueError``."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number{f' in {unit}' if unit else ''}, got {value!r}")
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
        raise TypeError(f"{name} must be numbers{f' in {unit}' if unit else ''}, got {value!r} ({err})") from None
    if raw.dtype.kind not in "iuf":
        raise TypeError(f"{name} must be real numbers{f' in {unit}' if unit else ''}, got {value!r}")
    return raw.astype(float)


def check_vector(name: str, value: Any, unit: str, size: int = 3, bound: float = math.inf) -> Array:
    """``value`` as a finite float array of shape (size,) with entries in ``[-bound, bound]``, else an error naming it."""
    v = as_float_array(name, value, unit)
    if v.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},) in {unit}, got shape {v.shape}")
    if not np.all(np.isfinite(v)) or np.any(np.abs(v) > bound):
        allowed = "finite" if bound == math.inf else f"finite and within [-{bound:g}, {bound:g}]"
        raise ValueError(f"{name} must be {allowed} (in {unit}), got {v.tolist()}")
    return v


def check_vector3(name: str, value: Any, unit: str, bound: float = math.inf) -> Array:
    """:func:`check_vector` with size 3."""
    return check_vector(name, value, unit, 3, bound)


def check_flag(name: str, value: Any) -> bool:
    """``value`` if it is a bool (or numpy bool), else ``TypeError`` naming it."""
    if not isinstance(value, bool | np.bool_):
        raise TypeError(f"{name} must be True or False, got {value!r}")
    return bool(value)
