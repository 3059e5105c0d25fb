"""Continuous Dryden turbulence (MIL-F-8785C, low-altitude form) and its drag force.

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

Each filter is discretised exactly (zero-order hold of the state transition and the noise
covariance of the continuous process, Van Loan's method), so the sampled gust has the specified
variance at any step; it starts from its stationary distribution. The white noise comes only
from the wrapper's own generator (``rng``, 5 standard normals per step; see
:mod:`hexa_gym.wrappers.base`).

Drag model
----------
The force on the airframe, world frame, per axis ``i``:
``F_i = 0.5 rho Cd_i A_i |v_rel,i| v_rel,i`` with ``v_rel = wind - body velocity`` (m/s).
Defaults: ``rho`` = 1.225 kg/m^3 (sea level ISA), ``Cd`` = (1.0, 1.0, 1.2) (bluff body
sideways, flat plate normal to the flow vertically), ``A`` = (0.04, 0.04, 0.09) m^2 (areas of
a 2 kg hexarotor with 0.215 m arms projected on the planes normal to x, y and z, rotor disks
excluded). These are engineering estimates, not measurements; pass your own. The force acts at
the centre of mass (no torque), and the attitude is taken as near level.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike

from hexa_gym.linalg import expm
from hexa_gym.protocol import State
from hexa_gym.wrappers.base import ZERO3, Array, WrenchWrapper, check_vector3

FT = 0.3048
"""One foot in m."""
KNOT = 0.514444
"""One knot in m/s."""
AIR_DENSITY = 1.225
"""Sea-level air density, kg/m^3."""
Z0_FT = 0.15
"""Surface roughness of the MIL-F-8785C log wind profile, ft."""


def dryden_low_altitude(altitude_m: float, w20_ms: float) -> dict[str, Any]:
    """Intensities, length scales and mean wind of the low-altitude Dryden model, SI units.

    Parameters
    ----------
    altitude_m:
        Altitude in m; values below 10 ft are raised to 10 ft; must be <= 1000 ft (304.8 m).
    w20_ms:
        Mean wind speed at 20 ft (6.1 m), m/s, > 0.

    Returns
    -------
    dict with ``sigma`` (3,) m/s and ``length`` (3,) m in the (u, v, w) order, ``mean_wind``
    (m/s, at the altitude used) and ``altitude`` (m, the one used).
    """
    if not (math.isfinite(altitude_m) and altitude_m <= 1000.0 * FT):
        raise ValueError(f"altitude must be in (-inf, {1000 * FT}] m for the low-altitude model, got {altitude_m!r}")
    if not (math.isfinite(w20_ms) and w20_ms > 0.0):
        raise ValueError(f"w20 must be in (0, inf) m/s, got {w20_ms!r}")
    h = max(altitude_m / FT, 10.0)
    base = 0.177 + 0.000823 * h
    sigma_w = 0.1 * w20_ms
    sigma_uv = sigma_w / base**0.4
    length_uv = h / base**1.2 * FT
    mean = w20_ms * math.log(h / Z0_FT) / math.log(20.0 / Z0_FT)
    return {
        "sigma": np.array([sigma_uv, sigma_uv, sigma_w]),
        "length": np.array([length_uv, length_uv, h * FT]),
        "mean_wind": mean,
        "altitude": h * FT,
    }


def _continuous_lyapunov(a: Array, q: Array) -> Array:
    """Solve ``a p + p a^T + q = 0`` for ``p`` (small matrices, Kronecker form)."""
    n = a.shape[0]
    k = np.kron(np.eye(n), a) + np.kron(a, np.eye(n))
    p = np.linalg.solve(k, -q.reshape(-1)).reshape(n, n)
    return 0.5 * (p + p.T)


def _shaping_filter(sigma: float, length: float, airspeed: float, second_order: bool) -> tuple[Array, Array, Array]:
    """State space (A, B, C) of the Dryden shaping filter for unit-intensity white noise input.

    The input intensity pi of the spec is folded into B, so the output variance is ``sigma^2``.
    """
    t = length / airspeed
    noise = math.sqrt(math.pi)
    if not second_order:
        k = sigma * math.sqrt(2.0 * length / (math.pi * airspeed))
        return np.array([[-1.0 / t]]), np.array([[noise * k / t]]), np.array([[1.0]])
    k = sigma * math.sqrt(length / (math.pi * airspeed))
    a = np.array([[0.0, 1.0], [-1.0 / t**2, -2.0 / t]])
    b = np.array([[0.0], [noise]])
    c = (k / t**2) * np.array([[1.0, math.sqrt(3.0) * t]])
    return a, b, c


class DrydenGust:
    """Exact-discretised Dryden gust process in the (u, v, w) axes, m/s.

    Parameters
    ----------
    sigma, length:
        Intensities (m/s) and length scales (m), shape (3,) each, in the (u, v, w) order.
    airspeed:
        ``V`` of the filters, m/s (> 0).

    Call :meth:`reset` with a generator, then :meth:`step` with the time step (s) to advance.
    """

    def __init__(self, sigma: ArrayLike, length: ArrayLike, airspeed: float) -> None:
        self.sigma = np.asarray(sigma, dtype=float)
        self.length = np.asarray(length, dtype=float)
        if not (math.isfinite(airspeed) and airspeed > 0.0):
            raise ValueError(f"airspeed must be in (0, inf) m/s, got {airspeed!r}")
        self.airspeed = float(airspeed)
        self._filters = [
            _shaping_filter(s, L, self.airspeed, second_order=(i > 0))
            for i, (s, L) in enumerate(zip(self.sigma, self.length))
        ]
        self._cache: dict[float, list[tuple[Array, Array]]] = {}
        self._x: list[Array] = []

    def stationary_std(self) -> Array:
        """Standard deviation of each output of the continuous filters, m/s, shape (3,)."""
        out = []
        for a, b, c in self._filters:
            p = _continuous_lyapunov(a, b @ b.T)
            out.append(math.sqrt(float((c @ p @ c.T)[0, 0])))
        return np.array(out)

    def _discrete(self, dt: float) -> list[tuple[Array, Array]]:
        key = round(dt, 12)
        if key not in self._cache:
            mats = []
            for a, b, _ in self._filters:
                n = a.shape[0]
                m = np.zeros((2 * n, 2 * n))
                m[:n, :n] = -a
                m[:n, n:] = b @ b.T
                m[n:, n:] = a.T
                e = expm(m * dt)
                ad = e[n:, n:].T
                qd = ad @ e[:n, n:]
                mats.append((ad, _sqrt_psd(0.5 * (qd + qd.T))))
            self._cache[key] = mats
        return self._cache[key]

    def reset(self, rng: np.random.Generator) -> Array:
        """Draw the filter states from their stationary distribution; return the gust (3,) m/s."""
        self._x = []
        for a, b, _ in self._filters:
            p = _continuous_lyapunov(a, b @ b.T)
            self._x.append(_sqrt_psd(p) @ rng.standard_normal(a.shape[0]))
        return self.output()

    def step(self, dt: float, rng: np.random.Generator) -> Array:
        """Advance by ``dt`` s (> 0) and return the gust (u, v, w) in m/s, shape (3,)."""
        noise = rng.standard_normal(5)
        parts = (noise[0:1], noise[1:3], noise[3:5])
        self._x = [ad @ x + lq @ n for (ad, lq), x, n in zip(self._discrete(dt), self._x, parts)]
        return self.output()

    def output(self) -> Array:
        """Current gust (u, v, w), m/s, shape (3,)."""
        return np.array([float((c @ x)[0]) for (_, _, c), x in zip(self._filters, self._x)])


def _sqrt_psd(p: Array) -> Array:
    """A matrix ``l`` with ``l l^T = p`` for a symmetric positive semi-definite ``p``."""
    w, v = np.linalg.eigh(p)
    return v * np.sqrt(np.clip(w, 0.0, None))


def drag_force(v_rel: Array, drag_coefficients: Array, areas_m2: Array, air_density: float = AIR_DENSITY) -> Array:
    """Per-axis quadratic drag ``0.5 rho Cd A |v| v`` in N for a relative air velocity in m/s."""
    return 0.5 * air_density * drag_coefficients * areas_m2 * np.abs(v_rel) * v_rel


class DrydenWind(WrenchWrapper, gym.utils.RecordConstructorArgs):
    """Dryden turbulence plus mean wind, applied as an aerodynamic drag force (see module doc).

    Parameters
    ----------
    env:
        An env whose ``unwrapped`` implements :mod:`hexa_gym.protocol`.
    w20:
        Mean wind speed at 20 ft, m/s (> 0). Default 15 kt = 7.72 m/s, the spec's "light"
        turbulence (30 kt moderate, 45 kt severe).
    altitude:
        Altitude at which the turbulence is evaluated, m (default 2 m, the paper's hover
        height; below 10 ft the 10 ft model is used).
    direction_deg:
        Direction the mean wind blows towards, deg from world x, counter-clockwise.
    include_mean_wind:
        Add the mean wind to the gusts (default True); False gives turbulence only.
    airspeed:
        ``V`` of the shaping filters, m/s; default the mean wind speed at ``altitude``.
    drag_coefficients, areas_m2:
        ``Cd`` (dimensionless) and projected areas (m^2) per world axis, shape (3,).
    air_density:
        ``rho``, kg/m^3.
    relative_to_body:
        Use ``wind - body velocity`` as the relative air velocity (default True); False uses
        the wind alone.
    source:
        Name of this wrapper's external-wrench source (default ``"DrydenWind"``).

    ``info["disturbance"]["sources"][source]["wind_world"]`` is the wind velocity (m/s, world
    frame) of the step and ``"gust_uvw"`` the turbulence in the (u, v, w) axes.

    Example
    -------
    >>> import gymnasium as gym, hexa_gym
    >>> from hexa_gym.wrappers import DrydenWind
    >>> env = DrydenWind(gym.make("TiltedHexarotor-v0"), w20=30 * 0.514444)  # moderate
    >>> obs, info = env.reset(seed=3)     # the same seed gives the same gusts
    """

    def __init__(
        self,
        env: gym.Env,
        w20: float = 15.0 * KNOT,
        altitude: float = 2.0,
        direction_deg: float = 0.0,
        include_mean_wind: bool = True,
        airspeed: float | None = None,
        drag_coefficients: ArrayLike = (1.0, 1.0, 1.2),
        areas_m2: ArrayLike = (0.04, 0.04, 0.09),
        air_density: float = AIR_DENSITY,
        relative_to_body: bool = True,
        source: str | None = None,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, w20=w20, altitude=altitude, direction_deg=direction_deg,
            include_mean_wind=include_mean_wind, airspeed=airspeed,
            drag_coefficients=drag_coefficients, areas_m2=areas_m2, air_density=air_density,
            relative_to_body=relative_to_body, source=source,
        )  # fmt: skip
        WrenchWrapper.__init__(self, env, source)
        self.spec_values = dryden_low_altitude(float(altitude), float(w20))
        if not math.isfinite(direction_deg):
            raise ValueError(f"direction_deg must be a finite number, got {direction_deg!r}")
        v = self.spec_values["mean_wind"] if airspeed is None else float(airspeed)
        self.gust = DrydenGust(self.spec_values["sigma"], self.spec_values["length"], v)
        self._cd = check_vector3("drag_coefficients", drag_coefficients, "1")
        self._area = check_vector3("areas_m2", areas_m2, "m^2")
        if np.any(self._cd < 0) or np.any(self._area < 0):
            raise ValueError("drag_coefficients and areas_m2 must be >= 0")
        if not (math.isfinite(air_density) and air_density > 0):
            raise ValueError(f"air_density must be in (0, inf) kg/m^3, got {air_density!r}")
        self._rho = float(air_density)
        psi = math.radians(direction_deg)
        # columns: u (along the mean wind), v (horizontal, to its left), w (up), in world axes
        self._axes = np.array([[math.cos(psi), -math.sin(psi), 0.0], [math.sin(psi), math.cos(psi), 0.0], [0, 0, 1.0]])
        mean = self.spec_values["mean_wind"] if include_mean_wind else 0.0
        self._mean_world = self._axes @ np.array([mean, 0.0, 0.0])
        self._relative = bool(relative_to_body)
        self._t_last: float | None = None
        self._uvw = np.zeros(3)
        self._wind = self._mean_world.copy()

    @property
    def sigma(self) -> Array:
        """Specified gust intensities (u, v, w), m/s."""
        return self.spec_values["sigma"]

    def on_reset(self) -> dict[str, Any]:
        self._uvw = self.gust.reset(self.rng)
        self._t_last = None
        self._wind = self._mean_world + self._axes @ self._uvw
        return {"wind_world": self._wind.copy(), "gust_uvw": self._uvw.copy()}

    def wrench(self, t: float, state: State) -> tuple[Array, Array]:
        if self._t_last is not None and t > self._t_last:
            self._uvw = self.gust.step(t - self._t_last, self.rng)
        self._t_last = t
        self._wind = self._mean_world + self._axes @ self._uvw
        v_rel = self._wind - state.velocity if self._relative else self._wind
        return drag_force(v_rel, self._cd, self._area, self._rho), ZERO3

    def wrench_detail(self) -> dict[str, Any]:
        return {"wind_world": self._wind.copy(), "gust_uvw": self._uvw.copy()}
