"""The few functions the classical laws use, for one env and for a batch (:mod:`hexa_gym.controllers.base`).

A law is written once, on observation columns; it is given :data:`SCALAR_OPS` for one env (floats, ``math``) or
:data:`ARRAY_OPS` for a batch (numpy arrays of shape (n_envs,), or the stacked (k, n_envs) rows of ``rows``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hexa_gym.model.kinematics import wrap_angle

Array = NDArray[np.float64]


class _Ops:
    """The few functions the laws use, for one env (floats, ``math``)."""

    wrap = staticmethod(wrap_angle)  # (-pi, pi], plain floats through math

    @staticmethod
    def rows(law: Callable[..., Any], *rows: Any) -> list[Any]:
        """``law`` applied to each component: to the ``i``-th entries of ``rows`` (sequences of floats), for each ``i``."""
        return list(map(law, *rows))

    @staticmethod
    def gains(values: Any) -> Any:
        """A law's per-component gains as :meth:`rows` takes them (floats as given)."""
        return values

    @staticmethod
    def clip1(v: float) -> float:
        return -1.0 if v < -1.0 else (1.0 if v > 1.0 else v)

    @staticmethod
    def sign(v: float) -> float:
        return float((v > 0.0) - (v < 0.0))


class _ArrayOps:
    """The same functions for a batch (numpy arrays of shape (n_envs,))."""

    wrap = staticmethod(wrap_angle)

    @staticmethod
    def rows(law: Callable[..., Any], *rows: Any) -> Any:
        """``law`` applied once to the stacked components (arrays (k, n) or (k, 1)): the numbers of applying it to
        each component, entry by entry, in one array operation per term instead of ``k``."""
        return law(*rows)

    @staticmethod
    def gains(values: Any) -> Array:
        """Per-component gains (k floats, or k arrays (n,) of a stacked policy) as rows (k, 1) or (k, n)."""
        return np.array(values, dtype=float).reshape(len(values), -1)

    @staticmethod
    def clip1(v: Array) -> Array:
        return np.clip(v, -1.0, 1.0)

    sign = staticmethod(np.sign)


SCALAR_OPS, ARRAY_OPS = _Ops(), _ArrayOps()
