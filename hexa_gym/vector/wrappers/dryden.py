"""Dryden turbulence plus mean wind as drag on every vehicle: the batched :class:`~hexa_gym.wrappers.DrydenWind`."""

from __future__ import annotations

import numpy as np
from gymnasium.vector import VectorEnv
from numpy.typing import ArrayLike, NDArray

from hexa_gym.vector.wrappers.base import Array, VectorDisturbance
from hexa_gym.wrappers.dryden import (
    AIR_DENSITY,
    DEFAULT_DRAG_COEFFICIENTS,
    KNOT,
    DrydenGust,
    drag_force,
    dryden_setup,
)


class VectorDrydenWind(VectorDisturbance):
    """Dryden turbulence plus mean wind as drag on every vehicle (the batched :class:`~hexa_gym.wrappers.DrydenWind`).

    Arguments are the single-env wrapper's (``area`` and ``drag_coefficients`` included; its defaults belong
    to hexa_gym's 2.1 kg airframe), checked by the same :func:`~hexa_gym.wrappers.dryden.dryden_setup`. Each
    vehicle has its own :class:`~hexa_gym.wrappers.dryden.DrydenGust` filter, drawn and driven from its own
    stream of this wrapper, so vehicle ``i`` of ``reset(seed=s)`` gets the gusts of a single env reset with
    ``seed=s + i``. The filters step in a Python loop over vehicles (the price of reusing the single-env filter
    unchanged); the drag is array code. ``gust_uvw`` (N, 3) and ``wind_world`` (N, 3) are the latest gust
    (u, v, w axes) and wind (world), m/s.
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
        if not isinstance(relative_to_body, bool | np.bool_):
            raise TypeError(f"relative_to_body must be True or False, got {relative_to_body!r}")
        super().__init__(env, source)
        setup = dryden_setup(
            w20, altitude, direction_deg, include_mean_wind, airspeed, drag_coefficients, area, air_density, areas_m2
        )
        self.setup = setup
        N = self.env.unwrapped.num_envs
        spec = setup.spec_values
        self._gusts = [DrydenGust(spec["sigma"], spec["length"], setup.airspeed) for _ in range(N)]
        self._relative = bool(relative_to_body)
        self.gust_uvw = np.zeros((N, 3))
        self.wind_world = np.tile(setup.mean_world, (N, 1))
        self._t_last = np.full(N, np.nan)  # NaN: no step since the vehicle's reset

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        for i in ids.tolist():
            self.gust_uvw[i] = self._gusts[i].reset(self.rng(i))
        self._t_last[ids] = np.nan

    def apply(self) -> None:
        base = self.env.unwrapped
        t = np.asarray(base.sim_time, dtype=float)
        # NaN compares False: the first step after a reset holds the reset draw; a vehicle whose next step is
        # its autoreset draws nothing (as a single env that is reset instead of stepped)
        for i in np.flatnonzero((t > self._t_last) & ~self.pending).tolist():
            self.gust_uvw[i] = self._gusts[i].step(float(t[i] - self._t_last[i]), self.rng(i))
        self._t_last = t
        s = self.setup
        self.wind_world = s.mean_world + self.gust_uvw @ s.axes.T
        v_rel: Array = self.wind_world - base.true_state.velocity if self._relative else self.wind_world
        base.set_external_wrench(self.source, drag_force(v_rel, s.drag_coefficients, s.area, s.air_density))
