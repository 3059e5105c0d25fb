"""Small dense linear algebra that numpy lacks (scipy is not a dependency)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def expm(A: ArrayLike) -> Array:
    """Matrix exponential of a small square matrix: scaling and squaring with a Taylor series.

    The matrix is scaled by ``2^-s`` until its 1-norm is at most 0.25, expanded to 20 terms
    (truncation error far below machine precision there), then squared ``s`` times.
    """
    a = np.asarray(A, dtype=float)
    norm = float(np.linalg.norm(a, 1)) if a.size else 0.0
    squarings = max(0, int(math.ceil(math.log2(norm / 0.25)))) if norm > 0.25 else 0
    x = a / 2.0**squarings
    term = np.eye(a.shape[0])
    out = term.copy()
    for k in range(1, 20):
        term = term @ x / k
        out = out + term
    for _ in range(squarings):
        out = out @ out
    return out
