"""Noise propagation through the sampled loop and the tuning rules built on it (issue 9)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
from numpy.testing import assert_allclose

from hexa_gym.controllers import ADRCPolicy, ObserverGains, SMCPolicy
from hexa_gym.controllers.noise import ChannelNoise, discrete_lyapunov, predicted_error, refresh_pattern
from hexa_gym.controllers.tuning import channel_noises, choose_boundary_layer, choose_eps
from hexa_gym.disturbances.sensing import SensingModel
from hexa_gym.task.trajectories import Hover
from hexa_gym.wrappers import SensorNoise

DT = 1.0 / 250.0


def test_discrete_lyapunov_of_a_scalar_ar1():
    # x+ = a x + w, var(w) = q  ->  var(x) = q / (1 - a^2)
    P = discrete_lyapunov(np.array([[0.9]]), np.array([[2.0]]))
    assert_allclose(P[0, 0], 2.0 / (1 - 0.81), rtol=1e-10)
    with pytest.raises(ValueError, match="unstable"):
        discrete_lyapunov(np.array([[1.01]]), np.eye(1))


def test_refresh_pattern_of_a_100_hz_sensor_at_250_hz():
    # new samples at 0, 10, 20 ms -> first control steps at or after them: 0, 12, 20 ms (steps 0, 3, 5)
    assert refresh_pattern(100.0, DT) == (True, False, False, True, False)
    assert refresh_pattern(None, DT) == (True,)


def test_noise_scales_linearly_and_the_step_peak_grows_with_eps():
    beta = ObserverGains(eps=0.06).beta
    a = predicted_error(9.0, 6.0, DT, 0.0125, ChannelNoise(1e-4, 1e-4), beta)
    b = predicted_error(9.0, 6.0, DT, 0.0125, ChannelNoise(4e-4, 4e-4), beta)
    assert_allclose(b.noise_rms, 2.0 * a.noise_rms, rtol=1e-9)
    peaks = [predicted_error(9.0, 6.0, DT, 0.0125, ChannelNoise(), ObserverGains(eps=e).beta, step=0.25).step_peak
             for e in (0.03, 0.06, 0.12)]  # fmt: skip
    assert peaks[0] < peaks[1] < peaks[2]
    # a held 100 Hz measurement passes noise of the same variance less often: no more, no less than half
    held = predicted_error(9.0, 6.0, DT, 0.0125, ChannelNoise(1e-4, 1e-4, refresh=refresh_pattern(100.0, DT)), beta)
    assert held.radius < 1.0 and 0.3 * a.noise_rms < held.noise_rms < 3.0 * a.noise_rms


def _hover_rms(model: SensingModel, eps: float, seed: int, duration: float = 10.0) -> float:
    env = SensorNoise(
        gym.make("TiltedHexarotor-v0", task=Hover((0.0, 0.0, 2.0)), duration=duration, initial_state="air"),
        model=model,
    )
    policy = ADRCPolicy.from_env(env, observer="linear", observer_gains=ObserverGains(eps=eps))
    obs, _ = env.reset(seed=seed)
    errors, start, done = [], True, False
    while not done:
        action, _ = policy.predict(obs, episode_start=start)
        start = False
        obs, _, terminated, truncated, _ = env.step(action)
        assert not terminated
        done = truncated
        errors.append(env.unwrapped.true_state.position - np.array([0.0, 0.0, 2.0]))
    env.close()
    e = np.array(errors)[250:]  # after the first second
    return float(np.sqrt(np.mean(np.sum(e**2, axis=1))))


@pytest.mark.parametrize("scale", [0.5, 1.0])
def test_predicted_rms_matches_simulation_for_a_linear_eso(scale):
    """The Lyapunov prediction of the 3-D position RMS against the env, at two noise levels (within 20 %)."""
    base = SensingModel.preset("rotors")
    model = base.replace(std_x1=base.std_x1 * scale, std_x2=base.std_x2 * scale)
    eps = 0.1
    beta = ObserverGains(eps=eps).beta
    noises = channel_noises(model, DT)
    gains = ADRCPolicy().gains
    predicted = math.sqrt(
        sum(max(predicted_error(gains.kp[i], gains.kd[i], DT, tau, noises[i], beta).noise_rms for tau in (0.0125, 0.025))
            ** 2 for i in range(3))
    )  # fmt: skip
    simulated = np.mean([_hover_rms(model, eps, seed) for seed in (0, 1)])
    assert_allclose(simulated, predicted, rtol=0.2)


def test_for_sensing_picks_a_slower_observer_for_more_noise_and_the_default_for_none():
    eps = [ADRCPolicy.for_sensing(SensingModel.preset("rotors").replace(std_x1=s * SensingModel.preset("rotors").std_x1,
                                                                        std_x2=s * SensingModel.preset("rotors").std_x2))
           .observer_gains.eps for s in (0.5, 1.0, 2.0)]  # fmt: skip
    assert eps[0] < eps[1] < eps[2]
    assert ADRCPolicy.for_sensing("ideal").observer_gains.eps == ObserverGains().eps
    policy = ADRCPolicy.for_sensing("rotors")
    chosen = policy.tuning.chosen
    assert chosen.admissible and 3.0 * chosen.thrust_std_n <= policy.params.hover_thrust
    smc = SMCPolicy.for_sensing("rotors")
    assert smc.gains.phi == (smc.tuning.value,) * 6 and smc.tuning.chosen.stable


def test_for_sensing_bad_input_names_the_argument():
    with pytest.raises(ValueError, match="control_dt"):
        ADRCPolicy.for_sensing("rotors", control_dt=float("nan"))
    with pytest.raises(ValueError, match="control_dt"):
        ADRCPolicy.for_sensing("rotors", control_dt=-0.004)
    with pytest.raises(ValueError, match="step_n"):
        ADRCPolicy.for_sensing("rotors", design_step_n=float("nan"))
    with pytest.raises(ValueError, match="step_n"):
        choose_boundary_layer("rotors", step_n=-1.0)
    bad = SimpleNamespace(variance_x1=np.full(6, np.nan), variance_x2=np.zeros(6), delay_s=0.0, rate_hz=None)
    with pytest.raises(ValueError, match="variance_x1"):
        choose_eps(bad)
    neg = SimpleNamespace(variance_x1=np.zeros(6), variance_x2=np.zeros(6), delay_s=-0.01, rate_hz=None)
    with pytest.raises(ValueError, match="delay_s"):
        choose_eps(neg)
    with pytest.raises(ValueError, match="preset"):
        ADRCPolicy.for_sensing("gazebo")
    with pytest.raises(TypeError, match="model must be a SensingModel"):
        ADRCPolicy.for_sensing(0.01)


def test_channel_eps_observer_equals_one_observer_per_time_scale():
    from hexa_gym.controllers import SMESO

    eps = (0.06, 0.06, 0.035, 0.06, 0.06, 0.06)
    mixed = SMESO(ObserverGains(eps=0.06, channel_eps=eps), DT)
    slow, fast = SMESO(ObserverGains(eps=0.06), DT), SMESO(ObserverGains(eps=0.035), DT)
    rng = np.random.default_rng(0)
    for o in (mixed, slow, fast):
        o.reset(x1=np.zeros(6))
    for _ in range(50):
        y, bu = rng.normal(0, 0.01, 6), rng.normal(0, 0.1, 6)
        for o in (mixed, slow, fast):
            o.update(y, bu)
    assert_allclose(mixed.x3_hat[[0, 1, 3, 4, 5]], slow.x3_hat[[0, 1, 3, 4, 5]], rtol=1e-12, atol=1e-12)
    assert_allclose(mixed.x3_hat[2], fast.x3_hat[2], rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="channel_eps"):
        ObserverGains(channel_eps=(0.03, 0.03, -1.0, 0.03, 0.03, 0.03))


def test_rotors_tuning_gives_z_a_faster_observer_and_keeps_lateral_gains_within_authority():
    policy = ADRCPolicy.for_sensing("rotors")
    og = policy.observer_gains
    assert og.channel_eps is not None and og.channel_eps[2] < og.eps
    kp_lat = policy.gains.kp[0]
    assert (
        9.0 <= kp_lat and kp_lat * 0.1 <= 1.786
    )  # weakest lateral acceleration at hover, m/s^2 (docs/paper-notes.md#e8)
    given = ADRCPolicy.for_sensing("rotors", gains=ADRCPolicy().gains)
    assert given.gains == ADRCPolicy().gains  # explicit gains are kept, only eps is chosen
