"""The physical envelope of the maps: where the rotors can still hold the airframe, whatever the controller.

At a level hover the rotors must give, in the body frame, the weight of the airframe (and its payload) along z,
the wind force ``(F_x, F_y)`` back against the wind, and the roll and pitch torque that cancels an offset
payload's gravity torque. The six rotors of the hexarotor are six unknowns in ``[0, e_k T_max]`` (``T_max =
k_f omega_max^2``, ``e_k`` the rotor's effectiveness after a fault) and the wrench is ``F f``
(:func:`~hexa_gym.model.allocation.allocation_matrix`). The allocation keeps the thrust first, then roll and
pitch, then the lateral force, and gives up the yaw torque first
(:data:`~hexa_gym.model.allocation.DEFAULT_PRIORITY`), so the envelope leaves yaw free: five equations in six
thrusts, whose solutions are a line ``f = f_0 + s n`` (``n`` spans the null space of the five rows). The
airframe can hold the wrench iff some ``s`` keeps every thrust in its box, an interval test in closed form
(:func:`holds`). Outside that envelope no controller can hover: a map whose controller survives there shows a
bug (docs/robustness.md).

The derivation and the three boundaries it gives (the mass the thrust can no longer hold, the wind the tilt's
lateral force cannot reject, the tilt below which the lateral authority is too small) are in docs/robustness.md.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexa_gym.model.allocation import allocation_matrix
from hexa_gym.model.params import HexarotorParams, hover_speed

Array = NDArray[np.float64]

HELD_ROWS = (0, 1, 2, 3, 4)
"""The wrench components the envelope requires (fx, fy, fz, tx, ty); yaw torque, the allocation's last
priority, is left free."""
WIND_DIRECTIONS = ((1.0, 1.0), (-1.0, 1.0))
"""The directions of eq. 41's force (per-axis signs): (+, +) until t = pi s, then (-, +) until 2 pi s
(``sign(cos(t/2)), sign(sin(t/2))``)."""


def wind_directions(until_s: float = math.inf) -> tuple[tuple[float, float], ...]:
    """The directions of eq. 41's force that a flight ending at ``until_s`` s meets (the envelope must hold
    each): (+, +) alone up to pi s, both of :data:`WIND_DIRECTIONS` after."""
    return WIND_DIRECTIONS[:1] if until_s <= math.pi else WIND_DIRECTIONS


@functools.lru_cache(maxsize=1 << 16)  # a tilt grid of 10,000 airframes draws 10,000 tilts
def _held_rows(n_rotors: int, arm_length: float, alpha_deg: float, sigma: float) -> tuple[Array, Array]:
    """``(A^+, n)`` of the held rows ``A`` of the allocation matrix: the least-norm thrusts of a held wrench and
    the unit null direction of ``A`` (the yaw the envelope leaves free)."""
    from hexa_gym.model.allocation import tilted_rotor_geometry

    F = allocation_matrix(tilted_rotor_geometry(n_rotors, arm_length, math.radians(alpha_deg), sigma))
    A = F[list(HELD_ROWS)]
    return np.linalg.pinv(A), np.linalg.svd(A)[2][-1]


def holds(
    params: HexarotorParams,
    force_body: ArrayLike,
    torque_body: ArrayLike = (0.0, 0.0, 0.0),
    effectiveness: ArrayLike | None = None,
) -> bool:
    """Whether thrusts within ``[0, e_k T_max]`` give ``force_body`` (N) and the roll/pitch of ``torque_body``
    (N m), yaw free: some ``f = f_0 + s n`` inside the box (module doc). ``effectiveness``: (n_rotors,) in
    [0, 1] (default all 1)."""
    pinv, null = _held_rows(params.n_rotors, params.arm_length, params.alpha_deg, params.sigma)
    w = np.concatenate([np.asarray(force_body, float), np.asarray(torque_body, float)])[list(HELD_ROWS)]
    upper = params.max_thrust * (np.ones(len(null)) if effectiveness is None else np.asarray(effectiveness, float))
    f0 = pinv @ w  # the held rows have full rank (the Allocator refuses a geometry that does not)
    lo, hi = -math.inf, math.inf
    tol = 1e-9 * max(1.0, float(params.max_thrust))
    for f, n, u in zip(f0.tolist(), null.tolist(), upper.tolist()):
        if abs(n) < 1e-12:
            if f < -tol or f > u + tol:
                return False
            continue
        a, b = (-f - tol) / n, (u - f + tol) / n
        lo, hi = max(lo, min(a, b)), min(hi, max(a, b))
    return lo <= hi


def hover_holds(
    params: HexarotorParams,
    wind_n: float,
    payload_kg: float = 0.0,
    com_offset_x_m: float = 0.0,
    effectiveness: ArrayLike | None = None,
    directions: tuple[tuple[float, float], ...] = WIND_DIRECTIONS,
) -> bool:
    """Whether the airframe ``params`` (its ``mass`` without the payload) holds a level hover against eq. 41's
    wind of amplitude ``wind_n`` (N per axis) in each of its ``directions`` (default both), carrying
    ``payload_kg`` at ``com_offset_x_m`` (m, body x; its gravity torque ``-x m_p g`` about y is cancelled)."""
    weight = (params.mass + payload_kg) * params.g
    torque = (0.0, -com_offset_x_m * payload_kg * params.g, 0.0)  # the rotors cancel r x m_p g
    return all(holds(params, (-sx * wind_n, -sy * wind_n, weight), torque, effectiveness) for sx, sy in directions)


def largest(predicate: Callable[[float], bool], low: float, high: float, iterations: int = 50) -> float:
    """The largest value in ``[low, high]`` where ``predicate`` holds, by bisection, for a predicate that holds
    on an interval starting at ``low`` (``low`` itself if it fails there, ``high`` if it holds there)."""
    if not predicate(low):
        return low
    if predicate(high):
        return high
    for _ in range(iterations):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if predicate(mid) else (low, mid)
    return low


def thrust_limit_mass_factor(params: HexarotorParams) -> float:
    """The mass factor at which all rotors at ``omega_max`` just hold the weight: ``n T_max cos(alpha) / (m g)``."""
    return params.n_rotors * params.max_thrust * math.cos(params.alpha) / params.weight


def mass_boundary(params: HexarotorParams, wind_n: float) -> float:
    """The largest mass factor (>= 1) whose airframe still holds the hover against ``wind_n`` (N per axis)."""
    from dataclasses import replace

    top = thrust_limit_mass_factor(params) * (1.0 - 1e-12)  # params beyond it are refused
    return largest(lambda f: hover_holds(replace(params, mass=params.mass * f), wind_n), 1.0, top)


def lateral_capacity(params: HexarotorParams, **kwargs: float) -> float:
    """The largest eq. 41 amplitude (N per axis) the airframe rejects at hover (``kwargs``: of :func:`hover_holds`)."""
    return largest(lambda a: hover_holds(params, a, **kwargs), 0.0, 1e3)


def tilt_boundary(params: HexarotorParams, wind_n: float, high_deg: float = 60.0, iterations: int = 50) -> float:
    """The smallest tilt (deg) in (0, ``high_deg``] at which the airframe rejects ``wind_n`` (N per axis) at
    hover, by bisection (the lateral force grows with the tilt there); ``high_deg`` if even it cannot."""
    from dataclasses import replace

    def ok(alpha_deg: float) -> bool:
        try:
            tilted = replace(params, alpha_deg=alpha_deg)
        except ValueError:  # too steep for the thrust to hold the weight at all
            return False
        return hover_holds(tilted, wind_n)

    low, high = 1e-3, high_deg
    if ok(low) or not ok(high):
        return low if ok(low) else high
    for _ in range(iterations):
        mid = 0.5 * (low + high)
        low, high = (low, mid) if ok(mid) else (mid, high)
    return high


def true_params(row: dict[str, float], nominal: HexarotorParams) -> HexarotorParams | None:
    """The true airframe of one :class:`~.grids.Conditions` row (without its payload), or ``None`` where the
    params refuse it (its rotors cannot lift it at all)."""
    from dataclasses import replace

    try:
        return replace(
            nominal,
            mass=nominal.mass * row["mass_factor"],
            inertia=tuple(float(i) * row["inertia_factor"] for i in nominal.inertia),
            alpha_deg=row["alpha_deg"],
            k_f=nominal.k_f * row["k_f_factor"],
        )
    except ValueError:
        return None


def row_holds(
    row: dict[str, float], nominal: HexarotorParams, rotor: int | None = None, until_s: float = math.inf
) -> bool:
    """Whether the airframe of one conditions row lies inside the envelope (:func:`hover_holds`) for a flight
    ending at ``until_s`` s (:func:`wind_directions`); ``rotor`` overrides the row's faulty rotor."""
    params = true_params(row, nominal)
    if params is None:
        return False
    eff = np.ones(params.n_rotors)
    eff[int(row["fault_rotor"]) if rotor is None else rotor] -= row["fault_fraction"]
    return hover_holds(params, row["wind_n"], row["payload_kg"], row["com_offset_m"], eff, wind_directions(until_s))


def envelope(
    conds: Any, nominal: HexarotorParams | None = None, until_s: float = math.inf, rotor: int | None = None
) -> NDArray[np.bool_]:
    """(N,) whether each airframe of ``conds`` (:class:`~.grids.Conditions`) lies inside the envelope of a
    flight ending at ``until_s`` s: :func:`row_holds` of every row, the interval test done on all rows at once
    (``rotor`` overrides the rows' faulty rotor)."""
    nominal = HexarotorParams() if nominal is None else nominal
    c, n_rot, g = conds, nominal.n_rotors, nominal.g
    mass = nominal.mass * c.mass_factor
    k_f = nominal.k_f * c.k_f_factor
    # the params refuse the others (their rotors cannot lift them): their own hover speed, airframe by airframe
    hover = [hover_speed(m, g, n_rot, a, k) for m, a, k in zip(mass.tolist(), c.alpha_deg.tolist(), k_f.tolist())]
    valid = np.array(hover) < nominal.omega_max
    alphas, which = np.unique(c.alpha_deg, return_inverse=True)
    rows = [_held_rows(n_rot, nominal.arm_length, float(a), nominal.sigma) for a in alphas.tolist()]
    pinv = np.stack([r[0] for r in rows])[which]  # (N, n, 5)
    null = np.stack([r[1] for r in rows])[which]  # (N, n)
    t_max = k_f * nominal.omega_max * nominal.omega_max
    eff = np.ones((len(mass), n_rot))
    faulty = c.fault_rotor if rotor is None else np.full(len(mass), rotor)
    eff[np.arange(len(mass)), faulty] -= c.fault_fraction
    upper = t_max[:, None] * eff
    tol = (1e-9 * np.maximum(1.0, t_max))[:, None]
    inside = valid.copy()
    for sx, sy in wind_directions(until_s):
        w = np.stack([-sx * c.wind_n, -sy * c.wind_n, (mass + c.payload_kg) * g, np.zeros_like(mass),
                      -c.com_offset_m * c.payload_kg * g], axis=1)  # fmt: skip
        f0 = np.einsum("nij,nj->ni", pinv, w)
        flat = np.abs(null) < 1e-12
        safe = np.where(flat, 1.0, null)
        a, b = (-f0 - tol) / safe, (upper - f0 + tol) / safe
        lo = np.where(flat, -np.inf, np.minimum(a, b)).max(axis=1)
        hi = np.where(flat, np.inf, np.maximum(a, b)).min(axis=1)
        fixed_ok = np.where(flat, (f0 >= -tol) & (f0 <= upper + tol), True).all(axis=1)
        inside &= fixed_ok & (lo <= hi)
    return inside


def rejected_wind(
    conds: Any, nominal: HexarotorParams | None = None, until_s: float = math.inf, rotor: int | None = None
) -> Array:
    """(N,) the largest eq. 41 amplitude (N per axis) each airframe of ``conds`` rejects at a level hover, with
    its own payload and fault (its ``wind_n`` ignored), for a flight ending at ``until_s`` s; 0 where it cannot
    hover even without wind. Bisection on all airframes at once, to 1e-6 of the 1 kN bracket."""
    from dataclasses import replace

    n = len(conds)
    low, high = np.zeros(n), np.full(n, 1e3)
    holds0 = envelope(replace(conds, wind_n=low), nominal, until_s, rotor)
    for _ in range(30):
        mid = 0.5 * (low + high)
        ok = envelope(replace(conds, wind_n=mid), nominal, until_s, rotor)
        low, high = np.where(ok, mid, low), np.where(ok, high, mid)
    return np.where(holds0, low, 0.0)


def drift_envelope(
    conds: Any,
    duration_s: float,
    start_s: float,
    radius_m: float,
    nominal: HexarotorParams | None = None,
    rotor: int | None = None,
) -> NDArray[np.bool_]:
    """(N,) whether each airframe of ``conds`` can stay within ``radius_m`` of its set point over a flight of
    ``duration_s`` s whose wind starts at ``start_s`` s: inside the level-hover :func:`envelope`, or pushing
    straight against the wind with all the lateral force it has (:func:`rejected_wind`) from the wind's start,
    at rest at the set point, it drifts less than ``radius_m`` before the flight (or the wind's first direction,
    at pi s) ends. The unrejected force ``sqrt(2) (A - A_max)`` on the mass ``m + m_p`` drifts it
    ``dF T^2 / (2 (m + m_p))`` in ``T`` s. An airframe that cannot hover even without wind (weight, or an
    offset payload's torque) is outside."""
    nominal = HexarotorParams() if nominal is None else nominal
    inside = envelope(conds, nominal, duration_s, rotor)
    t = max(0.0, min(duration_s, math.pi) - start_s)
    a_max = rejected_wind(conds, nominal, duration_s, rotor)
    hover = envelope(replace_wind(conds, 0.0), nominal, duration_s, rotor)
    excess = math.sqrt(2.0) * np.maximum(conds.wind_n - a_max, 0.0)
    mass = nominal.mass * conds.mass_factor + conds.payload_kg
    return inside | (hover & (excess * t * t / (2.0 * mass) < radius_m))


def replace_wind(conds: Any, wind_n: float) -> Any:
    """``conds`` with every airframe's wind amplitude set to ``wind_n`` (N per axis)."""
    from dataclasses import replace

    return replace(conds, wind_n=np.full(len(conds), float(wind_n)))


def envelope_mesh(
    grid: Any,
    points: int = 61,
    nominal: HexarotorParams | None = None,
    until_s: float = math.inf,
    drift: tuple[float, float] | None = None,
) -> tuple[Array, Array, Array]:
    """The envelope over a ``points x points`` mesh of ``grid``'s axes (their units): ``(xs, ys, share)`` with
    ``share[iy, ix]`` the fraction of rotors whose fault the airframe survives (a fault grid), else 1 inside the
    envelope and 0 outside. The 0.5 contour is the boundary drawn on the maps. ``drift=(start_s, radius_m)``:
    the same for :func:`drift_envelope` of a flight ending at ``until_s``."""
    from hexa_gym.evaluation.robustness.grids import check_grid, conditions

    g = check_grid(grid)
    nominal = HexarotorParams() if nominal is None else nominal
    xs = np.linspace(g.x.low, g.x.high, points)
    ys = np.linspace(g.y.low, g.y.high, points)
    X, Y = np.meshgrid(xs, ys)
    conds = conditions(g, X.ravel(), Y.ravel(), n_rotors=nominal.n_rotors)
    rotors = range(nominal.n_rotors) if g.fault else [None]
    if drift is None:
        share = np.mean([envelope(conds, nominal, until_s, r) for r in rotors], axis=0)
    else:
        share = np.mean([drift_envelope(conds, until_s, *drift, nominal, r) for r in rotors], axis=0)
    return xs, ys, share.reshape(X.shape)
