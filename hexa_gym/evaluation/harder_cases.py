"""Harder cases the paper never tried: a hover at (1, 1, 2) m under turbulence, noise, model error or a fault.

Each takes off over 6 s and hovers for 30 s in all; a disturbance that starts, starts at 10 s.
"""

from __future__ import annotations

from hexa_gym.disturbances.turbulence import KNOT
from hexa_gym.evaluation.paper_cases import takeoff
from hexa_gym.evaluation.scenario import Scenario, WrapperSpec
from hexa_gym.wrappers import DrydenWind, ModelMismatch, MotorFault, SensorNoise

ONSET_S = 10.0
"""When the rotor fault starts, s."""

DRYDEN = WrapperSpec(DrydenWind, {"w20": 15.0 * KNOT, "altitude": 2.0})
"""Light turbulence: 15 kt at 20 ft, at 2 m (drag on the airframe)."""
NOISE = WrapperSpec(SensorNoise, {})
"""Gaussian noise on x1 and x2 (the wrapper's defaults)."""
MISMATCH = WrapperSpec(ModelMismatch, {"mass_factor": 1.2, "inertia_factor": 1.3})
"""True mass +20 %, true inertia +30 %; the controllers keep the nominal model."""
FAULT = WrapperSpec(MotorFault, {"rotor": 0, "fraction": 0.3, "start": ONSET_S})
"""Rotor 1 loses 30 % of its thrust at :data:`ONSET_S`."""


def _hover(name: str, what: str, wrappers: tuple[WrapperSpec, ...], seeds: tuple[int, ...]) -> Scenario:
    return Scenario(
        name=name,
        description=f"hover at (1, 1, 2) m; {what}",
        task=takeoff((1.0, 1.0, 2.0), 6.0),
        duration_s=30.0,
        wrappers=wrappers,
        seeds=seeds,
        events_s=(ONSET_S,) if FAULT in wrappers else (),
    )


def dryden() -> Scenario:
    return _hover("dryden", "light Dryden turbulence, 15 kt at 20 ft (drag on the airframe)", (DRYDEN,), (0, 1, 2))


def sensor_noise() -> Scenario:
    what = "Gaussian noise on position, attitude and rates (SensorNoise defaults)"
    return _hover("sensor_noise", what, (NOISE,), (0, 1, 2))


def model_mismatch() -> Scenario:
    what = "true mass +20 %, true inertia +30 % (controllers keep the nominal model)"
    return _hover("model_mismatch", what, (MISMATCH,), (0,))


def motor_fault() -> Scenario:
    return _hover("motor_fault", f"rotor 1 loses 30 % of its thrust at {ONSET_S:g} s", (FAULT,), (0,))


def combined() -> Scenario:
    what = f"Dryden + mass/inertia mismatch + rotor fault at {ONSET_S:g} s + sensor noise"
    return _hover("combined", what, (MISMATCH, DRYDEN, FAULT, NOISE), (0, 1, 2))
