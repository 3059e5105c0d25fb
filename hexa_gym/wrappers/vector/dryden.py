"""Dryden turbulence plus mean wind as drag on every vehicle: the batched :class:`~hexa_gym.wrappers.DrydenWind`.

The filters of all vehicles step as one array (:class:`~hexa_gym.disturbances.turbulence.DrydenGust`'s kernel, the one
the single-env wrapper calls). The white noise stays per vehicle: vehicle ``i`` reads its standard normals from
its own stream of this wrapper, in blocks (:class:`VehicleNormals`), in the order a single env draws them.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from gymnasium.vector import VectorEnv
from numpy.typing import ArrayLike, NDArray

from hexa_gym.disturbances.turbulence import GUST_STATES, KNOT, DrydenGust
from hexa_gym.protocol import has_member
from hexa_gym.validation import check_flag
from hexa_gym.wrappers.dryden import AIR_DENSITY, DEFAULT_DRAG_COEFFICIENTS, drag_force, dryden_setup
from hexa_gym.wrappers.vector.base import Array, VectorDisturbance

NORMALS_BLOCK = 64
"""Rows of ``width`` standard normals drawn at once from a vehicle's stream by :class:`VehicleNormals`."""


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


class VectorDrydenWind(VectorDisturbance):
    """Dryden turbulence plus mean wind as drag on every vehicle (the batched :class:`~hexa_gym.wrappers.DrydenWind`).

    Arguments are the single-env wrapper's (``area`` and ``drag_coefficients`` included; its defaults belong
    to hexa_gym's 2.1 kg airframe), checked by the same :func:`~hexa_gym.wrappers.dryden.dryden_setup`. One
    :class:`~hexa_gym.disturbances.turbulence.DrydenGust` steps the filter states of all vehicles, (N, 5), as one array;
    vehicle ``i`` draws its noise from its own stream of this wrapper, so vehicle ``i`` of ``reset(seed=s)``
    gets the gusts of a single env reset with ``seed=s + i``. The drag is array code too. ``gust_uvw`` (N, 3)
    and ``wind_world`` (N, 3) are the latest gust (u, v, w axes) and wind (world), m/s.
    """

    twin = "DrydenWind"

    def __init__(
        self,
        env: VectorEnv,
        w20: float = 15.0 * KNOT,
        altitude: float = 2.0,
        direction_deg: float = 0.0,
        include_mean_wind: bool = True,
        airspeed: float | None = None,
        drag_coefficients: ArrayLike = DEFAULT_DRAG_COEFFICIENTS,
        area: ArrayLike | None = None,
        air_density: float = AIR_DENSITY,
        relative_to_body: bool = True,
        source: str | None = None,
        areas_m2: ArrayLike | None = None,
    ) -> None:
        self._relative = check_flag("relative_to_body", relative_to_body)
        self.requires = ("sim_time", "set_external_wrench") + (("true_state",) if self._relative else ())
        super().__init__(env, source)
        setup = dryden_setup(
            w20, altitude, direction_deg, include_mean_wind, airspeed, drag_coefficients, area, air_density, areas_m2
        )
        self.setup = setup
        self._fast_velocity = has_member(self.base, "true_velocity")
        N = len(self.pending)
        spec = setup.spec_values
        self.filter = DrydenGust(spec["sigma"], spec["length"], setup.airspeed)
        self._normals = VehicleNormals(N, GUST_STATES)
        self._x = np.zeros((N, GUST_STATES))  # filter states
        self.gust_uvw = np.zeros((N, 3))
        self.wind_world = np.tile(setup.mean_world, (N, 1))
        self._t_last = np.full(N, np.nan)  # NaN: no step since the vehicle's reset

    def _seed_streams(self, seed: int | list[int | None] | None, ids: NDArray[np.intp]) -> NDArray[np.intp]:
        reseeded = super()._seed_streams(seed, ids)
        self._normals.discard(reseeded)
        return reseeded

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        if len(ids):
            self._x[ids] = self.filter.initial_state(self._normals.take(ids, self.rng))
            self.gust_uvw[ids] = self.filter.gust(self._x[ids])
            self.wind_world[ids] = self._wind(self.gust_uvw[ids])
        self._t_last[ids] = np.nan

    def apply(self) -> None:
        base = self.base
        t = np.asarray(base.sim_time, dtype=float)
        # NaN compares False: the first step after a reset holds the reset draw; a vehicle whose next step is
        # its autoreset draws nothing (as a single env that is reset instead of stepped)
        go = (t > self._t_last) & ~self.pending
        ids: NDArray[np.intp] | slice = slice(None) if go.all() else np.flatnonzero(go)
        dt = t[ids] - self._t_last[ids]
        if len(dt):
            normals = self._normals.take(ids, self.rng)
            x = self._x[ids]
            if dt.min() == dt.max():  # the same step for all, unless autoresets desynchronised the vehicles
                x = self.filter.advance(x, float(dt[0]), normals)
            else:
                for d in np.unique(dt).tolist():
                    rows = dt == d
                    x[rows] = self.filter.advance(x[rows], d, normals[rows])
            self._x[ids] = x
            self.gust_uvw[ids] = self.filter.gust(x)
        self._t_last = t
        s = self.setup
        self.wind_world = self._wind(self.gust_uvw)
        v_rel: Array = self.wind_world - self._velocity() if self._relative else self.wind_world
        self.set_wrench(drag_force(v_rel, s.drag_coefficients, s.area, s.air_density))

    def _velocity(self) -> Array:
        """The true velocities, (N, 3) m/s: the layer's ``true_velocity`` if it has one, else ``true_state``'s."""
        if self._fast_velocity:
            return np.asarray(self.base.true_velocity)
        return np.asarray(self.base.true_state.velocity)

    def detail(self) -> dict[str, Array]:
        return {"wind_world": self.wind_world.copy(), "gust_uvw": self.gust_uvw.copy()}

    def _wind(self, gust_uvw: Array) -> Array:
        """The wind in world axes, m/s, (k, 3), of gusts (k, 3): the mean wind plus the gust."""
        return self.setup.mean_world + gust_uvw @ self.setup.axes.T
