"""SensingModel.delay_steps / check_rate against the control period they are given (issue 23, item 11)."""

from __future__ import annotations

import numpy as np
import pytest

from hexa_gym.disturbances.sensing import SensingModel


@pytest.mark.parametrize("dt", [0.0, -0.004, float("nan"), float("inf"), "0.004", None, True])
def test_delay_steps_refuses_a_control_dt_that_is_not_positive(dt) -> None:
    with pytest.raises(ValueError, match="control_dt"):
        SensingModel(delay_s=0.004).delay_steps(dt)


@pytest.mark.parametrize("dt", [0.0, -0.01, float("nan")])
def test_check_rate_refuses_a_control_dt_that_is_not_positive(dt) -> None:
    with pytest.raises(ValueError, match="control_dt"):
        SensingModel(rate_hz=100.0).check_rate(dt)


def test_delay_steps_counts_whole_steps_and_takes_numpy_scalars() -> None:
    m = SensingModel(delay_s=0.008)
    assert m.delay_steps(0.004) == 2
    assert m.delay_steps(np.float32(0.004)) == 2
    assert m.delay_steps(np.float64(0.008)) == 1
    assert SensingModel().delay_steps(0.004) == 0
    with pytest.raises(ValueError, match="whole number of control steps"):
        m.delay_steps(0.003)


def test_check_rate_accepts_the_control_rate_and_refuses_more() -> None:
    SensingModel(rate_hz=250.0).check_rate(0.004)
    SensingModel(rate_hz=100.0).check_rate(np.float32(0.004))
    with pytest.raises(ValueError, match="rate_hz must be at most the control rate 250 Hz"):
        SensingModel(rate_hz=251.0).check_rate(0.004)
