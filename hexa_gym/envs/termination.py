"""When an episode of ``TiltedHexarotor-v0`` crashes: tilt, bounds and ground impact.

A crash is checked on the observation after each control step (a non-finite engine state, crash
reason ``"numerical"``, is caught by the env before this rule runs).
"""

from __future__ import annotations

from hexa_gym.params import GROUND_CLEARANCE

TAKE_OFF_HEIGHT = GROUND_CLEARANCE + 0.1
"""Height in m of the centre of mass above which the airframe counts as airborne."""
IMPACT_HEIGHT = GROUND_CLEARANCE + 0.02
"""Height in m below which an airborne airframe has hit the ground."""


def crash_reason(
    obs: list[float], max_tilt: float, bounds: list[list[float]], took_off: bool
) -> tuple[str | None, bool]:
    """``(reason, took_off)`` for the observation ``obs`` (a list of floats, :mod:`hexa_gym.observation`).

    ``reason`` is ``"tilt"`` (roll or pitch beyond ``max_tilt`` rad), ``"out_of_bounds"`` (position
    outside ``bounds`` ``[[xmin, xmax], [ymin, ymax], [zmin, zmax]]`` m), ``"ground_impact"`` (below
    :data:`IMPACT_HEIGHT` after take-off) or None. ``took_off`` becomes True once above
    :data:`TAKE_OFF_HEIGHT`; a start on the ground is no crash.
    """
    x, y, z, phi, theta = obs[:5]
    if abs(phi) > max_tilt or abs(theta) > max_tilt:
        return "tilt", took_off
    (x0, x1), (y0, y1), (z0, z1) = bounds
    if not (x0 <= x <= x1 and y0 <= y <= y1 and z0 <= z <= z1):
        return "out_of_bounds", took_off
    if took_off:
        if z < IMPACT_HEIGHT:
            return "ground_impact", True
    elif z > TAKE_OFF_HEIGHT:
        took_off = True
    return None, took_off
