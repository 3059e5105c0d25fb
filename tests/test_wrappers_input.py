"""Disturbance wrappers given bad input (a toy env that implements only the protocol): clear errors naming the argument."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from test_wrappers import ALL_WRAPPERS
from toy_env import ToyPointMassEnv

from hexa_gym.wrappers import (
    DrydenWind,
    MotorFault,
    ParameterRandomization,
    Payload,
    PayloadMass,
    SensorNoise,
    WindBlow,
    WindShear,
    WrenchSchedule,
)


# ------------------------------------------------------------------------ bad input
class NotAProtocolEnv(gym.Env):
    observation_space = gym.spaces.Box(-1.0, 1.0, (30,))
    action_space = gym.spaces.Box(-1.0, 1.0, (6,))


REQUIRES = {  # the per-wrapper requirements table of docs/own-env.md
    "WindShear": "sim_time, set_external_wrench",
    "WindBlow": "sim_time, set_external_wrench",
    "Payload": "sim_time, set_external_wrench",
    "PayloadMass": "sim_time, set_external_wrench, true_state, true_params, set_true_params",
    "WrenchSchedule": "sim_time, set_external_wrench",  # a table; fn(t, state) adds true_state
    "DrydenWind": "sim_time, set_external_wrench, true_state",
    "ParameterRandomization": "true_params, set_true_params",
    "MotorFault": "sim_time, rotor_effectiveness, set_rotor_effectiveness",
}


@pytest.mark.parametrize("name", list(REQUIRES))
def test_env_without_protocol_raises_type_error_naming_members(name: str) -> None:
    with pytest.raises(TypeError, match=rf"{name} needs .* NotAProtocolEnv is missing {REQUIRES[name]} \(see"):
        ALL_WRAPPERS[name](NotAProtocolEnv())


def test_partial_protocol_names_the_missing_attribute() -> None:
    class NoState(ToyPointMassEnv):
        true_state = property()  # no getter: reading it raises AttributeError

    with pytest.raises(TypeError, match=r"NoState is missing true_state \(see"):
        DrydenWind(NoState())
    WindShear(NoState())  # needs no state


BAD_ARGS = [
    ("WindShear duration", lambda e: WindShear(e, duration=-1.0), r"duration must be in \[0, inf\]"),
    ("WindShear amplitude nan", lambda e: WindShear(e, amplitude=float("nan")), r"amplitude must be in \[-1e\+06"),
    (
        "WindBlow amplitude inf",
        lambda e: WindBlow(e, amplitude=math.inf),
        r"amplitude must be in \[-1e\+06, 1e\+06\] N",
    ),
    ("WindBlow amplitude huge", lambda e: WindBlow(e, amplitude=1e300), "amplitude must be in"),
    ("WindBlow period", lambda e: WindBlow(e, period=0.0), r"period must be in \[1e-09, inf\) s"),
    ("WindShear start nan", lambda e: WindShear(e, start=math.nan), "start must be a finite number s"),
    ("Payload duration", lambda e: Payload(e, start=1.0, duration=-12.0), r"duration must be in \[0, inf\]"),
    ("Payload force", lambda e: Payload(e, start=1.0, force_z=math.nan), "force_z must be in"),
    ("PayloadMass mass", lambda e: PayloadMass(e, start=1.0, mass=-1.0), r"mass must be in \(0, 1e\+06\] kg"),
    ("PayloadMass unflyable", lambda e: PayloadMass(e, start=1.0, mass=100.0), "mass 100.0 kg .* is not flyable"),
    ("PayloadMass duration", lambda e: PayloadMass(e, start=1.0, duration=-1.0), r"duration must be in \[0"),
    (
        "PayloadMass offset",
        lambda e: PayloadMass(e, start=1.0, com_offset=(1e9, 0, 0)),
        "com_offset must be finite and",
    ),
    ("MotorFault fraction high", lambda e: MotorFault(e, fraction=1.5), r"fraction must be in \[0, 1\]"),
    ("MotorFault fraction low", lambda e: MotorFault(e, fraction=-0.1), r"fraction must be in \[0, 1\]"),
    ("MotorFault rotor 6", lambda e: MotorFault(e, rotor=6), r"rotor must be an integer in \[0, 5\]"),
    ("MotorFault rotor -1", lambda e: MotorFault(e, rotor=-1), r"rotor must be an integer in \[0, 5\]"),
    ("MotorFault duration", lambda e: MotorFault(e, duration=-1.0), r"duration must be in \[0, inf\]"),
    ("Randomization 1", lambda e: ParameterRandomization(e, mass=1.0), r"mass must be in \[0, 1\)"),
    ("Randomization neg", lambda e: ParameterRandomization(e, k_f=-0.1), r"k_f must be in \[0, 1\)"),
    ("Randomization unflyable", lambda e: ParameterRandomization(e, mass=0.9, k_f=0.9), "cannot hover"),
    ("SensorNoise std", lambda e: SensorNoise(e, std_x1=-1.0), r"std_x1 must be in \[0, inf\)"),
    ("SensorNoise shape", lambda e: SensorNoise(e, std_x2=(1.0, 2.0)), r"scalar or have shape \(6,\)"),
    ("SensorNoise huge", lambda e: SensorNoise(e, bias_x1=1e300), r"bias_x1 must be within \[-1e\+06"),
    ("Dryden w20", lambda e: DrydenWind(e, w20=-1.0), r"w20 must be in \[0, 100\] m/s"),
    ("Dryden w20 huge", lambda e: DrydenWind(e, w20=1e6), r"w20 must be in \[0, 100\] m/s"),
    ("Dryden altitude", lambda e: DrydenWind(e, altitude=1000.0), "altitude must be in"),
    ("Dryden area", lambda e: DrydenWind(e, area=(0.1, -0.1, 0.1)), r"area must be in \[0, 100\] m\^2"),
    ("Dryden Cd", lambda e: DrydenWind(e, drag_coefficients=(1, 1, 1e3)), r"drag_coefficients must be in \[0, 10\]"),
    ("Dryden rho", lambda e: DrydenWind(e, air_density=0.0), r"air_density must be in \(0, 10\] kg/m\^3"),
    ("Dryden airspeed", lambda e: DrydenWind(e, airspeed=-2.0), r"airspeed must be in \[0, 1e\+06\] m/s"),
    ("Dryden direction", lambda e: DrydenWind(e, direction_deg=math.inf), "direction_deg must be a finite"),
    ("Schedule both", lambda e: WrenchSchedule(e, fn=lambda t: np.zeros(3), table=[(0, (0, 0, 0))]), "exactly one"),
    ("Schedule table order", lambda e: WrenchSchedule(e, table=[(1, (0, 0, 0)), (0, (0, 0, 0))]), "increasing"),
    ("Schedule table row", lambda e: WrenchSchedule(e, table=[(1.0,)]), r"table row 0 must be \(t_start_s"),
    ("Schedule table force", lambda e: WrenchSchedule(e, table=[(0, (2e6, 0, 0))]), r"table\[0\] force must be"),
    ("Schedule empty", lambda e: WrenchSchedule(e, table=[]), "at least one row"),
    ("source empty", lambda e: WindShear(e, source=""), "source must be a non-empty string"),
]


@pytest.mark.parametrize(("make", "match"), [b[1:] for b in BAD_ARGS], ids=[b[0] for b in BAD_ARGS])
def test_bad_arguments_raise_value_error_with_allowed_range(make, match: str) -> None:  # noqa: ANN001
    with pytest.raises(ValueError, match=match):
        make(ToyPointMassEnv())


BAD_TYPES = [
    ("WindShear amplitude str", lambda e: WindShear(e, amplitude="big"), "amplitude must be a real number in N"),
    ("WindBlow period None", lambda e: WindBlow(e, period=None), "period must be a real number"),
    ("Payload start complex", lambda e: Payload(e, start=1 + 2j), "start must be a real number"),
    ("PayloadMass mass bool", lambda e: PayloadMass(e, start=0.0, mass=True), "mass must be a real number in kg"),
    ("PayloadMass offset str", lambda e: PayloadMass(e, start=0.0, com_offset="abc"), "com_offset must be real"),
    ("MotorFault rotor float", lambda e: MotorFault(e, rotor=1.5), "rotor must be an integer"),
    ("MotorFault rotor bool", lambda e: MotorFault(e, rotor=True), "rotor must be an integer"),
    ("Randomization str", lambda e: ParameterRandomization(e, sigma="0.1"), "sigma must be a real number"),
    ("Dryden flag", lambda e: DrydenWind(e, include_mean_wind="yes"), "include_mean_wind must be True or False"),
    ("Dryden w20 str", lambda e: DrydenWind(e, w20="7"), "w20 must be a real number"),
    ("Dryden area complex", lambda e: DrydenWind(e, area=np.array([1j, 0, 0])), "area must be real numbers"),
    ("Schedule fn", lambda e: WrenchSchedule(e, fn=3.0), "fn must be callable"),
    ("Schedule table", lambda e: WrenchSchedule(e, table=5), "table must be a sequence of rows"),
    ("SensorNoise std str", lambda e: SensorNoise(e, std_x1="x"), "std_x1 must be"),
    ("SensorNoise indices", lambda e: SensorNoise(e, x1_indices=3, x2_indices=4), "x1_indices must be a slice"),
    ("not an env", lambda e: WindShear(object()), "WindShear: env must be a gymnasium.Env"),
    ("source int", lambda e: WindShear(e, source=3), "source must be a non-empty string"),
]


@pytest.mark.parametrize(("make", "match"), [b[1:] for b in BAD_TYPES], ids=[b[0] for b in BAD_TYPES])
def test_bad_argument_types_raise_errors_naming_the_argument(make, match: str) -> None:  # noqa: ANN001
    with pytest.raises((TypeError, ValueError), match=match):
        make(ToyPointMassEnv())
