"""Continuous Dryden turbulence (MIL-F-8785C, low-altitude form): spectra, shaping filters and the gust process.

Turbulence model
----------------
Low altitude (10 ft <= h <= 1000 ft), with ``h`` in ft and ``W20`` the mean wind speed at 20 ft:

* length scales ``L_w = h``, ``L_u = L_v = h / (0.177 + 0.000823 h)^1.2`` (ft);
* intensities ``sigma_w = 0.1 W20``, ``sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4``;
* mean wind (logarithmic profile, MIL-F-8785C) ``W(h) = W20 ln(h / 0.15) / ln(20 / 0.15)``;
* shaping filters, with ``V`` the airspeed (here: the mean wind speed, for a hovering vehicle),

  .. math::
     H_u(s) = \\sigma_u \\sqrt{\\frac{2 L_u}{\\pi V}} \\frac{1}{1 + \\frac{L_u}{V} s},\\qquad
     H_{v,w}(s) = \\sigma \\sqrt{\\frac{L}{\\pi V}} \\frac{1 + \\sqrt{3} \\frac{L}{V} s}{(1 + \\frac{L}{V} s)^2},

  driven by white noise of intensity pi, so each output has variance ``sigma^2``.

Below 10 ft (3.05 m, where the hexarotor usually flies) the 10 ft values are used; above
1000 ft the model does not apply and a ``ValueError`` is raised. Everything is converted to SI.
``u`` blows along the mean wind (``direction_deg`` from world x, counter-clockwise), ``v`` is
horizontal to its left, ``w`` is world up.

Each filter is written in dimensionless time ``s = t V / L`` (so its shape no longer depends on
``L / V``) with unit output variance, scaled by ``sigma``, and discretised exactly (zero-order
hold of the state transition and the noise covariance, Van Loan's method) over ``dt V / L``.
The sampled gust therefore has the specified variance at any step and for any intensity: a
zero or vanishing ``W20`` gives zero turbulence, and a vanishing airspeed a frozen gust, with
no ill-conditioned matrix. It starts from its stationary distribution. The white noise comes only
from the wrapper's own generator (``rng``, 5 standard normals per step; see
:mod:`hexa_gym.wrappers.base`).

The wind-and-drag wrapper around it is :class:`hexa_gym.wrappers.DrydenWind`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from hexa_gym.model.linalg import expm
from hexa_gym.validation import as_real, check_range, check_vector3

Array = np.ndarray

FT = 0.3048
"""One foot in m."""
KNOT = 0.514444
"""One knot in m/s."""
Z0_FT = 0.15
"""Surface roughness of the MIL-F-8785C log wind profile, ft."""


MAX_W20 = 100.0
"""Largest accepted mean wind at 20 ft, m/s (the spec's "severe" is 45 kt = 23 m/s)."""


def dryden_low_altitude(altitude_m: float, w20_ms: float) -> dict[str, Any]:
    """Intensities, length scales and mean wind of the low-altitude Dryden model, SI units.

    Parameters
    ----------
    altitude_m:
        Altitude in m; values below 10 ft are raised to 10 ft; must be <= 1000 ft (304.8 m).
    w20_ms:
        Mean wind speed at 20 ft (6.1 m), m/s, in [0, 100] (0: calm, no wind and no turbulence).

    Returns
    -------
    dict with ``sigma`` (3,) m/s and ``length`` (3,) m in the (u, v, w) order, ``mean_wind``
    (m/s, at the altitude used) and ``altitude`` (m, the one used).
    """
    alt = as_real("altitude", altitude_m, "m")
    if not (math.isfinite(alt) and alt <= 1000.0 * FT):
        raise ValueError(f"altitude must be in (-inf, {1000 * FT}] m for the low-altitude model, got {altitude_m!r}")
    w20 = check_range("w20", w20_ms, 0.0, MAX_W20, "m/s")
    h = max(alt / FT, 10.0)
    base = 0.177 + 0.000823 * h
    sigma_w = 0.1 * w20
    sigma_uv = sigma_w / base**0.4
    length_uv = h / base**1.2 * FT
    mean = w20 * math.log(h / Z0_FT) / math.log(20.0 / Z0_FT)
    return {
        "sigma": np.array([sigma_uv, sigma_uv, sigma_w]),
        "length": np.array([length_uv, length_uv, h * FT]),
        "mean_wind": mean,
        "altitude": h * FT,
    }


def _continuous_lyapunov(a: Array, q: Array) -> Array:
    """Solve ``a p + p a^T + q = 0`` for ``p`` (small stable matrices, Kronecker form)."""
    n = a.shape[0]
    k = np.kron(np.eye(n), a) + np.kron(a, np.eye(n))
    p = np.linalg.solve(k, -q.reshape(-1)).reshape(n, n)
    return 0.5 * (p + p.T)


def unit_shaping_filter(second_order: bool) -> tuple[Array, Array, Array]:
    """State space (A, B, C) of a Dryden shaping filter in dimensionless time ``s = t V / L``,
    driven by unit-intensity white noise, with unit output variance.

    First order (``u``): ``sqrt(2) / (1 + s)``. Second order (``v``, ``w``):
    ``(1 + sqrt(3) s) / (1 + s)^2``, whose output variance with unit input is 1/4 + 3/4 = 1.
    Times ``sigma``, in real time, these are the spec's ``H_u`` and ``H_{v,w}``.
    """
    if not second_order:
        return np.array([[-1.0]]), np.array([[math.sqrt(2.0)]]), np.array([[1.0]])
    a = np.array([[0.0, 1.0], [-1.0, -2.0]])
    return a, np.array([[0.0], [1.0]]), np.array([[1.0, math.sqrt(3.0)]])


def _sqrt_psd(p: Array) -> Array:
    """A matrix ``l`` with ``l l^T = p`` for a symmetric positive semi-definite ``p``."""
    w, v = np.linalg.eigh(p)
    return v * np.sqrt(np.clip(w, 0.0, None))


def _block_diag(blocks: list[Array]) -> Array:
    """The block-diagonal matrix of ``blocks`` (2-D arrays)."""
    rows, cols = sum(b.shape[0] for b in blocks), sum(b.shape[1] for b in blocks)
    out = np.zeros((rows, cols))
    r = c = 0
    for b in blocks:
        out[r : r + b.shape[0], c : c + b.shape[1]] = b
        r, c = r + b.shape[0], c + b.shape[1]
    return out


GUST_STATES = 5
"""Size of the Dryden filter state: 1 (``u``, first order) + 2 (``v``) + 2 (``w``)."""


class DrydenGust:
    """Exact-discretised Dryden gust process in the (u, v, w) axes, m/s, for one vehicle or a batch.

    Parameters
    ----------
    sigma, length:
        Intensities (m/s, >= 0) and length scales (m, > 0), shape (3,) each, in the (u, v, w) order.
    airspeed:
        ``V`` of the filters, m/s (>= 0; 0 freezes the gust at its initial draw).

    The three filters are stacked in one state of :data:`GUST_STATES` entries. The kernel is array code over
    any leading batch axis (``x`` of shape (5,) for one vehicle, (N, 5) for N): :meth:`initial_state` maps 5
    standard normals per vehicle to a stationary draw, :meth:`advance` steps ``x_{k+1} = A_d x_k + L_q w_k``
    with 5 new standard normals ``w_k`` per vehicle, :meth:`gust` is the output (u, v, w) in m/s. The
    single-env :class:`DrydenWind` and the batched :class:`~hexa_gym.wrappers.vector.VectorDrydenWind` both
    call it. For one vehicle, :meth:`reset` and :meth:`step` hold the state and draw the normals from a
    generator (5 per call, in the order of the state).
    """

    def __init__(self, sigma: ArrayLike, length: ArrayLike, airspeed: float) -> None:
        self.sigma = check_vector3("sigma", sigma, "m/s", bound=1e6)
        self.length = check_vector3("length", length, "m", bound=1e9)
        if np.any(self.sigma < 0.0) or np.any(self.length <= 0.0):
            raise ValueError(f"sigma must be >= 0 and length > 0, got {self.sigma.tolist()}, {self.length.tolist()}")
        self.airspeed = check_range("airspeed", airspeed, 0.0, 1e6, "m/s")
        self._filters = [unit_shaping_filter(second_order=i > 0) for i in range(3)]
        self._stationary = [_continuous_lyapunov(a, b @ b.T) for a, b, _ in self._filters]
        self._initial = _block_diag([_sqrt_psd(p) for p in self._stationary]).T  # x0 = normals @ this
        self._output = _block_diag([c for _, _, c in self._filters]).T  # (5, 3): unit outputs = x @ this
        self._output_t = self._output.T  # C, the view the one-vehicle path multiplies by (made once)
        self._cache: dict[float, tuple[Array, Array]] = {}
        self._by_dt: dict[float, tuple[Array, Array, Array, Array]] = {}  # dt as given -> its matrices and A_d, L_q
        self._x: Array = np.zeros(GUST_STATES)

    def stationary_std(self) -> Array:
        """Standard deviation of each output of the continuous process, m/s, shape (3,)."""
        unit = [math.sqrt(float((c @ p @ c.T)[0, 0])) for (_, _, c), p in zip(self._filters, self._stationary)]
        return self.sigma * np.array(unit)

    def discrete(self, dt: float) -> tuple[Array, Array]:
        """``(A_d^T, L_q^T)``, (5, 5) each, of a step of ``dt`` s (Van Loan; ``dt`` rounded to 1e-12 s, cached)."""
        return self._matrices(dt)[:2]

    def _matrices(self, dt: float) -> tuple[Array, Array, Array, Array]:
        """:meth:`discrete`'s ``(A_d^T, L_q^T)`` and their transposes (views), found by ``dt`` itself once seen
        (a step's few distinct ``dt``; rounding each one again would cost more than the rest of the step)."""
        hit = self._by_dt.get(dt)
        if hit is None:
            ad_t, lq_t = self._discretize(dt)
            hit = (ad_t, lq_t, ad_t.T, lq_t.T)
            if len(self._by_dt) < 1024:  # bounded: a run of ever new step sizes rounds each one
                self._by_dt[dt] = hit
        return hit

    def _discretize(self, dt: float) -> tuple[Array, Array]:
        key = round(dt, 12)
        if key not in self._cache:
            ads, lqs = [], []
            for (a, b, _), length in zip(self._filters, self.length):
                h = key * self.airspeed / length  # dimensionless step
                n = a.shape[0]
                m = np.zeros((2 * n, 2 * n))
                m[:n, :n] = -a
                m[:n, n:] = b @ b.T
                m[n:, n:] = a.T
                e = expm(m * h)
                ad = e[n:, n:].T
                qd = ad @ e[:n, n:]
                ads.append(ad)
                lqs.append(_sqrt_psd(0.5 * (qd + qd.T)))
            self._cache[key] = (_block_diag(ads).T, _block_diag(lqs).T)
        return self._cache[key]

    def initial_state(self, normals: Array) -> Array:
        """Stationary filter states, (..., 5), from standard normals (..., 5)."""
        return normals.dot(self._initial)

    def advance(self, x: Array, dt: float, normals: Array) -> Array:
        """The filter states (..., 5) after ``dt`` s (> 0), driven by standard normals (..., 5)."""
        ad_t, lq_t, ad, lq = self._matrices(dt)
        if x.ndim == 1:  # one vehicle: A_d x, the numbers of x A_d^T (and faster on a vector)
            return ad.dot(x) + lq.dot(normals)
        return x.dot(ad_t) + normals.dot(lq_t)  # ndarray.dot: the numbers of @, faster on small arrays

    def gust(self, x: Array) -> Array:
        """Gust (u, v, w) in m/s, (..., 3), of the filter states (..., 5)."""
        if x.ndim == 1:  # C x, the numbers of x C^T
            return self.sigma * self._output_t.dot(x)
        return self.sigma * x.dot(self._output)

    def reset(self, rng: np.random.Generator) -> Array:
        """Draw the filter states from their stationary distribution; return the gust (3,) m/s."""
        self._x = self.initial_state(rng.standard_normal(GUST_STATES))
        return self.output()

    def step(self, dt: float, rng: np.random.Generator) -> Array:
        """Advance by ``dt`` s (> 0) and return the gust (u, v, w) in m/s, shape (3,)."""
        self._x = self.advance(self._x, dt, rng.standard_normal(GUST_STATES))
        return self.output()

    def output(self) -> Array:
        """Current gust (u, v, w), m/s, shape (3,)."""
        return self.gust(self._x)
