"""Dryden turbulence plus mean wind as drag, as a wrapper: a shell over
:class:`hexa_gym.disturbances.wind.DrydenWindModel` (the spectra, the drag model, the arguments and their
checks; see there). The white noise comes only from the wrapper's own generator (5 standard normals per step)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
from numpy.typing import ArrayLike

from hexa_gym.disturbances.airframe import AREA_RULE, airframe_default
from hexa_gym.disturbances.wind import DrydenState, DrydenWindModel, TrueVelocity
from hexa_gym.protocol import has_member
from hexa_gym.wrappers.base import Array, ModelWrapper, airframe_mass

_DEFAULT = DrydenWindModel()


class DrydenWind(ModelWrapper, gym.utils.RecordConstructorArgs):
    """Dryden turbulence plus mean wind, applied as an aerodynamic drag force (:mod:`hexa_gym.disturbances.wind`).

    Parameters
    ----------
    env:
        An env with ``sim_time`` and ``set_external_wrench`` (plus ``true_state`` when
        ``relative_to_body``), see :mod:`hexa_gym.protocol`.
    w20:
        Mean wind speed at 20 ft, m/s, in [0, 100] (0: calm). Default 15 kt = 7.72 m/s, the
        spec's "light" turbulence (30 kt moderate, 45 kt severe).
    altitude:
        Altitude at which the turbulence is evaluated, m (default 2 m, the paper's hover
        height; below 10 ft the 10 ft model is used).
    direction_deg:
        Direction the mean wind blows towards, deg from world x, counter-clockwise.
    include_mean_wind:
        Add the mean wind to the gusts (default True); False gives turbulence only.
    airspeed:
        ``V`` of the shaping filters, m/s (>= 0); default the mean wind speed at ``altitude``.
    drag_coefficients:
        ``Cd`` per world axis, shape (3,), in [0, 10]. **Default: hexa_gym's 2.1 kg airframe**.
    area:
        Projected areas ``(A_x, A_y, A_z)`` in m^2 normal to world x, y, z, shape (3,), in
        [0, 100]. **Default: hexa_gym's 2.1 kg airframe's** (0.04, 0.04, 0.09) m^2; give your airframe's.
        If the env's ``true_params.mass`` is more than 3 x off 2.1 kg, the default is scaled by
        ``(mass / 2.1)^(2/3)`` (a similar airframe's areas) and a warning says so
        (:func:`~hexa_gym.disturbances.airframe.airframe_default`).
    air_density:
        ``rho``, kg/m^3, in (0, 10].
    relative_to_body:
        Use ``wind - body velocity`` as the relative air velocity (default True); False uses
        the wind alone (and needs no ``true_state``).
    source:
        Name of this wrapper's external-wrench source (default ``"DrydenWind"``).

    ``info["disturbance"]["sources"][source]["wind_world"]`` is the wind velocity (m/s, world
    frame) of the step and ``"gust_uvw"`` the turbulence in the (u, v, w) axes. The gusts come
    from this wrapper's own random stream (:attr:`rng`).

    Example
    -------
    >>> import gymnasium as gym, hexa_gym
    >>> from hexa_gym.wrappers import DrydenWind
    >>> from hexa_gym.disturbances.turbulence import KNOT
    >>> env = DrydenWind(gym.make("TiltedHexarotor-v0"), w20=30 * KNOT)  # moderate: 30 kt at 20 ft
    >>> obs, info = env.reset(seed=3)     # the same seed gives the same gusts
    >>> small = DrydenWind(gym.make("TiltedHexarotor-v0"), area=(0.0015, 0.0015, 0.004))  # a 27 g quadrotor's areas
    """

    def __init__(
        self,
        env: gym.Env,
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
        gym.utils.RecordConstructorArgs.__init__(
            self, w20=w20, altitude=altitude, direction_deg=direction_deg,
            include_mean_wind=include_mean_wind, airspeed=airspeed, drag_coefficients=drag_coefficients,
            area=area, air_density=air_density, relative_to_body=relative_to_body, source=source,
        )  # fmt: skip
        if area is None:
            area = airframe_default("DrydenWind", "area", DrydenWindModel.area, airframe_mass(env), 2 / 3, AREA_RULE)
        model = DrydenWindModel(
            w20, altitude, direction_deg, include_mean_wind, airspeed, drag_coefficients, area, air_density,
            relative_to_body,
        )  # fmt: skip
        ModelWrapper.__init__(self, env, model, source)
        self._fast_velocity = has_member(self.base, "true_velocity")

    def read_state(self) -> Any:
        # where the env offers true_velocity, the drag reads it instead of the whole true_state (as the vector twin);
        # before the first reset nothing is read (the wrench is zero, and the env itself refuses the step)
        if not self._fast_velocity:
            return super().read_state()
        return TrueVelocity(self.base.true_velocity) if self._ready else None

    @property
    def area(self) -> Array:
        """Projected areas (A_x, A_y, A_z) used, m^2."""
        return self.model.area.copy()

    @property
    def sigma(self) -> Array:
        """Specified gust intensities (u, v, w), m/s."""
        return self.model.spec_values["sigma"]

    @property
    def spec_values(self) -> dict[str, Any]:
        """:func:`~hexa_gym.disturbances.turbulence.dryden_low_altitude`'s intensities, length scales, mean wind."""
        return self.model.spec_values

    def init_state(self) -> DrydenState:
        # a reset without a seed goes on with the stream, so with the block of normals drawn from it
        return self.model.init(self.rng, normals=None if self.state is None else self.state.normals)

    def reset_detail(self) -> dict[str, Any]:
        return {"wind_world": self.state.wind_world.copy(), "gust_uvw": self.state.gust_uvw.copy()}
