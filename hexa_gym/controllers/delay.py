"""Stability of one sampled control channel whose measurement is many control steps old: pure numpy.

The loop is the one of :mod:`~hexa_gym.controllers.noise` with the delayed measurement as an input
(``_core_matrices`` there: per phase ``c+ = A c + D y_old``, ``y_old = c[0:2]`` ``delay`` steps ago),
lifted over its refresh period ``h`` with ``w = z^h``: the phases' states ``X`` satisfy ``N(w) X = 0``
(:func:`lifted_N`), and the closed-loop roots are the zeros of ``det N``. ``N`` holds only negative
powers of ``w``, so it is analytic outside any circle about 0 and ``det N(inf) = 1``: by the argument
principle, the roots with ``|w| >= rho`` number minus the winding of ``det N`` along ``|w| = rho``, and
the roots inside any closed path in ``|w| > 0`` number its winding along that path.

Why a long delay is cheap here (the tuner's 10 s bound, ``experiments/tuner_speed.py``):

* :class:`DelayFreePart` evaluates ``det N(w)`` from the loop *without* delay (precomputed once) and the
  delay's powers ``w^q`` alone: by the matrix determinant lemma on ``4 r``-square matrices (``r`` the
  phases with a new measurement), not the ``9h``-square ``N``; its cost per ``w`` does not grow with the delay.
* :func:`roots_in_sector` counts the roots in a thin sector at low frequency outside the unit circle
  (``|arg w| <= 4`` turns of the delay term): a delay makes a loop unstable first at low frequency, so a
  root there, and the verdict "unstable" (exact: the root is outside the unit circle), costs a few thousand
  samples whatever the delay.
* :func:`roots_outside` counts on a whole circle (:func:`certainly_unstable`: ``rho > 1``, where the delay
  term is damped; then the unit circle), its samples refined where the phase turns by more than pi/4.
* :func:`unit_circle_verdict` chains them; only a loop they find stable (or cannot decide) goes on to
  :func:`unstable_count` on the lifted ``N``, which also sets the frequency grid of the noise integral.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

DAMPING = 4.0
"""``rho^(delay / h)`` of the circle of :func:`certainly_unstable`: the delayed term is 4x smaller there."""
SECTOR_TURNS = 4.0
"""How many turns of the delay term the sector of :func:`roots_in_sector` spans."""
SECTOR_SAMPLES_PER_TURN = 128
"""Initial samples of each of the sector's four legs, per turn of :data:`SECTOR_TURNS`."""
POLE_CLEARANCE = 1e-6
""":func:`roots_outside` gives no verdict on a circle this close (in ``|w|``) to a pole of the delay-free loop."""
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


class DelayFreePart:
    """``det N(w)`` (:func:`lifted_N`) at a cost independent of the delay: the delay-free closed loop, precomputed.

    Write ``N = K' - (R - R0) E^T``: ``K'`` is the lifted loop *without* delay (each phase's step
    ``A'_i = A_i + D_i [I 0]``, the measurement read the same step), block cyclic, so
    ``det K' = det(I - Phi' / w)`` with the period map ``Phi' = A'_(h-1) ... A'_0`` (Schur-stable for any
    candidate that holds without delay: no pole near the unit circle); ``(R - R0) E^T`` swaps each phase's
    undelayed read for the delayed one. Both read only ``(pos, vel)`` entries, so by the matrix
    determinant lemma ``det N = det K' det(I - G)`` with ``G`` of size ``4 r`` (``r`` phases with a new
    measurement): ``G(w) = (Mtop (w I - Phi')^-1 S + Fr) C(w)``, where ``Mtop``, ``S`` and ``Fr`` are real
    products of the phases' matrices (computed here) and the delay sits only in the diagonal
    ``C(w) = diag(+-w^q)``, ``q`` the whole periods by which a measurement is old (0 for the undelayed read).
    """

    def __init__(self, cores: list[tuple[Array, ...]], delay: int) -> None:
        h = len(cores)
        nc = cores[0][0].shape[0]
        self.h, self.nc = h, nc
        read = np.zeros((2, nc))
        read[0, 0] = read[1, 1] = 1.0
        steps = [A + D @ read for A, D, *_rest in cores]  # the undelayed loop's steps A'_i
        M = np.eye(nc)
        tops = []  # M'_j[0:2]: the (pos, vel) of phase j from the period's start
        for A in steps:
            tops.append(M[0:2])
            M = A @ M
        self.Phi = M
        self.poles = np.linalg.eigvals(M)
        # the terms of (R - R0) E^T: for each step i that reads a measurement, +w^q_i D_i reading phase src_i
        # (delayed) and -D_i reading phase i (what K' already holds)
        terms = []
        for i, (_A, D, *_rest) in enumerate(cores):
            if np.any(D != 0.0):
                q, src = divmod(i - delay, h)
                terms += [(i, src, q, 1.0), (i, i, 0, -1.0)]
        k = 2 * len(terms)
        self.S = np.zeros((nc, k))  # A'_(h-1) ... A'_(i+1) D_i, per term
        self.Fr = np.zeros((k, k))  # (A'_(j-1) ... A'_(i+1) D_i)[0:2], j the phase the row term reads, j > i
        self.Mtop = np.zeros((k, nc))
        self.q = np.zeros(k, dtype=int)
        self.sign = np.ones(k)
        for t, (i, _src, q, sign) in enumerate(terms):
            cols = slice(2 * t, 2 * t + 2)
            self.q[cols], self.sign[cols] = q, sign
            P = cores[i][1]
            partial = {}
            for j in range(i + 1, h):
                partial[j] = P[0:2]
                P = steps[j] @ P
            self.S[:, cols] = P
            for r, (_i, row_phase, _q, _s) in enumerate(terms):
                if row_phase in partial:
                    self.Fr[2 * r : 2 * r + 2, cols] = partial[row_phase]
        for r, (_i, row_phase, _q, _s) in enumerate(terms):
            self.Mtop[2 * r : 2 * r + 2] = tops[row_phase]

    def distance_to_poles(self, rho: float) -> float:
        """How close (in ``|w|``) the delay-free loop's poles come to the circle ``|w| = rho``."""
        return float(np.min(np.abs(np.abs(self.poles) - rho)))

    def det(self, w: NDArray[np.complex128]) -> NDArray[np.complex128]:
        """``det N(w)`` for each ``w`` off the spectrum of ``Phi'`` (chunked: memory stays small)."""
        w = np.asarray(w, dtype=complex).reshape(-1)
        out = np.empty(len(w), dtype=complex)
        k = len(self.q)
        chunk = max(256, 2**21 // (k * k + self.nc * (self.nc + k) + 1))
        eye_n, eye_k = np.eye(self.nc), np.eye(k)
        for a in range(0, len(w), chunk):
            v = w[a : a + chunk]
            n = len(v)
            X = np.linalg.solve(v[:, None, None] * eye_n - self.Phi, np.broadcast_to(self.S, (n, *self.S.shape)))
            # the delay's powers w^q as exp(q log w) (cheaper than complex integer powers)
            G = (self.Mtop @ X + self.Fr) * (self.sign * np.exp(np.log(v)[:, None, None] * self.q))
            det_k = np.prod(1.0 - self.poles[None, :] / v[:, None], axis=1)
            out[a : a + n] = det_k * (np.linalg.det(eye_k - G) if k else 1.0)
        return out


def fast_det(cores: list[tuple[Array, ...]], delay: int, w: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """``det N(w)`` (:func:`lifted_N`) by the matrix determinant lemma (:class:`DelayFreePart`), for ``w`` off
    the spectrum of the period map."""
    return DelayFreePart(cores, delay).det(w)


def roots_outside(part: DelayFreePart, delay: int, rho: float, max_samples: int = MAX_SAMPLES) -> int | None:
    """Roots of ``det N`` with ``|w| >= rho``, by the winding of ``det N`` along ``|w| = rho``; ``None``: no verdict.

    The phase is sampled on a grid (offset by half a step, so that ``w = rho`` itself, a pole of the open
    loop when ``rho = 1``, is never a sample) refined where a step turns it by more than pi/4 (the
    criterion of :func:`unstable_count`), up to ``max_samples`` points; a non-finite or zero value, or a
    grid that would need more points, or a circle within :data:`POLE_CLEARANCE` of a pole of the delay-free
    loop, gives ``None``.
    """
    if part.distance_to_poles(rho) < POLE_CLEARANCE:
        return None  # the determinant lemma divides by (w I - Phi'): ill-conditioned on this circle
    h = part.h
    n0 = 64 * ((delay + h - 1) // h + 2)
    theta = 2.0 * np.pi * (np.arange(n0 + 1) + 0.5) / n0
    det = part.det(rho * np.exp(1j * theta))
    while True:
        if not np.all(np.isfinite(det)) or np.any(det == 0.0):
            return None
        turns = np.angle(det[1:] / det[:-1])
        bad = np.abs(turns) > np.pi / 4
        if not np.any(bad):
            return int(round(-np.sum(turns) / (2.0 * np.pi)))
        if len(theta) + int(np.sum(bad)) > max_samples:
            return None
        mid = 0.5 * (theta[:-1][bad] + theta[1:][bad])
        new = part.det(rho * np.exp(1j * mid))
        theta = np.insert(theta, np.flatnonzero(bad) + 1, mid)
        det = np.insert(det, np.flatnonzero(bad) + 1, new)


def certainly_unstable(cores: list[tuple[Array, ...]], delay: int, damping: float = DAMPING) -> bool:
    """True when the loop has a root with ``|w| >= rho > 1`` (see the module docstring): then it is unstable.

    False is no verdict. ``rho = damping^(h / delay)``; the winding of ``det N`` along ``|w| = rho`` is
    counted by :func:`roots_outside`.
    """
    if delay <= 0:
        return False
    n = roots_outside(DelayFreePart(cores, delay), delay, float(damping) ** (len(cores) / delay))
    return n is not None and n > 0


def _winding(f: Any, path: Any, t: Array, max_samples: int = MAX_SAMPLES) -> int | None:
    """Turns of ``f(path(t))`` (an analytic function along a closed path, ``t`` from 0 to 1), or ``None``.

    The initial grid ``t`` is refined where a step turns the phase by more than pi/4 (the criterion of
    :func:`unstable_count`); a non-finite or zero value, or more than ``max_samples`` points, gives ``None``.
    """
    val = f(path(t))
    while True:
        if not np.all(np.isfinite(val)) or np.any(val == 0.0):
            return None
        turns = np.angle(val[1:] / val[:-1])
        bad = np.abs(turns) > np.pi / 4
        if not np.any(bad):
            return int(round(np.sum(turns) / (2.0 * np.pi)))
        if len(t) + int(np.sum(bad)) > max_samples:
            return None
        mid = 0.5 * (t[:-1][bad] + t[1:][bad])
        at = np.flatnonzero(bad) + 1
        t, val = np.insert(t, at, mid), np.insert(val, at, f(path(mid)))


def roots_in_sector(part: DelayFreePart, delay: int, turns: float = SECTOR_TURNS) -> int | None:
    """Roots of ``det N`` in the sector ``1 <= |w| <= rho_out``, ``|arg w| <= alpha``, by the argument principle.

    A loop whose measurement is ``delay`` steps old goes unstable first at low frequency: its roots there
    lie where the phase of ``w^(-delay / h)`` turns ``turns`` times at most, ``alpha = turns 2 pi h / delay``,
    and ``rho_out^(delay / h) = 1e6``. ``det N`` is analytic in the sector (``N`` holds only negative powers
    of ``w``), so the winding along its boundary counts the roots inside: more than 0 proves the loop unstable,
    whatever the delay, at the cost of a few thousand samples. ``None``: no verdict (see :func:`_winding`).
    """
    h = part.h
    if delay <= 0 or part.distance_to_poles(1.0) < POLE_CLEARANCE:
        return None
    alpha = min(np.pi, turns * 2.0 * np.pi * h / delay)
    log_out = np.log(1e6) * h / delay  # ln rho_out

    def boundary(t: Array) -> NDArray[np.complex128]:
        # four legs of length 1/4: outer arc (-alpha -> alpha), ray in at +alpha, inner arc back, ray out at -alpha
        leg, u = np.divmod(4.0 * np.asarray(t), 1.0)
        leg = np.minimum(leg, 3).astype(int)
        u = np.where(t >= 1.0, 1.0, u)
        angle = np.choose(leg, [-alpha + 2 * alpha * u, alpha, alpha - 2 * alpha * u, -alpha])
        log_r = np.choose(leg, [log_out, log_out * (1 - u), 0.0, log_out * u])
        return np.exp(log_r + 1j * angle)

    return _winding(part.det, boundary, np.linspace(0.0, 1.0, 4 * SECTOR_SAMPLES_PER_TURN * int(np.ceil(turns)) + 1))


def unit_circle_verdict(cores: list[tuple[Array, ...]], delay: int) -> bool | None:
    """Whether the loop is unstable (a root with ``|w| >= 1``), from the winding along the unit circle.

    First the circle of :func:`certainly_unstable` (smooth: the delay term is damped there), then the unit
    circle itself, both through :class:`DelayFreePart`, so at a cost linear in the delay with ``2h``-square
    matrices. ``None`` where the sampling gives no verdict (the caller then counts on the lifted ``N``).
    """
    if delay <= 0:
        return None
    part = DelayFreePart(cores, delay)
    if 64 * (delay / part.h + 2) > 4 * SECTOR_SAMPLES_PER_TURN * SECTOR_TURNS:  # the sector is the cheaper
        n = roots_in_sector(part, delay)
        if n is not None and n > 0:
            return True
    n = roots_outside(part, delay, DAMPING ** (part.h / delay))
    if n is not None and n > 0:
        return True
    n = roots_outside(part, delay, 1.0)
    return None if n is None else n > 0
