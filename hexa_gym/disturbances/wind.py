"""Dryden turbulence plus mean wind, felt as aerodynamic drag: the ``DrydenWind`` disturbance.

Turbulence: the MIL-F-8785C low-altitude spectra and the exact-discretised gust process of
:mod:`hexa_gym.disturbances.turbulence` (:class:`~hexa_gym.disturbances.turbulence.DrydenGust`), driven by 5
standard normals per vehicle and step drawn from the wrapper's own stream.

Drag: per world axis ``i``, ``F_i = 0.5 rho Cd_i A_i |v_rel,i| v_rel,i`` with ``v_rel = wind - body velocity``
(m/s). ``rho`` defaults to :data:`AIR_DENSITY` (1.225 kg/m^3, sea level ISA). **The default drag coefficients
and areas belong to hexa_gym's 2.1 kg hexarotor** (:data:`DEFAULT_DRAG_COEFFICIENTS`, :data:`DEFAULT_AREA_M2`):
``Cd`` = (1.0, 1.0, 1.2) (bluff body sideways, flat plate normal to the flow vertically) and ``A`` = (0.04, 0.04,
0.09) m^2 (its frame with 0.215 m arms projected on the planes normal to x, y and z, rotor disks excluded),
engineering estimates, not measurements. Give ``area`` (and ``drag_coefficients``) for any other airframe: on a
27 g Crazyflie (about 0.0015 m^2 sideways) the defaults would give a force many times its weight. The force acts
at the centre of mass (no torque), and the attitude is taken as near level.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexa_gym.disturbances.base import Array, Step, is_scalar, set_fields, zero_wrench
from hexa_gym.disturbances.turbulence import GUST_STATES, KNOT, DrydenGust, dryden_low_altitude
from hexa_gym.validation import as_real, check_flag, check_range, check_vector3

if TYPE_CHECKING:
    from hexa_gym.protocol import State

AIR_DENSITY = 1.225
"""Sea-level air density, kg/m^3."""
DEFAULT_DRAG_COEFFICIENTS = (1.0, 1.0, 1.2)
"""``Cd`` per world axis of hexa_gym's 2.1 kg hexarotor (estimates; see the module doc)."""
DEFAULT_AREA_M2 = (0.04, 0.04, 0.09)
"""Projected areas (A_x, A_y, A_z) in m^2 of hexa_gym's 2.1 kg hexarotor (estimates; see the module doc)."""
NORMALS_BLOCK = 64
"""Rows of standard normals drawn at once from a vehicle's stream by :class:`VehicleNormals`."""


def drag_gain(drag_coefficients: Array, areas_m2: Array, air_density: float = AIR_DENSITY) -> Array:
    """``0.5 rho Cd A`` per axis, N s^2/m^2: the drag is this times ``|v| v``."""
    return 0.5 * air_density * drag_coefficients * areas_m2


def drag_force(v_rel: Array, drag_coefficients: Array, areas_m2: Array, air_density: float = AIR_DENSITY) -> Array:
    """Per-axis quadratic drag ``0.5 rho Cd A |v| v`` in N for a relative air velocity in m/s."""
    return drag_gain(drag_coefficients, areas_m2, air_density) * np.abs(v_rel) * v_rel


class VehicleNormals:
    """Standard normals for N vehicles, each read from its own generator in stream order, drawn in blocks.

    ``take(ids, rng)`` returns the next ``width`` normals of each vehicle in ``ids``, shape (len(ids), width):
    exactly the values ``rng(i).standard_normal(width)`` would give call after call (numpy fills an array of
    normals one after another from the bit generator, so a block of ``block`` rows is ``block`` such calls).
    Only the generator's position differs: it runs up to ``block - 1`` rows ahead, so nothing else may draw from
    these generators. :meth:`discard` drops the rows left of vehicles whose generator was replaced (a seed).
    """

    def __init__(self, num_envs: int, width: int, block: int = NORMALS_BLOCK) -> None:
        self._rows = np.empty((num_envs, block, width))
        self._next = np.full(num_envs, block)  # next row per vehicle; == block: empty
        self._block, self._width = block, width
        self._all = np.arange(num_envs)

    def discard(self, ids: NDArray[np.intp]) -> None:
        self._next[ids] = self._block

    def take(self, ids: NDArray[np.intp] | slice, rng: Callable[[int], np.random.Generator]) -> Array:
        """The next ``width`` normals of the vehicles ``ids`` (indices, or ``slice(None)``: all), (len, width)."""
        empty = self._next[ids] >= self._block
        if empty.any():
            refill = self._all[ids][empty]
            for i in refill.tolist():
                self._rows[i] = rng(i).standard_normal((self._block, self._width))
            self._next[refill] = 0
        k = self._next[ids].copy()  # a slice gives a view
        self._next[ids] += 1
        return self._rows[self._all[ids], k]


class StreamNormals:
    """One vehicle's :class:`VehicleNormals`: the standard normals of one generator, ``width`` per row, drawn
    ``block`` rows at a time.

    ``take(rng)`` returns the next row: exactly what ``rng.standard_normal(width)`` would give call after call, so
    nothing else may draw from ``rng`` meanwhile. A different generator (a reseed) drops the rows left of the old
    one. ``transform``, an elementwise function of an array of rows (a sensor's offsets, say), is applied to each
    block as it is drawn, so ``take`` returns the transformed rows.
    """

    def __init__(self, width: int, transform: Callable[[Array], Array] | None = None, block: int = NORMALS_BLOCK):
        self._width, self._block, self._transform = width, block, transform
        self._rng: np.random.Generator | None = None  # the generator the rows came from (kept: `is` tells a reseed)
        self._rows = np.empty((0, width))
        self._next = 0

    def take(self, rng: np.random.Generator) -> Array:
        """The next row, (width,) (a view of the block: copy it to keep it)."""
        k = self._next
        if k == len(self._rows) or rng is not self._rng:
            rows = rng.standard_normal((self._block, self._width))
            self._rows = rows if self._transform is None else self._transform(rows)
            self._rng, k = rng, 0
        self._next = k + 1
        return self._rows[k]


class TrueVelocity(NamedTuple):
    """All :meth:`DrydenWindModel.step` reads of a true state: its ``velocity`` (m/s, world; (3,), or (N, 3) for N
    vehicles). A shell builds it from an env's ``true_velocity`` instead of asking for the whole ``true_state``."""

    velocity: Array


@dataclass
class DrydenState:
    """The gust filters of one vehicle (shapes below) or of n (a leading axis of n)."""

    x: Array
    """Filter states, (5,)."""
    t_last: Any
    """Time of the latest step, s (NaN: none since the reset)."""
    gust_uvw: Array
    """Gust in the (u, v, w) axes, m/s, (3,)."""
    wind_world: Array
    """Mean wind plus gust in world axes, m/s, (3,)."""
    rng: Any
    """The generator (one vehicle), or ``rng(i)`` giving vehicle i's (n vehicles)."""
    normals: VehicleNormals | StreamNormals | None = None
    """The block reader of the normals: the vehicles' (n vehicles), or the generator's (one vehicle)."""


@dataclass(frozen=True)
class DrydenWindModel:
    """Dryden turbulence plus mean wind as drag (see the module doc): arguments, defaults and checks.

    ``w20``: mean wind speed at 20 ft, m/s, in [0, 100] (default 15 kt = 7.72 m/s, the spec's light turbulence;
    30 kt moderate, 45 kt severe). ``altitude``: m (default 2 m; below 10 ft the 10 ft model is used).
    ``direction_deg``: direction the mean wind blows towards, deg from world x, counter-clockwise.
    ``include_mean_wind``: add the mean wind to the gusts (default True). ``airspeed``: ``V`` of the shaping
    filters, m/s (>= 0; default the mean wind speed at ``altitude``). ``drag_coefficients`` (3,) in [0, 10] and
    ``area`` (3,) m^2 in [0, 100] (default hexa_gym's 2.1 kg airframe's). ``air_density``: kg/m^3 in (0, 10].
    ``relative_to_body``: drag of ``wind - body velocity`` (default True; False: of the wind alone, no state).
    """

    w20: float = 15.0 * KNOT
    altitude: float = 2.0
    direction_deg: float = 0.0
    include_mean_wind: bool = True
    airspeed: float | None = None
    drag_coefficients: ArrayLike = DEFAULT_DRAG_COEFFICIENTS
    area: ArrayLike = DEFAULT_AREA_M2
    air_density: float = AIR_DENSITY
    relative_to_body: bool = True
    name: ClassVar[str] = "DrydenWind"
    spec_values: dict[str, Any] = field(init=False, repr=False, compare=False)
    gust: DrydenGust = field(init=False, repr=False, compare=False)
    axes: Array = field(init=False, repr=False, compare=False)
    mean_world: Array = field(init=False, repr=False, compare=False)
    drag: Array = field(init=False, repr=False, compare=False)
    """:func:`drag_gain` of the airframe, N s^2/m^2 per world axis."""

    def __post_init__(self) -> None:
        spec = dryden_low_altitude(self.altitude, self.w20)
        direction = as_real("direction_deg", self.direction_deg, "deg")
        if not math.isfinite(direction):
            raise ValueError(f"direction_deg must be a finite number of degrees, got {self.direction_deg!r}")
        with_mean = check_flag("include_mean_wind", self.include_mean_wind)
        relative = check_flag("relative_to_body", self.relative_to_body)
        v = check_range("airspeed", spec["mean_wind"] if self.airspeed is None else self.airspeed, 0.0, 1e6, "m/s")
        cd = check_vector3("drag_coefficients", self.drag_coefficients, "1")
        area = check_vector3("area", self.area, "m^2")
        if np.any(cd < 0) or np.any(cd > 10.0):
            raise ValueError(f"drag_coefficients must be in [0, 10], got {cd.tolist()}")
        if np.any(area < 0) or np.any(area > 100.0):
            raise ValueError(f"area must be in [0, 100] m^2 per axis, got {area.tolist()}")
        rho = check_range("air_density", self.air_density, 0.0, 10.0, "kg/m^3", low_open=True)
        psi = math.radians(direction)
        # columns: u (along the mean wind), v (horizontal, to its left), w (up), in world axes
        axes = np.array([[math.cos(psi), -math.sin(psi), 0.0], [math.sin(psi), math.cos(psi), 0.0], [0, 0, 1.0]])
        mean = spec["mean_wind"] if with_mean else 0.0
        set_fields(
            self, direction_deg=direction, include_mean_wind=with_mean, relative_to_body=relative, airspeed=v,
            drag_coefficients=cd, area=area, air_density=rho, spec_values=spec,
            gust=DrydenGust(spec["sigma"], spec["length"], v), axes=axes, mean_world=axes @ np.array([mean, 0.0, 0.0]),
            drag=drag_gain(cd, area, rho),
        )  # fmt: skip

    @property
    def uses_state(self) -> bool:
        """True when the drag is of ``wind - body velocity`` (the true velocity is needed)."""
        return bool(self.relative_to_body)

    def init(self, rng: Any, n: int | None = None, normals: StreamNormals | None = None) -> DrydenState:
        """Stationary gusts drawn from ``rng`` (5 normals per vehicle), the mean wind added. One vehicle reads its
        normals a block at a time: ``normals``, the reader of the episode before, goes on with the block that it drew
        from ``rng`` (a reset that keeps the stream; a new generator drops it), else a new reader starts."""
        if n is None:
            normals = StreamNormals(GUST_STATES) if normals is None else normals
            x = self.gust.initial_state(normals.take(rng))
            uvw = self.gust.gust(x)
            return DrydenState(x, math.nan, uvw, self.mean_world + self.axes.dot(uvw), rng, normals)
        state = DrydenState(np.zeros((n, GUST_STATES)), np.full(n, np.nan), np.zeros((n, 3)), np.zeros((n, 3)), rng)
        state.normals = VehicleNormals(n, GUST_STATES)
        return self.reset(state, np.arange(n))

    def reset(self, state: DrydenState, ids: NDArray[np.intp]) -> DrydenState:
        """New stationary gusts for the vehicles ``ids`` of a batched state (their own streams)."""
        if len(ids):
            state.x[ids] = self.gust.initial_state(state.normals.take(ids, state.rng))  # type: ignore[union-attr]
            state.gust_uvw[ids] = self.gust.gust(state.x[ids])
            state.wind_world[ids] = self.mean_world + state.gust_uvw[ids].dot(self.axes.T)
        state.t_last[ids] = np.nan
        return state

    def step(self, state: DrydenState, t: ArrayLike, true_state: State | None) -> Step:
        """Advance the gusts to ``t`` (the first step after a reset holds the reset draw; a vehicle whose time is
        NaN holds its gust and draws nothing) and return the drag."""
        scalar = is_scalar(t)
        if scalar:
            if t > state.t_last:  # NaN compares False
                gust = self.gust
                normals = state.normals.take(state.rng)  # type: ignore[union-attr,call-arg]
                state.x = gust.advance(state.x, t - state.t_last, normals)
                state.gust_uvw = gust.gust(state.x)
                state.wind_world = self.mean_world + self.axes.dot(state.gust_uvw)
            state.t_last = t
        else:
            t = np.asarray(t, dtype=float)
            go = t > state.t_last
            ids: NDArray[np.intp] | slice = slice(None) if go.all() else np.flatnonzero(go)
            dt = t[ids] - state.t_last[ids]
            if len(dt):
                normals = state.normals.take(ids, state.rng)  # type: ignore[union-attr]
                x = state.x[ids]
                if dt.min() == dt.max():  # the same step for all, unless autoresets desynchronised the vehicles
                    x = self.gust.advance(x, float(dt[0]), normals)
                else:
                    for d in np.unique(dt).tolist():
                        rows = dt == d
                        x[rows] = self.gust.advance(x[rows], d, normals[rows])
                state.x[ids] = x
                state.gust_uvw[ids] = self.gust.gust(x)
            state.t_last = t
            state.wind_world = self.mean_world + state.gust_uvw.dot(self.axes.T)
        detail = {"wind_world": state.wind_world.copy(), "gust_uvw": state.gust_uvw.copy()}
        v_rel = state.wind_world - true_state.velocity if self.relative_to_body else state.wind_world  # type: ignore[union-attr]
        force = self.drag * np.abs(v_rel) * v_rel  # drag_force, its gain computed once
        return state, force, zero_wrench(t), detail
