"""Argument checks shared by the env, the params and the policies: one message style everywhere.

Each check names the argument, says what was wrong and what is allowed, and raises ``TypeError`` for
the wrong kind of value (a string, a complex number, a bool where a number is meant) and ``ValueError``
for the right kind with a bad value (NaN, out of range). Numpy scalars (``np.float32(2.0)``,
``np.int64(3)``) are numbers like any other.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np
from numpy.typing import NDArray

_REAL_KINDS = "fiu"  # numpy dtype kinds that hold real numbers (bool 'b' and complex 'c' are not)


def is_real_number(value: Any) -> bool:
    """True for a real number: Python or numpy int/float, not a bool, not complex."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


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
    if not isinstance(value, (numbers.Integral)) or isinstance(value, (bool, np.bool_)):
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
