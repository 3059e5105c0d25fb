"""Hypothesis fuzz of SensingModel, its control-period methods and the tuner's argument checks (issue 23, item 5):
every input is either accepted with a finite, documented answer or refused with a ValueError/TypeError."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from hexa_gym.controllers import ADRCPolicy, SMCPolicy
from hexa_gym.controllers.tuning import channel_noises, control_period
from hexa_gym.disturbances.sensing import MAX_DELAY_S, SensingModel

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-1e3, 1e3),
    st.integers(-10, 10),
    st.floats(0, 1e-2).map(np.float32),
    st.integers(0, 5).map(np.int64),
    st.sampled_from([None, True, "0.01", 1j, [0.1] * 6, [0.1] * 5, [[0.1]]]),
)
periods = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.004, 0.002, 0.001, 0.01, np.float32(0.004), np.float64(0.008), 0, -0.004, None, "x", True]),
)


@given(std=numbers, uniform=numbers, bias=numbers, delay=numbers, rate=numbers)
def test_sensing_model_accepts_or_refuses_cleanly(std, uniform, bias, delay, rate) -> None:
    try:
        m = SensingModel(std_x1=std, uniform_x2=uniform, bias_x1=bias, delay_s=delay, rate_hz=rate)
    except (ValueError, TypeError):
        return
    assert np.all(np.isfinite(m.variance)) and np.all(m.variance >= 0)
    assert 0.0 <= m.delay_s <= MAX_DELAY_S
    assert m.rate_hz is None or (math.isfinite(m.rate_hz) and m.rate_hz > 0)


@given(delay=st.floats(0, MAX_DELAY_S), rate=st.one_of(st.none(), st.floats(1e-3, 1e4)), dt=periods)
def test_delay_steps_and_check_rate_answer_or_name_control_dt(delay, rate, dt) -> None:
    m = SensingModel(delay_s=delay, rate_hz=rate)
    try:
        k = m.delay_steps(dt)
    except ValueError as exc:
        assert "control_dt" in str(exc) or "delay_s" in str(exc)
    else:
        assert isinstance(k, int) and k >= 0
    try:
        m.check_rate(dt)
    except ValueError as exc:
        assert "control_dt" in str(exc) or "rate_hz" in str(exc)


@given(delay=st.floats(0, MAX_DELAY_S), dt=st.floats(1e-4, 0.05))
def test_channel_noises_count_whole_steps_of_delay(delay, dt) -> None:
    noises = channel_noises(SensingModel(std_x1=0.01, delay_s=delay), dt)
    assert all(n.delay == round(delay / dt) >= 0 for n in noises)


bad_rates = st.one_of(
    st.floats(max_value=0.0),
    st.just(float("nan")),
    st.just(float("inf")),
    st.sampled_from(["250", True, False, [250], 1j, np.float64(-1.0), np.int64(0)]),
)


@given(hz=bad_rates)
def test_for_sensing_refuses_every_bad_control_hz_naming_it(hz) -> None:
    for cls in (ADRCPolicy, SMCPolicy):
        try:
            cls.for_sensing("rotors", control_hz=hz)
        except ValueError as exc:
            assert "control_hz" in str(exc)
        else:
            raise AssertionError(f"{cls.__name__}.for_sensing accepted control_hz={hz!r}")


@given(hz=st.one_of(st.floats(1.0, 1e5), st.integers(1, 10**5), st.integers(1, 10**4).map(np.int64)))
def test_control_period_is_the_inverse_rate(hz) -> None:
    assert control_period(hz) == 1.0 / float(hz)
