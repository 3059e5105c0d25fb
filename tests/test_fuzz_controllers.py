"""Fuzz the controllers: every policy, gain and observer constructor, and ``predict`` on any observation.

The oracle and the strategies are in ``fuzz_helpers.py``.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any

import hypothesis.extra.numpy as hnp
import numpy as np
import pytest
from fuzz_helpers import (
    FUZZ_MARKS,
    NOMINAL,
    assert_finite,
    attempt,
    budget,
    count_scalar,
    junk,
    near_hover,
    real_range,
    scalar,
    vector,
)
from hypothesis import given
from hypothesis import strategies as st

from hexa_gym.controllers import (
    SMESO,
    ADRCPolicy,
    FeedbackGains,
    LinearESO,
    ObserverGains,
    PDPolicy,
    SMCGains,
    SMCPolicy,
)
from hexa_gym.model.params import HexarotorParams

pytestmark = FUZZ_MARKS


# ----------------------------------------------------------------------------- controllers
feedback_gains = st.one_of(
    st.sampled_from(["default", "paper", "bogus", 3, None]),
    st.builds(lambda kp, kd: FeedbackGains(kp, kd), st.just((9.0,) * 6), st.just((6.0,) * 6)),
)
policy_common = {
    "params": st.sampled_from([None, NOMINAL, HexarotorParams(mass=2.5), {"mass": 2.0}]),
    "control_hz": scalar(real_range(10.0, 2000.0)),
    "control_dt": st.one_of(st.none(), scalar(real_range(5e-4, 0.1))),
    "action_mode": st.sampled_from(["speeds", "wrench", "thrust", None]),
    "dtype": st.sampled_from(
        [np.float64, np.float32, "float32", np.int8, np.uint8, np.complex128, "bogus", None, bool]
    ),
}
CONTROLLERS: dict[str, tuple[Callable, dict]] = {
    "PDPolicy": (PDPolicy, {"gains": feedback_gains, **policy_common}),
    "SMCPolicy": (
        SMCPolicy,
        {
            "gains": st.sampled_from(["default", "bogus", SMCGains(), 3]),
            "feedforward": st.one_of(st.booleans(), junk),
            **policy_common,
        },
    ),
    "ADRCPolicy": (
        ADRCPolicy,
        {
            "gains": feedback_gains,
            "observer_gains": st.sampled_from([None, ObserverGains(), 0.03]),
            "observer": st.sampled_from(["smeso", "linear", "kalman", None]),
            "observer_on_after_s": scalar(real_range(0.0, 5.0)),
            "gravity_prior": st.one_of(st.booleans(), junk),
            **policy_common,
        },
    ),
    "FeedbackGains": (FeedbackGains, {"kp": vector(6, real_range(0.0, 200.0)), "kd": vector(6, real_range(0.0, 50.0))}),
    "ObserverGains": (
        ObserverGains,
        {
            "eps": scalar(real_range(1e-3, 0.1)),
            "k": vector(3, real_range(0.0, 0.1)),
            "coefficients": vector(3, real_range(0.5, 5.0)),
            "substeps": count_scalar(st.integers(1, 4)),
            "boundary_layer": scalar(real_range(1e-4, 0.01)),
        },
    ),
    "SMCGains": (
        SMCGains,
        {
            "kp": vector(6, real_range(0.0, 3000.0)),
            "kd": vector(6, real_range(0.0, 5000.0)),
            "lam": vector(6, real_range(0.1, 30.0)),
            "phi": vector(6, real_range(0.01, 2.0)),
            "switching": st.sampled_from(["sat", "sign", "tanh", None]),
        },
    ),
    "SMESO": (
        SMESO,
        {
            "gains": st.sampled_from([None, ObserverGains(), "x"]),
            "dt": scalar(real_range(1e-4, 0.05)),
            "n_channels": count_scalar(st.integers(1, 12)),
            "angle_channels": st.one_of(st.just((3, 4, 5)), st.lists(st.integers(-2, 8), max_size=3), junk),
        },
    ),
    "LinearESO": (
        LinearESO,
        {
            "gains": st.sampled_from([None, ObserverGains(), "x"]),
            "dt": scalar(real_range(1e-4, 0.05)),
            "n_channels": count_scalar(st.integers(1, 12)),
            "angle_channels": st.one_of(st.just((3, 4, 5)), st.lists(st.integers(-2, 8), max_size=3)),
        },
    ),
}


def _check_controller(name: str, data: st.DataObject) -> None:
    cls, optional = CONTROLLERS[name]
    kwargs = data.draw(st.fixed_dictionaries({}, optional=optional), label="kwargs")
    ok, policy = attempt(lambda: cls(**kwargs), inspect.signature(cls).parameters)
    if ok and hasattr(policy, "predict"):
        obs = np.zeros(30)
        obs[2] = obs[14] = 1.0
        action, _ = policy.predict(obs)
        assert_finite(action, "action")


@pytest.mark.parametrize("name", list(CONTROLLERS))
@budget(80)
@given(data=st.data())
def test_controller_constructors(name, data):
    _check_controller(name, data)


observations = st.one_of(
    st.lists(real_range(-0.5, 0.5), min_size=30, max_size=30).map(near_hover),
    hnp.arrays(np.float64, 30),
    hnp.arrays(np.float64, st.sampled_from([(2, 30), (1, 30), (29,), (30, 1), (0, 30)]), elements=real_range(-1, 1)),
    st.lists(st.one_of(real_range(-1, 1), junk), min_size=30, max_size=30),
    hnp.arrays(np.complex128, 30, elements=st.just(1 + 1j)),
    junk,
)
episode_starts = st.one_of(
    st.none(), st.booleans(), st.lists(st.booleans(), max_size=3), st.just(np.array([True, False])), junk
)
POLICIES = [(n, m) for n in ("PDPolicy", "SMCPolicy", "ADRCPolicy") for m in ("speeds", "wrench")]


def _check_predict(name: str, mode: str, obs: Any, episode_start: Any) -> None:
    policy = CONTROLLERS[name][0](action_mode=mode)
    ok, out = attempt(lambda: policy.predict(obs, episode_start=episode_start), ["observation", "episode_start"])
    if ok:
        action = np.asarray(out[0])
        assert_finite(action, "action")
        if mode == "speeds":
            assert np.all((action >= 0) & (action <= NOMINAL.omega_max)), f"speeds outside [0, omega_max]: {action}"


@pytest.mark.parametrize(("name", "mode"), list(POLICIES))
@budget(150)
@given(obs=observations, episode_start=episode_starts)
def test_controller_predict(name, mode, obs, episode_start):
    _check_predict(name, mode, obs, episode_start)


# ----------------------------------------------------------------------------- regressions of other branches
def test_observer_gains_accept_numpy_scalars():
    # issue 11 #5: controllers/gains.py checks isinstance(eps, (int, float)), which np.float32 is not
    # (fix: hexa_gym.validation.positive("eps", eps, "s"), as HexarotorParams does).
    gains = ObserverGains(eps=np.float32(0.03), boundary_layer=np.float64(1e-3), substeps=np.int64(2))
    # the linear gains are beta_j = a_j / eps^j with the default a = (3, 3, 1)
    np.testing.assert_allclose(gains.beta, [3 / 0.03, 3 / 0.03**2, 1 / 0.03**3], rtol=1e-6)
