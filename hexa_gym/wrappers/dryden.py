"""Continuous Dryden turbulence (MIL-F-8785C, low-altitude form) and its drag force.

Turbulence model
----------------
The MIL-F-8785C low-altitude Dryden spectra, their shaping filters and the exact-discretised gust process
(:class:`~hexa_gym.disturbances.turbulence.DrydenGust`) live in :mod:`hexa_gym.disturbances.turbulence`; this module adds the mean wind,
the drag force and the wrapper. The white noise comes only from the wrapper's own generator (``rng``, 5 standard
normals per step; see :mod:`hexa_gym.wrappers.base`).

Drag model
----------
The force on the airframe, world frame, per axis ``i``:
``F_i = 0.5 rho Cd_i A_i |v_rel,i| v_rel,i`` with ``v_rel = wind - body velocity`` (m/s).
``rho`` defaults to :data:`AIR_DENSITY` (1.225 kg/m^3, sea level ISA). **The default drag coefficients and areas
belong to hexa_gym's 2.1 kg hexarotor** (:data:`DEFAULT_DRAG_COEFFICIENTS`,
:data:`DEFAULT_AREA_M2`): ``Cd`` = (1.0, 1.0, 1.2) (bluff body sideways, flat plate normal to
the flow vertically) and ``A`` = (0.04, 0.04, 0.09) m^2 (its frame with 0.215 m arms projected
on the planes normal to x, y and z, rotor disks excluded), engineering estimates, not
measurements. Pass ``area`` (and ``drag_coefficients``) for any other airframe: on a 27 g
Crazyflie (about 0.0015 m^2 sideways) the defaults would give a force many times its weight.
The force acts at the centre of mass (no torque), and the attitude is taken as near level.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike

from hexa_gym.disturbances.turbulence import KNOT, DrydenGust, dryden_low_altitude
from hexa_gym.protocol import State
from hexa_gym.validation import as_real, check_flag, check_range, check_vector3
from hexa_gym.wrappers.base import ZERO3, Array, WrenchWrapper

AIR_DENSITY = 1.225
"""Sea-level air density, kg/m^3."""
DEFAULT_DRAG_COEFFICIENTS = (1.0, 1.0, 1.2)
"""``Cd`` per world axis of hexa_gym's 2.1 kg hexarotor (estimates; see the module doc)."""
DEFAULT_AREA_M2 = (0.04, 0.04, 0.09)
"""Projected areas (A_x, A_y, A_z) in m^2 of hexa_gym's 2.1 kg hexarotor (estimates; see the module doc)."""


def drag_force(v_rel: Array, drag_coefficients: Array, areas_m2: Array, air_density: float = AIR_DENSITY) -> Array:
    """Per-axis quadratic drag ``0.5 rho Cd A |v| v`` in N for a relative air velocity in m/s."""
    return 0.5 * air_density * drag_coefficients * areas_m2 * np.abs(v_rel) * v_rel


@dataclass(frozen=True)
class DrydenSetup:
    """The checked settings of :class:`DrydenWind` (see :func:`dryden_setup`)."""

    spec_values: dict[str, Any]
    """:func:`dryden_low_altitude`'s intensities, length scales and mean wind."""
    airspeed: float
    """``V`` of the shaping filters, m/s."""
    drag_coefficients: Array
    """``Cd`` per world axis, (3,)."""
    area: Array
    """Projected areas (A_x, A_y, A_z), m^2."""
    air_density: float
    """``rho``, kg/m^3."""
    axes: Array
    """Columns: the u, v, w gust axes in world axes, (3, 3)."""
    mean_world: Array
    """Mean wind in world axes, m/s, (3,) (zero without the mean wind)."""


def dryden_setup(
    w20: Any = 15.0 * KNOT,
    altitude: Any = 2.0,
    direction_deg: Any = 0.0,
    include_mean_wind: Any = True,
    airspeed: Any = None,
    drag_coefficients: ArrayLike = DEFAULT_DRAG_COEFFICIENTS,
    area: ArrayLike | None = None,
    air_density: Any = AIR_DENSITY,
    areas_m2: ArrayLike | None = None,
) -> DrydenSetup:
    """Check :class:`DrydenWind`'s arguments (same names, units and defaults) and derive its settings.

    Every bad value raises a ``ValueError`` or ``TypeError`` naming the argument.
    """
    spec = dryden_low_altitude(altitude, w20)
    direction = as_real("direction_deg", direction_deg, "deg")
    if not math.isfinite(direction):
        raise ValueError(f"direction_deg must be a finite number of degrees, got {direction_deg!r}")
    with_mean = check_flag("include_mean_wind", include_mean_wind)
    v = check_range("airspeed", spec["mean_wind"] if airspeed is None else airspeed, 0.0, 1e6, "m/s")
    if area is not None and areas_m2 is not None:
        raise ValueError("give at most one of area and areas_m2 (its former name)")
    cd = check_vector3("drag_coefficients", drag_coefficients, "1")
    name = "areas_m2" if areas_m2 is not None else "area"
    area_m2 = check_vector3(name, DEFAULT_AREA_M2 if area is None and areas_m2 is None else (
        area if area is not None else areas_m2), "m^2")  # fmt: skip
    if np.any(cd < 0) or np.any(cd > 10.0):
        raise ValueError(f"drag_coefficients must be in [0, 10], got {cd.tolist()}")
    if np.any(area_m2 < 0) or np.any(area_m2 > 100.0):
        raise ValueError(f"{name} must be in [0, 100] m^2 per axis, got {area_m2.tolist()}")
    rho = check_range("air_density", air_density, 0.0, 10.0, "kg/m^3", low_open=True)
    psi = math.radians(direction)
    # columns: u (along the mean wind), v (horizontal, to its left), w (up), in world axes
    axes = np.array([[math.cos(psi), -math.sin(psi), 0.0], [math.sin(psi), math.cos(psi), 0.0], [0, 0, 1.0]])
    mean = spec["mean_wind"] if with_mean else 0.0
    return DrydenSetup(spec, v, cd, area_m2, rho, axes, axes @ np.array([mean, 0.0, 0.0]))


class DrydenWind(WrenchWrapper, gym.utils.RecordConstructorArgs):
    """Dryden turbulence plus mean wind, applied as an aerodynamic drag force (see module doc).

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
        ``Cd`` per world axis, shape (3,), in [0, 10]. **Default: hexa_gym's 2.1 kg airframe**
        (:data:`DEFAULT_DRAG_COEFFICIENTS`).
    area:
        Projected areas ``(A_x, A_y, A_z)`` in m^2 normal to world x, y, z, shape (3,), in
        [0, 100]. **Default: hexa_gym's 2.1 kg airframe** (:data:`DEFAULT_AREA_M2`); give your
        airframe's.
    air_density:
        ``rho``, kg/m^3, in (0, 10].
    relative_to_body:
        Use ``wind - body velocity`` as the relative air velocity (default True); False uses
        the wind alone (and needs no ``true_state``).
    source:
        Name of this wrapper's external-wrench source (default ``"DrydenWind"``).
    areas_m2:
        Former name of ``area`` (kept for existing code); give at most one of the two.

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
        gym.utils.RecordConstructorArgs.__init__(
            self, w20=w20, altitude=altitude, direction_deg=direction_deg,
            include_mean_wind=include_mean_wind, airspeed=airspeed, drag_coefficients=drag_coefficients,
            area=area, air_density=air_density, relative_to_body=relative_to_body, source=source,
            areas_m2=areas_m2,
        )  # fmt: skip
        self._relative = check_flag("relative_to_body", relative_to_body)
        needs = ("sim_time", "set_external_wrench") + (("true_state",) if self._relative else ())
        WrenchWrapper.__init__(self, env, source, requires=needs)
        self.uses_state = self._relative
        setup = dryden_setup(
            w20, altitude, direction_deg, include_mean_wind, airspeed, drag_coefficients, area, air_density, areas_m2
        )
        self.spec_values = setup.spec_values
        self.gust = DrydenGust(setup.spec_values["sigma"], setup.spec_values["length"], setup.airspeed)
        self._cd, self._area, self._rho = setup.drag_coefficients, setup.area, setup.air_density
        self._axes, self._mean_world = setup.axes, setup.mean_world
        self._t_last: float | None = None
        self._uvw = np.zeros(3)
        self._wind = self._mean_world.copy()

    @property
    def area(self) -> Array:
        """Projected areas (A_x, A_y, A_z) used, m^2."""
        return self._area.copy()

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
