"""Dryden turbulence plus mean wind as drag on every vehicle: the batched :class:`~hexa_gym.wrappers.DrydenWind`.

A shell over :class:`~hexa_gym.disturbances.wind.DrydenWindModel`, the single-env wrapper's disturbance: the
filters of all vehicles step as one array, and vehicle ``i`` reads its standard normals from its own stream of
this wrapper, in blocks (:class:`~hexa_gym.disturbances.wind.VehicleNormals`), in the order a single env draws
them, so vehicle ``i`` of ``reset(seed=s)`` gets the gusts of a single env reset with ``seed=s + i``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import VectorEnv
from numpy.typing import ArrayLike, NDArray

from hexa_gym.disturbances.airframe import AREA_RULE, airframe_default
from hexa_gym.disturbances.wind import DrydenWindModel, TrueVelocity
from hexa_gym.protocol import has_member
from hexa_gym.wrappers.base import airframe_mass
from hexa_gym.wrappers.vector.base import Array, VectorModelWrapper

_DEFAULT = DrydenWindModel()


class VectorDrydenWind(VectorModelWrapper):
    """Dryden turbulence plus mean wind as drag on every vehicle (the batched :class:`~hexa_gym.wrappers.DrydenWind`;
    the same arguments, defaults and checks). ``gust_uvw`` (N, 3) and ``wind_world`` (N, 3), m/s, are reported.
    Where the env offers ``true_velocity``, it is read instead of the whole ``true_state``."""

    def __init__(
        self,
        env: VectorEnv,
        w20: float = _DEFAULT.w20,
        altitude: float = _DEFAULT.altitude,
        direction_deg: float = _DEFAULT.direction_deg,
        include_mean_wind: bool = _DEFAULT.include_mean_wind,
        airspeed: float | None = None,
        drag_coefficients: ArrayLike = DrydenWindModel.drag_coefficients,
        area: ArrayLike | None = None,
        air_density: float = _DEFAULT.air_density,
        relative_to_body: bool = _DEFAULT.relative_to_body,
        source: str | None = None,
    ) -> None:
        if area is None:  # as the single-env wrapper: scaled to a far lighter or heavier airframe, with a warning
            area = airframe_default(
                "VectorDrydenWind", "area", DrydenWindModel.area, airframe_mass(env), 2 / 3, AREA_RULE
            )
        model = DrydenWindModel(
            w20, altitude, direction_deg, include_mean_wind, airspeed, drag_coefficients, area, air_density,
            relative_to_body,
        )  # fmt: skip
        super().__init__(env, model, source)
        self._fast_velocity = has_member(self.base, "true_velocity")

    def _seed_streams(self, seed: int | list[int | None] | None, ids: NDArray[np.intp]) -> NDArray[np.intp]:
        reseeded = super()._seed_streams(seed, ids)
        self.state.normals.discard(reseeded)  # rows drawn from the old streams
        return reseeded

    def times(self) -> Array:
        # a vehicle whose next step is its autoreset draws nothing (as a single env that is reset instead)
        return np.where(self.pending, np.nan, np.asarray(self.base.sim_time, dtype=float))

    def read_state(self) -> Any:
        if not self._fast_velocity:
            return super().read_state()
        return TrueVelocity(np.asarray(self.base.true_velocity))

    @property
    def gust_uvw(self) -> Array:
        """The latest gust of each vehicle in the (u, v, w) axes, m/s, (N, 3)."""
        return self.state.gust_uvw

    @property
    def wind_world(self) -> Array:
        """The latest wind of each vehicle in world axes, m/s, (N, 3)."""
        return self.state.wind_world

    def detail(self) -> dict[str, Array]:
        return {"wind_world": self.state.wind_world.copy(), "gust_uvw": self.state.gust_uvw.copy()}
