"""Constructors that read the env also read its sensor (issue 19, item 8): ``ADRCPolicy.from_env`` and
``SMCPolicy.from_env`` tune for a ``SensorNoise`` in the wrapper chain, keep explicit gains (and warn when those
are predicted to saturate the rotors), record the choice in ``policy.tuning`` and the report; the evaluation's
factories are the same code path."""

from __future__ import annotations

import dataclasses
import warnings

import gymnasium as gym
import numpy as np
import pytest

import hexa_gym  # noqa: F401  (registers the env)
from hexa_gym.controllers import ADRCPolicy, ObserverGains, SMCGains, SMCPolicy
from hexa_gym.disturbances.sensing import SensingModel
from hexa_gym.task.trajectories import Hover
from hexa_gym.wrappers import SensorNoise, WindBlow

ROTORS_DELAYED = dataclasses.replace(SensingModel.preset("rotors"), delay_s=0.02, rate_hz=50.0)
"""The issue's sensor: RotorS noise, 20 ms old, at 50 Hz."""


def _env(model: SensingModel | None, duration: float = 1.5) -> gym.Env:
    """Hold (1, 1, 2) m under eq. 42's wind (from 0.5 s), with the given sensing (None: the default SensorNoise)."""
    env = gym.make(
        "TiltedHexarotor-v0", task=Hover((1.0, 1.0, 2.0)), duration=duration, initial_state={"position": [1, 1, 2]}
    )
    env = WindBlow(env, start=0.5)
    return SensorNoise(env) if model is None else SensorNoise(env, model=model)


def _fly(env: gym.Env, policy) -> tuple[bool, float]:
    """(terminated, fraction of steps with a rotor at a limit)."""
    obs, _ = env.reset(seed=0)
    start, saturated = True, []
    while True:
        action, _ = policy.predict(obs, episode_start=start)
        start = False
        obs, _, terminated, truncated, info = env.step(action)
        saturated.append(bool(np.any(info["saturated"])))
        if terminated or truncated:
            return terminated, float(np.mean(saturated))


def test_sensing_model_of_lives_in_the_wrappers_and_stays_importable_from_the_evaluation() -> None:
    from hexa_gym.evaluation import sensing_model_of as from_evaluation
    from hexa_gym.evaluation.policies import sensing_model_of as from_policies
    from hexa_gym.wrappers.sensing import sensing_model_of

    assert from_evaluation is sensing_model_of and from_policies is sensing_model_of
    env = _env(ROTORS_DELAYED)
    assert sensing_model_of(env) == ROTORS_DELAYED
    assert sensing_model_of(env.env) is None  # below the SensorNoise
    assert sensing_model_of(SensorNoise(gym.make("TiltedHexarotor-v0"), preset="ideal")) is None


@pytest.fixture(scope="module")
def tuned() -> tuple[gym.Env, ADRCPolicy]:
    """The issue's env and ``ADRCPolicy.from_env`` on it (tuned once for the module)."""
    env = _env(ROTORS_DELAYED)
    return env, ADRCPolicy.from_env(env)


def test_from_env_under_the_delayed_50_hz_sensor_tunes_and_holds(tuned) -> None:
    """The issue's case: with eps = 0.03 s the loop is predicted unstable (a long flight crashes) and the rotors sit
    at a limit in most steps; from_env tunes eps for the sensor it finds and holds with the rotors at a limit in few
    steps (1.5 s of flight each)."""
    env, policy = tuned
    assert policy.tuning.model == ROTORS_DELAYED and "wrapper chain" in policy.tuning.reason
    assert policy.observer_gains.eps == policy.tuning.value > 0.03
    terminated, saturated = _fly(env, policy)
    assert not terminated and saturated < 0.1
    with pytest.warns(RuntimeWarning, match=r"given eps_s = 0.03 gives an unstable sampled loop"):
        explicit = ADRCPolicy.from_env(env, observer_gains=ObserverGains())
    assert explicit.observer_gains.eps == 0.03 and not explicit.tuning.chosen.stable
    assert "explicit observer_gains" in explicit.tuning.reason
    _, saturated_explicit = _fly(env, explicit)
    assert saturated_explicit > 0.5  # what the warning predicted


def test_explicit_eps_under_the_default_sensor_warns_with_the_thrust_noise_and_the_bound() -> None:
    from hexa_gym.controllers.tuning import THRUST_SIGMAS
    from hexa_gym.model.params import HexarotorParams

    bound = HexarotorParams().hover_thrust / THRUST_SIGMAS
    with pytest.warns(RuntimeWarning, match=rf"rotor-thrust noise of [0-9.]+ N std, above .* = {bound:.3g} N"):
        policy = ADRCPolicy.from_env(_env(None), observer_gains=ObserverGains())
    assert policy.tuning.chosen.stable and policy.tuning.chosen.thrust_std_n * THRUST_SIGMAS > 3 * bound


@pytest.mark.slow
def test_from_env_is_the_evaluation_factory_and_from_env_for_sensing(tuned) -> None:
    """One code path: the built-in factories give what from_env_for_sensing gave (their numbers do not move)."""
    from hexa_gym.evaluation import policies  # noqa: F401  (registers the built-in factories)
    from hexa_gym.evaluation.registry import get_policy

    env, mine = tuned
    factory = get_policy("adrc").factory(env, 0.0)
    assert mine.observer_gains == factory.observer_gains and mine.gains == factory.gains
    assert factory.observer_gains == ADRCPolicy.from_env_for_sensing(env, ROTORS_DELAYED).observer_gains
    smc = get_policy("smc").factory(env, 0.0)
    assert smc.gains == SMCPolicy.from_env_for_sensing(env, ROTORS_DELAYED).gains
    assert smc.gains.phi == (smc.tuning.value,) * 6 and "wrapper chain" in smc.tuning.reason


def test_without_a_sensor_from_env_keeps_the_defaults() -> None:
    for env in (gym.make("TiltedHexarotor-v0"), SensorNoise(gym.make("TiltedHexarotor-v0"), preset="ideal")):
        adrc, smc = ADRCPolicy.from_env(env), SMCPolicy.from_env(env)
        assert adrc.tuning is None and adrc.observer_gains == ObserverGains()
        assert smc.tuning is None and smc.gains == SMCGains.scaled_to_authority()


def test_explicit_smc_gains_are_kept_scored_and_warned_when_unstable() -> None:
    env = _env(ROTORS_DELAYED)
    given = SMCGains.scaled_to_authority()
    with pytest.warns(RuntimeWarning, match=r"given phi = 1 gives an unstable sampled loop"):
        smc = SMCPolicy.from_env(env, gains=given)
    assert smc.gains == given and not smc.tuning.chosen.stable
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # sign switching has no boundary layer to score: kept, silently
        assert SMCPolicy.from_env(env, gains="paper").tuning is None


def test_the_report_shows_the_sensing_model_the_value_and_why(tuned) -> None:
    from hexa_gym.evaluation.policies import describe_policy

    out = describe_policy(tuned[1])["tuned_for_sensing"]
    assert out["parameter"] == "eps_s" and out["value"] > 0.03
    assert out["sensing_model"]["delay_s"] == 0.02 and out["sensing_model"]["rate_hz"] == 50.0
    np.testing.assert_allclose(out["sensing_model"]["sigma_x1"], np.sqrt(ROTORS_DELAYED.variance_x1), rtol=1e-5)
    assert "wrapper chain" in out["reason"] and out["predicted_admissible"] is True
