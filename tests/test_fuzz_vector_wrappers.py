"""Fuzz every vector wrapper's constructor, then a reset and a few hover steps through it (issue 23, item 5).

The strategies are the single-env wrappers' (``test_fuzz_wrappers.py``: the twins take the same arguments), plus
the vector-only ones (``vectorized``, per-vehicle noise rows, ``control_dt`` as a numpy scalar); the oracle is
``fuzz_helpers.py``'s, under the same ``ci`` profile.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest
from fuzz_helpers import FUZZ_MARKS, HOVER, assert_finite, attempt, budget, junk, real_range, vector
from hypothesis import given
from hypothesis import strategies as st
from test_fuzz_wrappers import WRAPPERS

from hexa_gym.vector import TiltedHexarotorVectorEnv
from hexa_gym.wrappers.vector import (
    VectorDrydenWind,
    VectorModelMismatch,
    VectorMotorFault,
    VectorParameterRandomization,
    VectorPayload,
    VectorPayloadMass,
    VectorRandomWindAndPayload,
    VectorSensorNoise,
    VectorWindBlow,
    VectorWindShear,
    VectorWrenchSchedule,
)

pytestmark = FUZZ_MARKS
N = 2

TWINS = {
    "DrydenWind": VectorDrydenWind,
    "MotorFault": VectorMotorFault,
    "PayloadMass": VectorPayloadMass,
    "ParameterRandomization": VectorParameterRandomization,
    "WindShear": VectorWindShear,
    "WindBlow": VectorWindBlow,
    "Payload": VectorPayload,
    "WrenchSchedule": VectorWrenchSchedule,
    "SensorNoise": VectorSensorNoise,
    "ModelMismatch": VectorModelMismatch,
    "RandomWindAndPayload": VectorRandomWindAndPayload,
}
EXTRA = {  # vector-only arguments
    "WrenchSchedule": {"vectorized": st.one_of(st.booleans(), junk)},
    "SensorNoise": {
        "std_x1": st.one_of(vector(6, real_range(0.0, 0.1)), st.just(np.full((N, 6), 0.01)), st.just(np.zeros((3, 6)))),
        "control_dt": st.one_of(
            st.none(), st.sampled_from([np.float32(0.004), np.int64(1), 0.004, 0.0, -1.0, float("nan")]), junk
        ),
        "delay_s": st.one_of(st.none(), st.sampled_from([0.0, 0.004, 0.008, 0.003])),
        "rate_hz": st.one_of(st.none(), st.sampled_from([100.0, 250.0, 1000.0, np.float32(50.0)])),
    },
}


@pytest.fixture(scope="module")
def base():
    envs = TiltedHexarotorVectorEnv(N, engine="numpy")
    yield envs
    envs.close()


def test_every_single_wrapper_has_a_vector_twin_with_its_defaults() -> None:
    """The same name, the same arguments and the same defaults on both (issue 18, item 5)."""
    for name, twin in TWINS.items():
        single = WRAPPERS[name][0]
        p_single = {k: v for k, v in inspect.signature(single).parameters.items() if k != "env"}
        p_twin = {k: v for k, v in inspect.signature(twin).parameters.items() if k != "env"}
        for arg, par in p_single.items():
            assert arg in p_twin, f"{twin.__name__} lacks {arg}"
            assert repr(p_twin[arg].default) == repr(par.default), f"{twin.__name__}.{arg} default differs"


@pytest.mark.parametrize("name", list(TWINS))
@budget(25)
@given(data=st.data())
def test_vector_wrapper_constructors(base, name, data):
    cls = TWINS[name]
    _, required, optional = WRAPPERS[name]
    kwargs = data.draw(st.fixed_dictionaries(required, optional={**optional, **EXTRA.get(name, {})}), label="kwargs")
    names = list(inspect.signature(cls).parameters) + ["vehicle"]  # an error may name an argument not passed
    ok, env = attempt(lambda: cls(base, **kwargs), names)
    if not ok:
        return
    ok, out = attempt(lambda: env.reset(seed=0), names)
    if not ok:
        return
    assert_finite(out[0], "observation")
    hover = np.full((N, 6), HOVER)
    for _ in range(3):
        ok, out = attempt(lambda: env.step(hover), names)  # e.g. a user fn returning NaN
        if not ok:
            return
        assert_finite(out[0], "observation")
        assert_finite(out[4]["disturbance"]["force_world"], "disturbance force")


def test_sensor_noise_accepts_a_numpy_control_dt_as_the_single_wrapper_does(base) -> None:
    """Issue 23, item 10: ``control_dt=np.float32(0.004)`` was refused with a misleading message."""
    env = VectorSensorNoise(base, rate_hz=125.0, control_dt=np.float32(0.004))
    assert env.control_dt == pytest.approx(0.004)
    env.reset(seed=0)
    ages = [env.step(np.full((N, 6), HOVER))[4]["disturbance"]["sources"]["SensorNoise"]["measurement_age_s"][0]]
    ages.append(env.step(np.full((N, 6), HOVER))[4]["disturbance"]["sources"]["SensorNoise"]["measurement_age_s"][0])
    np.testing.assert_allclose(ages, [0.004, 0.0], atol=1e-7)  # 125 Hz at 250 Hz control: every second step
    with pytest.raises(ValueError, match=r"control_dt must be in \(0, inf\) s, got np.float32\(0.0\)"):
        VectorSensorNoise(base, control_dt=np.float32(0.0))
    with pytest.raises(TypeError, match="control_dt must be a real number"):
        VectorSensorNoise(base, control_dt="0.004")
