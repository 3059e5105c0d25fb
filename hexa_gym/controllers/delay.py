"""Stability of one sampled control channel whose measurement is many control steps old: pure numpy.

The loop is the one of :mod:`~hexa_gym.controllers.noise` with the delayed measurement as an input
(``_core_matrices`` there: per phase ``c+ = A c + D y_old``, ``y_old = c[0:2]`` ``delay`` steps ago),
lifted over its refresh period ``h`` with ``w = z^h``: the phases' states ``X`` satisfy ``N(w) X = 0``
(:func:`lifted_N`), and the closed-loop roots are the zeros of ``det N``. ``N`` holds only negative
powers of ``w``, so it is analytic outside any circle about 0 and ``det N(inf) = 1``: by the argument
principle, the roots with ``|w| >= rho`` number minus the winding of ``det N`` along ``|w| = rho``.

* :func:`unstable_count` counts them on the unit circle (the stability verdict of a long delay).
* :func:`certainly_unstable` counts them on a circle ``rho > 1`` chosen so that the delay term is
  damped there (``rho^(delay / h) = DAMPING``). Any root found there lies outside the unit circle, so the
  loop is unstable: the verdict is exact, not an approximation. Finding none says nothing (it then
  leaves the question to :func:`unstable_count`). On that circle ``det N`` is evaluated by the matrix
  determinant lemma (:func:`fast_det`) on a ``2h``-square matrix instead of the ``9h``-square ``N``, and
  the phase is sampled adaptively: only the steps that turn by more than pi/4 are halved.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

DAMPING = 4.0
"""``rho^(delay / h)`` of the circle of :func:`certainly_unstable`: the delayed term is 4x smaller there."""
MAX_SAMPLES = 2**18
"""The adaptive sampling of :func:`certainly_unstable` gives up (inconclusive) beyond this many points."""


def lifted_couplings(cores: list[tuple[Array, ...]], delay: int) -> list[tuple[int, int, Array, int]]:
    """The blocks of ``N(w)`` (:func:`unstable_count`): ``(row phase, column phase, matrix, power of w)``."""
    h = len(cores)
    nc = cores[0][0].shape[0]
    out = []
    for i, (A, D, *_rest) in enumerate(cores):
        nxt = (i + 1) % h  # the phase this step writes; the next period's phase 0 reads w c0 = ...
        shift = -1 if nxt == 0 else 0
        out.append((nxt, i, A, shift))
        q, src = divmod(i - delay, h)  # y_old of this step: c[0:2] at phase src, q periods back
        DC = np.zeros((nc, nc))
        DC[:, 0:2] = D
        out.append((nxt, src, DC, shift + q))
    return out


def lifted_N(
    couplings: list[tuple[int, int, Array, int]], nc: int, size: int, w: NDArray[np.complex128]
) -> NDArray[np.complex128]:
    """``N(w)`` for each ``w``: ``I`` minus the couplings of :func:`lifted_couplings` times their powers of ``w``."""
    N = np.zeros((len(w), size, size), dtype=complex)
    N[:, range(size), range(size)] = 1.0
    for row, col, M, power in couplings:
        N[:, row * nc : (row + 1) * nc, col * nc : (col + 1) * nc] -= w[:, None, None] ** power * M
    return N


def unstable_count(cores: list[tuple[Array, ...]], delay: int, rho: float = 1.0) -> tuple[int, int]:
    """Closed-loop roots with ``|w| >= rho`` of the periodic loop with a ``delay``-step delay, and the grid size.

    Lifted over the period ``h`` (``w = z^h``), the phases' states ``X`` satisfy ``N(w) X = 0`` with
    ``N(w) = I - (couplings in w^-1 and w^-m)``; ``N`` is analytic outside the circle ``|w| = rho``
    and ``det N(inf) = 1``, so by the argument principle the number of roots with ``|w| >= rho`` is
    minus the winding number of ``det N`` along that circle. ``det N`` is sampled on a uniform grid
    that is refined until no step turns its phase by more than pi/4.
    """
    h = len(cores)
    nc = cores[0][0].shape[0]
    size = h * nc
    couplings = lifted_couplings(cores, delay)
    chunk = max(64, 2**20 // (size * size))
    samples = 64 * ((delay + h - 1) // h + 2)
    while True:
        det = np.empty(samples + 1, dtype=complex)
        for a in range(0, samples + 1, chunk):
            w = rho * np.exp(2j * np.pi * np.arange(a, min(a + chunk, samples + 1)) / samples)
            det[a : a + len(w)] = np.linalg.det(lifted_N(couplings, nc, size, w))
        if not np.all(np.isfinite(det)) or np.any(det == 0.0):
            return 1, samples  # a root on the circle
        turns = np.angle(det[1:] / det[:-1])
        if np.max(np.abs(turns)) <= np.pi / 4 or samples > 2**21:
            return int(round(-np.sum(turns) / (2.0 * np.pi))), samples
        samples *= 4


def fast_det(cores: list[tuple[Array, ...]], delay: int, w: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """``det N(w)`` (:func:`lifted_N`) by the matrix determinant lemma, for ``w`` off the spectrum of the period map.

    ``N = K - R E^T``: ``K`` holds the phase-to-phase steps (block cyclic, ``det K = det(I - Phi / w)``
    with ``Phi = A_(h-1) ... A_0``) and ``R E^T`` the delayed couplings, which read only the
    ``(pos, vel)`` entries of each phase (``E``: 2h columns). So ``det N = det K det(I - E^T K^-1 R)``,
    and ``K^-1 R`` follows from one forward sweep over the phases and one 9 x 9 solve.
    """
    h = len(cores)
    nc = cores[0][0].shape[0]
    w = np.asarray(w, dtype=complex)
    n = len(w)
    R = np.zeros((h, n, nc, 2 * h), dtype=complex)  # R[nxt]: the delayed input written into phase nxt
    for i, (_A, D, *_rest) in enumerate(cores):
        nxt = (i + 1) % h
        q, src = divmod(i - delay, h)
        R[nxt, :, :, 2 * src : 2 * src + 2] += w[:, None, None] ** ((-1 if nxt == 0 else 0) + q) * D
    M = [np.eye(nc)]  # X_j = M_j X_0 + F_j
    F = [np.zeros((n, nc, 2 * h), dtype=complex)]
    for j in range(1, h):
        A = cores[j - 1][0]
        M.append(A @ M[-1])
        F.append(A @ F[-1] + R[j])
    A_last = cores[h - 1][0]
    Phi = A_last @ M[-1]
    K0 = np.eye(nc)[None] - Phi[None] / w[:, None, None]
    X0 = np.linalg.solve(K0, (A_last @ F[-1]) / w[:, None, None] + R[0])
    G = np.concatenate([M[j][0:2] @ X0 + F[j][:, 0:2] for j in range(h)], axis=1)
    return np.linalg.det(K0) * np.linalg.det(np.eye(2 * h)[None] - G)


def certainly_unstable(cores: list[tuple[Array, ...]], delay: int, damping: float = DAMPING) -> bool:
    """True when the loop has a root with ``|w| >= rho > 1`` (see the module docstring): then it is unstable.

    False is no verdict. The winding of ``det N`` along ``|w| = rho``, ``rho = damping^(h / delay)``, is
    summed over a grid refined where a step turns the phase by more than pi/4 (the criterion of
    :func:`unstable_count`), up to :data:`MAX_SAMPLES` points; a non-finite or zero value, or a grid
    that would need more points, answers False.
    """
    h = len(cores)
    if delay <= 0:
        return False
    rho = float(damping) ** (h / delay)
    theta = np.linspace(0.0, 2.0 * np.pi, 64 * ((delay + h - 1) // h + 2) + 1)
    det = fast_det(cores, delay, rho * np.exp(1j * theta))
    while True:
        if not np.all(np.isfinite(det)) or np.any(det == 0.0):
            return False
        turns = np.angle(det[1:] / det[:-1])
        bad = np.abs(turns) > np.pi / 4
        if not np.any(bad):
            return int(round(-np.sum(turns) / (2.0 * np.pi))) > 0
        if len(theta) + int(np.sum(bad)) > MAX_SAMPLES:
            return False
        mid = 0.5 * (theta[:-1][bad] + theta[1:][bad])
        new = fast_det(cores, delay, rho * np.exp(1j * mid))
        theta = np.insert(theta, np.flatnonzero(bad) + 1, mid)
        det = np.insert(det, np.flatnonzero(bad) + 1, new)
