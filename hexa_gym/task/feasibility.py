"""Can the airframe fly a lemniscate? Its peak speed and acceleration against the airframe's authority.

The lemniscate of eq. 40 at the paper's ``f_t = 0.5`` Hz and ``a = 1.4`` m asks about 41 m/s^2 sideways,
while the tilted rotors give at most ``g tan(alpha)`` (3.6 m/s^2 at 20 deg) at zero roll/pitch, and
1.8 m/s^2 in the weakest body direction (:func:`hexa_gym.model.dynamics.hover_authority`; see
[paper notes, E8](../../../paper-notes.md#e8)). These functions sample one period of the path at full speed
and compare. :class:`hexa_gym.task.trajectories.Lemniscate` exposes them as ``max_speed()``,
``max_acceleration()``, ``feasibility()`` and ``check_feasible()``.

Example
-------
>>> from hexa_gym.task.trajectories import Lemniscate
>>> from hexa_gym.task.feasibility import lemniscate_feasibility
>>> lemniscate_feasibility(Lemniscate(f_t=0.5)).feasible
False
>>> lemniscate_feasibility(Lemniscate(f_t=0.08)).feasible
True
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from hexa_gym.model.dynamics import hover_authority, lateral_acceleration_limit
from hexa_gym.model.params import HexarotorParams


class Lemniscate(Protocol):
    """What these checks read of a :class:`hexa_gym.task.trajectories.Lemniscate` (a protocol, not an import:
    that module imports this one)."""

    f_t: float  # path frequency, Hz
    omega: float  # 2 pi f_t, rad/s
    b: float  # climb rate, m/s

    def planar_shape(self, theta: Any) -> tuple[Any, Any, Any]:
        """The planar shape and its first two derivatives with respect to the path angle ``theta`` (rad)."""


@dataclass(frozen=True)
class Feasibility:
    """Outcome of :func:`lemniscate_feasibility` (all in m/s^2)."""

    max_acceleration: float
    tan_alpha_limit: float
    weakest_limit: float
    feasible: bool


def _period(n: int) -> np.ndarray:
    return np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)


def max_speed(lem: Lemniscate, n: int = 4096) -> float:
    """Largest speed in m/s of ``lem`` at full path speed (``n`` samples over one period, including climb)."""
    return float(np.max(np.hypot(np.hypot(*(lem.planar_shape(_period(n))[1] * lem.omega)), lem.b)))


def max_acceleration(lem: Lemniscate, n: int = 4096) -> float:
    """Largest horizontal acceleration in m/s^2 of ``lem`` at full path speed (``n`` samples over one period).

    Eq. 40 with the paper's f_t = 0.5 Hz and a = 1.4 m gives about 41 m/s^2 (docs/paper-notes.md#e8).
    """
    return float(np.max(np.hypot(*(lem.planar_shape(_period(n))[2] * lem.omega**2))))


def lemniscate_feasibility(lem: Lemniscate, params: HexarotorParams | None = None) -> Feasibility:
    """Compare :func:`max_acceleration` with what the airframe gives at zero roll/pitch (docs/paper-notes.md#e8).

    The bound is ``g tan(alpha)`` (3.6 m/s^2 at 20 deg); the weakest body direction gives the
    smaller :func:`hexa_gym.model.dynamics.hover_authority` over the mass (1.8 m/s^2). The trajectory
    is called feasible when its peak is below the weakest-direction figure.
    """
    params = HexarotorParams() if params is None else params
    weakest = float(np.min(hover_authority(params)[:2]) / params.mass)
    peak = max_acceleration(lem)
    return Feasibility(peak, lateral_acceleration_limit(params), weakest, peak <= weakest)


def check_lemniscate_feasible(lem: Lemniscate, params: HexarotorParams | None = None) -> None:
    """Raise ``ValueError`` if :func:`lemniscate_feasibility` says the airframe cannot fly ``lem``."""
    f = lemniscate_feasibility(lem, params)
    if not f.feasible:
        slowest = lem.f_t * np.sqrt(f.weakest_limit / f.max_acceleration)
        raise ValueError(
            f"the lemniscate asks up to {f.max_acceleration:.2f} m/s^2 sideways but the airframe gives "
            f"{f.weakest_limit:.2f} m/s^2 in its weakest direction at zero roll/pitch (g tan(alpha) = "
            f"{f.tan_alpha_limit:.2f}; docs/paper-notes.md#e8); use f_t <= {slowest:.3f} Hz or a smaller a"
        )
