"""When an episode of ``TiltedHexarotor-v0`` ends in a crash: the termination rule of both engines.

A step crashes, in this order of precedence, on

1. ``"tilt"``: roll or pitch beyond ``max_tilt`` (rad);
2. ``"out_of_bounds"``: the position leaves the box ``bounds`` (m);
3. ``"ground_impact"``: after take-off, the centre of mass is below ``GROUND_CLEARANCE + 0.02`` m.

The vehicle has *taken off* once it has been above ``GROUND_CLEARANCE + 0.1`` m (checked at control steps).
A non-finite state (``"numerical"``) is detected by the engines before this rule runs.
:func:`crash_flags` takes floats (one vehicle) or arrays (a batch).
"""

from __future__ import annotations

import numpy as np

from hexa_gym.model.params import GROUND_CLEARANCE

TAKE_OFF_HEIGHT = GROUND_CLEARANCE + 0.1
"""Height in m of the centre of mass above which the vehicle counts as airborne."""

IMPACT_HEIGHT = GROUND_CLEARANCE + 0.02
"""Height in m of the centre of mass below which an airborne vehicle has hit the ground."""

REASONS: tuple[str | None, ...] = (None, "tilt", "out_of_bounds", "ground_impact", "numerical")
"""Crash reasons by code: 0 no crash, 1 tilt, 2 out of bounds, 3 ground impact, 4 numerical."""

NUMERICAL = 4


def crash_flags(x, y, z, phi, theta, bounds: list, max_tilt: float, took_off):
    """``(tilt, out_of_bounds, ground_impact, took_off_now)`` for one state (bools) or a batch (bool arrays).

    ``bounds`` is ``[[xmin, xmax], [ymin, ymax], [zmin, zmax]]`` in m; ``took_off`` says whether the vehicle
    had taken off before this step. ``took_off_now`` is the updated flag.
    """
    (x0, x1), (y0, y1), (z0, z1) = bounds
    tilt = (abs(phi) > max_tilt) | (abs(theta) > max_tilt)
    inside = (x0 <= x) & (x <= x1) & (y0 <= y) & (y <= y1) & (z0 <= z) & (z <= z1)
    low, high = z < IMPACT_HEIGHT, z > TAKE_OFF_HEIGHT
    if isinstance(inside, np.ndarray):
        return tilt, ~inside, took_off & low, took_off | high
    return bool(tilt), not inside, bool(took_off and low), bool(took_off or high)


def crash_reason(tilt: bool, out_of_bounds: bool, ground_impact: bool) -> str | None:
    """The reason of :data:`REASONS` for one vehicle's flags (first that holds), or None."""
    return "tilt" if tilt else ("out_of_bounds" if out_of_bounds else ("ground_impact" if ground_impact else None))


def crash_codes(tilt, out_of_bounds, ground_impact):
    """The codes (indices into :data:`REASONS`) for a batch of flags, int array."""
    return np.where(tilt, 1, np.where(out_of_bounds, 2, np.where(ground_impact, 3, 0)))
