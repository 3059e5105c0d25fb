"""Fuzz every wrapper's constructor, then a reset and a few hover steps through it.

The oracle and the strategies are in ``fuzz_helpers.py``.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable

import pytest
from fuzz_helpers import (
    DEFAULT_OPTIONS,
    FUZZ_MARKS,
    any_float,
    assert_finite,
    attempt,
    budget,
    check_step,
    count_scalar,
    hover_command,
    junk,
    real_range,
    scalar,
    vector,
)
from hypothesis import given
from hypothesis import strategies as st

from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv
from hexa_gym.rl.domain import RandomHoverTask
from hexa_gym.wrappers import (
    DrydenWind,
    ModelMismatch,
    MotorFault,
    ParameterRandomization,
    Payload,
    PayloadMass,
    RandomWindAndPayload,
    SensorNoise,
    WindBlow,
    WindShear,
    WrenchSchedule,
)

pytestmark = FUZZ_MARKS


@pytest.fixture(scope="module")
def speeds_env():
    env = TiltedHexarotorEnv()
    yield env
    env.close()


# ----------------------------------------------------------------------------- wrappers
def _wind(t):
    return (1.0, 0.0, 0.0), (0.0, 0.0, 0.0)


def _nan_wind(t):
    return (math.nan, 0.0, 0.0), (0.0, 0.0, 0.0)


time_s = scalar(real_range(0.0, 0.02))
sources = st.one_of(st.none(), st.text(max_size=4), junk)
WRAPPERS: dict[str, tuple[Callable, dict, dict]] = {
    # name: (constructor, required kwargs, optional kwargs)
    "DrydenWind": (
        DrydenWind,
        {},
        {
            "w20": scalar(real_range(0.0, 30.0)),
            "altitude": scalar(real_range(0.1, 100.0)),
            "direction_deg": scalar(real_range(-360.0, 360.0)),
            "include_mean_wind": st.one_of(st.booleans(), junk),
            "airspeed": st.one_of(st.none(), scalar(real_range(0.0, 30.0))),
            "drag_coefficients": vector(3, real_range(0, 3)),
            "air_density": scalar(real_range(0.5, 1.5)),
            "relative_to_body": st.one_of(st.booleans(), junk),
            "source": sources,
        },
    ),
    "MotorFault": (
        MotorFault,
        {},
        {
            "rotor": count_scalar(st.integers(0, 5)),
            "fraction": scalar(real_range(0.0, 1.0)),
            "start": time_s,
            "duration": st.one_of(scalar(real_range(0.0, 10.0)), st.just(math.inf)),
            "source": sources,
        },
    ),
    "PayloadMass": (
        PayloadMass,
        {"start": time_s},
        {
            "duration": scalar(real_range(0.0, 10.0)),
            "mass": scalar(real_range(0.0, 2.0)),
            "com_offset": vector(3, real_range(-0.1, 0.1)),
            "source": sources,
        },
    ),
    "ParameterRandomization": (
        ParameterRandomization,
        {},
        {k: scalar(real_range(0.0, 0.3)) for k in ("mass", "inertia", "k_f", "sigma", "motor_tau")},
    ),
    "WindShear": (
        WindShear,
        {},
        {
            "amplitude": scalar(real_range(0.0, 5.0)),
            "start": time_s,
            "duration": scalar(real_range(0.0, 10.0)),
            "period": scalar(real_range(0.1, 20.0)),
            "source": sources,
        },
    ),
    "WindBlow": (
        WindBlow,
        {},
        {
            "amplitude": scalar(real_range(0.0, 5.0)),
            "start": time_s,
            "duration": scalar(real_range(0.0, 10.0)),
            "period": scalar(real_range(0.1, 20.0)),
            "source": sources,
        },
    ),
    "Payload": (
        Payload,
        {"start": time_s},
        {"duration": scalar(real_range(0.0, 10.0)), "force_z": scalar(real_range(-20.0, 20.0)), "source": sources},
    ),
    "WrenchSchedule": (
        WrenchSchedule,
        {},
        {
            "fn": st.sampled_from([None, _wind, _nan_wind, 3]),
            "table": st.one_of(
                st.none(),
                junk,
                st.lists(st.lists(st.one_of(real_range(0, 1), any_float), min_size=0, max_size=8), max_size=3),
            ),
            "source": sources,
        },
    ),
    "SensorNoise": (
        SensorNoise,
        {},
        {
            "std_x1": vector(6, real_range(0.0, 0.1)),
            "std_x2": vector(6, real_range(0.0, 0.1)),
            "bias_x1": st.one_of(scalar(real_range(-0.1, 0.1)), vector(6, real_range(-0.1, 0.1))),
            "bias_x2": st.one_of(scalar(real_range(-0.1, 0.1)), vector(6, real_range(-0.1, 0.1))),
            "source": sources,
        },
    ),
    "ModelMismatch": (
        ModelMismatch,
        {},
        {
            "mass_factor": scalar(real_range(0.5, 2.0)),
            "inertia_factor": scalar(real_range(0.5, 2.0)),
            "source": sources,
        },
    ),
    "RandomWindAndPayload": (
        RandomWindAndPayload,
        {},
        {
            "max_wind_n": scalar(real_range(0.0, 5.0)),
            "max_payload_n": scalar(real_range(0.0, 10.0)),
            "p": scalar(real_range(0.0, 1.0)),
            "horizon_s": scalar(real_range(0.1, 20.0)),
            "source": sources,
        },
    ),
    "RandomHoverTask": (
        RandomHoverTask,
        {},
        {
            "low": vector(3, real_range(-2.0, 1.0)),
            "high": vector(3, real_range(1.5, 3.0)),
            "max_yaw_rad": scalar(real_range(0.0, 3.0)),
            "start_offset_m": scalar(real_range(0.0, 0.5)),
        },
    ),
}


def _check_wrapper(base: TiltedHexarotorEnv, name: str, data: st.DataObject) -> None:
    cls, required, optional = WRAPPERS[name]
    kwargs = data.draw(st.fixed_dictionaries(required, optional=optional), label="kwargs")
    names = list(inspect.signature(cls).parameters)  # an error may name an argument not passed
    base.reset(seed=0, options=DEFAULT_OPTIONS)
    ok, env = attempt(lambda: cls(base, **kwargs), names)
    if not ok:
        return
    ok, out = attempt(lambda: env.reset(seed=0), names)  # a reset-time error must name the argument too
    if not ok:
        return
    assert_finite(out[0], "observation")
    for _ in range(3):
        ok, out = attempt(lambda: env.step(hover_command(base)), names)  # e.g. a user fn returning NaN
        if not ok:
            return
        _, _, term, trunc, _ = check_step(out, base.params.omega_max)
        if term or trunc:
            break


@pytest.mark.parametrize("name", list(WRAPPERS))
@budget(60)
@given(data=st.data())
def test_wrapper_constructors(speeds_env, name, data):
    _check_wrapper(speeds_env, name, data)
