"""The sensing model (hexa_gym.disturbances.sensing) and SensorNoise: noise statistics, delay, rate, layout."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from hexa_gym.disturbances.sensing import PRESETS, SensingModel
from hexa_gym.protocol import HEXA_GYM_LAYOUT
from hexa_gym.wrappers import SensorNoise


class SignalEnv(gym.Env):
    """Observation = the step index k in every x1, x2 entry (0..11) and -1 in the reference part.

    Not a protocol env: SensorNoise needs none, only the layout and the control step.
    """

    observation_layout = HEXA_GYM_LAYOUT

    def __init__(self, control_dt: float = 0.01, signal: float = 1.0) -> None:
        self.control_dt = control_dt
        self.signal = signal
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (30,), np.float64)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float64)
        self._k = 0

    def _obs(self) -> np.ndarray:
        return np.concatenate([np.full(12, self.signal * self._k), -np.ones(18)])

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self._k = 0
        return self._obs(), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        self._k += 1
        return self._obs(), 0.0, False, False, {}


def observed(env: gym.Env, n: int, seed: int = 0) -> tuple[np.ndarray, list[dict]]:
    """Observations of reset and ``n`` steps, shape (n + 1, 30), and the infos."""
    obs, info = env.reset(seed=seed)
    rows, infos = [obs], [info]
    for _ in range(n):
        obs, _, _, _, info = env.step(np.zeros(1))
        rows.append(obs)
        infos.append(info)
    return np.array(rows), infos


# ------------------------------------------------------------------ the model
def test_total_variance_is_gaussian_plus_uniform() -> None:
    m = SensingModel(std_x1=0.02, uniform_x1=(0.03, 0, 0, 0, 0, 0.06), std_x2=(0, 0, 0, 0, 0, 0.5), uniform_x2=0.3)
    assert_allclose(m.variance_x1, [4e-4 + 3e-4, 4e-4, 4e-4, 4e-4, 4e-4, 4e-4 + 12e-4])  # 0.03^2/3, 0.06^2/3
    assert_allclose(m.variance_x2, [0.03] * 5 + [0.25 + 0.03])  # 0.3^2 / 3 = 0.03
    assert_allclose(m.total_std, np.sqrt(np.concatenate([m.variance_x1, m.variance_x2])))


def test_presets_have_their_documented_figures() -> None:
    r = SensingModel.preset("rotors")
    assert_allclose(r.std_x1, [0.01] * 3 + [0.017] * 3)
    assert_allclose(r.std_x2, [0.01] * 6)
    assert (r.delay_s, r.rate_hz) == (0.0, 100.0)
    m = SensingModel.preset("mocap")
    assert np.all(m.std_x1[:3] < 1e-3)  # sub-millimetre
    assert_allclose(m.std_x1[3:], math.radians(0.1), rtol=0.03)  # about 0.1 deg
    assert (m.delay_s, m.rate_hz) == (0.008, 100.0)
    assert SensingModel.preset("ideal").is_ideal and not r.is_ideal
    assert set(PRESETS) >= {"ideal", "rotors", "mocap"}
    for fn in PRESETS.values():
        assert fn.__doc__ and len(fn.__doc__) > 40


BAD_MODELS = [
    ({"delay_s": -0.01}, r"delay_s must be in \[0, 10\] s"),
    ({"delay_s": 3600.0}, r"delay_s must be in \[0, 10\] s"),
    ({"delay_s": 10**400}, "delay_s is too large"),
    ({"delay_s": math.nan}, "delay_s must be in"),
    ({"rate_hz": -5.0}, r"rate_hz must be in \(0, inf\) Hz"),
    ({"rate_hz": 0.0}, r"rate_hz must be in \(0, inf\) Hz"),
    ({"rate_hz": "fast"}, "rate_hz must be a real number"),
    ({"std_x1": math.nan}, "std_x1 must be finite"),
    ({"std_x2": -0.1}, r"std_x2 must be in \[0, inf\)"),
    ({"uniform_x1": (0, 0, 0, 0, 0, -1)}, r"uniform_x1 must be in \[0, inf\)"),
    ({"uniform_x2": (0.1, 0.2)}, r"uniform_x2 must be a scalar or have shape \(6,\)"),
    ({"bias_x1": math.inf}, "bias_x1 must be finite"),
    ({"bias_x2": "x"}, "bias_x2 must be a number or 6 numbers"),
]


@pytest.mark.parametrize(("kwargs", "match"), BAD_MODELS, ids=[str(b[0]) for b in BAD_MODELS])
def test_bad_model_raises_value_error_naming_the_argument(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        SensingModel(**kwargs)


def test_unknown_preset_is_rejected() -> None:
    with pytest.raises(ValueError, match=r"preset must be one of \['ideal', 'mocap', 'rotors'\]"):
        SensingModel.preset("vicon")
    with pytest.raises(ValueError, match="preset must be one of"):
        SensorNoise(SignalEnv(), preset="gps")


def test_model_is_frozen_and_comparable() -> None:
    m = SensingModel.preset("rotors")
    with pytest.raises(AttributeError):
        m.delay_s = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        m.std_x1[0] = 1.0  # read-only array
    assert m == SensingModel.preset("rotors") != m.replace(delay_s=0.02)
    with pytest.raises(ValueError, match="unknown SensingModel field"):
        m.replace(latency=0.1)


# ------------------------------------------------------------------ delay and rate: exact
def test_delay_shifts_a_known_signal_by_whole_steps() -> None:
    env = SensorNoise(SignalEnv(0.01), std_x1=0, std_x2=0, delay_s=0.03)
    obs, infos = observed(env, 20)
    k = np.arange(21)
    expected = np.maximum(k - 3, 0)  # the state of 3 steps earlier; the reset state until then
    assert_array_equal(obs[:, :12], np.repeat(expected[:, None], 12, axis=1))
    assert_array_equal(obs[:, 12:], -1.0)  # the reference is never touched
    assert_allclose([i["disturbance"]["sources"]["SensorNoise"]["measurement_age_s"] for i in infos],
                    np.minimum(k, 3) * 0.01)  # fmt: skip


def test_rate_holds_each_measurement_for_whole_periods() -> None:
    env = SensorNoise(SignalEnv(0.01), std_x1=0, std_x2=0, rate_hz=25.0)  # every 4th control step
    obs, _ = observed(env, 20)
    expected = 4 * (np.arange(21) // 4)
    assert_array_equal(obs[:, 0], expected)


def test_delay_and_rate_together() -> None:
    env = SensorNoise(SignalEnv(0.01), std_x1=0, std_x2=0, delay_s=0.02, rate_hz=20.0)  # 2 steps old, every 5th
    obs, _ = observed(env, 30)
    k = np.arange(31)
    expected = 5 * (np.maximum(k - 2, 0) // 5)
    assert_array_equal(obs[:, 6], expected)


def test_rate_that_does_not_divide_the_control_rate() -> None:
    """100 Hz measurements at 250 Hz control: the m-th measurement is taken at the first step
    k with k * 4 ms >= m * 10 ms, i.e. k = ceil(2.5 m): steps 0, 3, 5, 8, 10, 13, 15, ..."""
    env = SensorNoise(SignalEnv(0.004), std_x1=0, std_x2=0, rate_hz=100.0)
    obs, _ = observed(env, 40)
    sample_steps = [math.ceil(2.5 * m) for m in range(17)]
    expected = [max(s for s in sample_steps if s <= k) for k in range(41)]
    assert_array_equal(obs[:, 0], expected)


def test_held_measurement_keeps_its_noise() -> None:
    env = SensorNoise(SignalEnv(0.01, signal=0.0), std_x1=1.0, std_x2=1.0, rate_hz=25.0)
    obs, _ = observed(env, 39)
    blocks = obs[:, :12].reshape(10, 4, 12)
    assert_array_equal(blocks, np.repeat(blocks[:, :1], 4, axis=1))  # constant within each period
    assert np.all(np.diff(blocks[:, 0, 0]) != 0)  # new noise every period


BAD_WRAPPERS = [
    ({"rate_hz": 200.0}, r"rate_hz must be at most the control rate 100 Hz"),
    ({"delay_s": 0.015}, r"delay_s must be a whole number of control steps of 0.01 s"),
    ({"delay_s": -1.0}, r"delay_s must be in \[0, 10\]"),
    ({"std_x1": -1.0}, r"std_x1 must be in \[0, inf\)"),
    ({"model": SensingModel(), "preset": "ideal"}, "at most one of model and preset"),
    ({"x1_indices": slice(0, 6)}, "give both x1_indices and x2_indices"),
    ({"x1_indices": [0, 1, 2], "x2_indices": slice(6, 12)}, "x1_indices must select 6 entries"),
    ({"x1_indices": slice(0, 6), "x2_indices": [5, 6, 7, 8, 9, 10]}, "12 distinct entries"),
    ({"x1_indices": slice(0, 6), "x2_indices": range(30, 36)}, r"x2_indices must be in \[0, 29\]"),
    ({"control_dt": -0.01}, r"control_dt must be in \(0, inf\) s"),
]


@pytest.mark.parametrize(("kwargs", "match"), BAD_WRAPPERS, ids=[str(b[0]) for b in BAD_WRAPPERS])
def test_bad_sensor_noise_arguments(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        SensorNoise(SignalEnv(0.01), **kwargs)


def test_model_must_be_a_sensing_model() -> None:
    with pytest.raises(TypeError, match="model must be a hexa_gym.disturbances.sensing.SensingModel"):
        SensorNoise(SignalEnv(), model={"std_x1": 0.1})


def test_delay_without_a_control_step_is_rejected() -> None:
    env = SignalEnv()
    del env.control_dt
    with pytest.raises(ValueError, match="needs the control step: pass control_dt"):
        SensorNoise(env, delay_s=0.01)
    assert SensorNoise(env, delay_s=0.01, control_dt=0.005).sensor.delay == 2


# ------------------------------------------------------------------ statistics of the presets
@pytest.mark.parametrize("name", ["rotors", "mocap"])
def test_preset_statistics_over_a_long_run(name: str) -> None:
    """At 250 Hz control: noise std per channel within 10 % of the model's total std and a
    zero mean over 20000 measurements; measurements arrive at the preset's rate, as old as its delay."""
    model = SensingModel.preset(name)
    dt = 0.004
    env = SensorNoise(SignalEnv(dt, signal=0.0), model=model)
    n_steps = int(20000 * (1.0 / model.rate_hz) / dt) + 10
    obs, infos = observed(env, n_steps, seed=7)
    ages = np.array([i["disturbance"]["sources"]["SensorNoise"]["measurement_age_s"] for i in infos])
    fresh = np.flatnonzero(np.isclose(ages, model.delay_s))[1:]  # steps where a new measurement arrived
    assert_allclose(len(fresh) / (n_steps * dt), model.rate_hz, rtol=1e-3)
    noise = obs[fresh, :12]
    assert len(noise) >= 19990
    assert_allclose(noise.std(axis=0), model.total_std, rtol=0.10)
    assert np.all(np.abs(noise.mean(axis=0)) < 4 * model.total_std / math.sqrt(len(noise)))


def test_uniform_noise_is_bounded_with_variance_h2_over_3() -> None:
    h = np.array([0.01, 0.02, 0.03, 0.1, 0.2, 0.3])
    env = SensorNoise(SignalEnv(signal=0.0), std_x1=0, std_x2=0, uniform_x1=h, uniform_x2=h[::-1], bias_x2=0.5)
    obs, _ = observed(env, 20000, seed=1)
    x1, x2 = obs[:, :6], obs[:, 6:12] - 0.5
    assert np.all(np.abs(x1) <= h) and np.all(np.abs(x2) <= h[::-1])
    assert_allclose(x1.std(axis=0), h / math.sqrt(3), rtol=0.03)
    assert_allclose(x2.std(axis=0), h[::-1] / math.sqrt(3), rtol=0.03)


# ------------------------------------------------------------------ layout
class FlatForeignEnv(SignalEnv):
    """A foreign flattened observation: pos (3), quaternion (4), vel (3), body rates (3), rpy (3)."""

    observation_layout = None  # declares nothing

    def __init__(self) -> None:
        super().__init__()
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (16,), np.float64)

    def _obs(self) -> np.ndarray:
        return np.array([0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0], dtype=float)


def test_foreign_observation_without_layout_is_rejected() -> None:
    with pytest.raises(ValueError, match="pass x1_indices and x2_indices"):
        SensorNoise(FlatForeignEnv())


def test_explicit_indices_perturb_only_those_entries() -> None:
    pos, rpy, vel, rates = [0, 1, 2], [13, 14, 15], [7, 8, 9], [10, 11, 12]
    env = SensorNoise(FlatForeignEnv(), std_x1=0.01, std_x2=0.02, x1_indices=pos + rpy, x2_indices=vel + rates)
    obs, _ = observed(env, 200)
    clean = FlatForeignEnv()._obs()
    assert_array_equal(obs[:, 3:7], np.tile(clean[3:7], (201, 1)))  # the quaternion keeps |q| = 1
    changed = obs - clean
    assert_allclose(changed[:, pos + rpy].std(axis=0), 0.01, rtol=0.2)
    assert_allclose(changed[:, vel + rates].std(axis=0), 0.02, rtol=0.2)


def test_declared_layout_is_not_trusted_through_a_reshaping_wrapper() -> None:
    stacked = gym.wrappers.TransformObservation(
        SignalEnv(), lambda o: np.concatenate([o, o]), gym.spaces.Box(-np.inf, np.inf, (60,), np.float64)
    )
    with pytest.raises(ValueError, match=r"SignalEnv declares observation_layout for observations of shape \(30,\)"):
        SensorNoise(stacked)
    SensorNoise(stacked, x1_indices=slice(30, 36), x2_indices=slice(36, 42))  # explicit: fine


def test_non_box_observation_is_rejected() -> None:
    env = SignalEnv()
    env.observation_space = gym.spaces.Dict({"a": gym.spaces.Box(-1, 1, (30,))})
    with pytest.raises(ValueError, match="flat Box observation"):
        SensorNoise(env)


def test_noise_does_not_touch_the_env_generator() -> None:
    env = SignalEnv()
    wrapped = SensorNoise(env, preset="rotors", control_dt=0.01)
    wrapped.reset(seed=3)
    before = env.np_random.bit_generator.state
    for _ in range(10):
        wrapped.step(np.zeros(1))
    assert env.np_random.bit_generator.state == before
