"""Disturbance wrappers on the real ``TiltedHexarotor-v0`` (PyBullet)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from hexa_gym.disturbances.schedules import payload_force, wind_blow_force, wind_shear_force
from hexa_gym.task.observation import VELOCITY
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


@pytest.fixture
def env():
    e = gym.make("TiltedHexarotor-v0")
    yield e
    e.close()


def test_acceleration_jump_equals_force_over_mass(env: gym.Env, hover_action: np.ndarray) -> None:
    """Open-loop hover is an equilibrium; a force switched on at 0.2 s accelerates by F / m."""
    force = np.array([1.0, -0.5, 0.8])
    wrapped = WrenchSchedule(env, table=[(0.2, force)])
    obs, _ = wrapped.reset(seed=0)
    dt = env.unwrapped.control_dt
    v = [obs[VELOCITY]]
    for _ in range(60):
        v.append(wrapped.step(hover_action)[0][VELOCITY])
    acc = np.diff(np.array(v), axis=0) / dt
    k = int(round(0.2 / dt))  # the first step with the force
    assert_allclose(acc[k - 1], 0.0, atol=1e-6)
    assert_allclose(acc[k + 1] - acc[k - 2], force / env.unwrapped.params.mass, rtol=1e-4, atol=1e-6)


def test_payload_mass_accelerates_by_weight_over_total_mass(env: gym.Env, hover_action: np.ndarray) -> None:
    """Hover thrust holds the nominal mass; with the load on, a_z = m g / (m + m_p) - g."""
    wrapped = PayloadMass(env, start=0.1, duration=0.1)
    obs, _ = wrapped.reset(seed=0)
    dt = env.unwrapped.control_dt
    v = [obs[VELOCITY]]
    for _ in range(60):
        v.append(wrapped.step(hover_action)[0][VELOCITY])
    az = np.diff(np.array(v), axis=0)[:, 2] / dt
    m, mp, g = env.unwrapped.params.mass, 5.0 / 9.81, env.unwrapped.params.g
    on, off = int(round(0.1 / dt)), int(round(0.2 / dt)) + 1  # first loaded step, first unloaded one
    assert_allclose(az[on - 1], 0.0, atol=1e-6)
    assert_allclose(az[on:off], m * g / (m + mp) - g, rtol=1e-4)
    assert_allclose(az[off], 0.0, atol=1e-6)
    assert env.unwrapped.true_params == env.unwrapped.params


def test_stacked_paper_disturbances_sum_on_the_real_env(env: gym.Env, hover_action: np.ndarray) -> None:
    wrapped = Payload(WindBlow(WindShear(env, start=0.0), start=0.0), start=0.1, duration=0.1)
    wrapped.reset(seed=0)
    dt = env.unwrapped.control_dt
    for k in range(75):
        t = env.unwrapped.sim_time
        _, _, _, _, info = wrapped.step(hover_action)
        expected = (
            wind_shear_force(t, start=0.0) + wind_blow_force(t, start=0.0) + payload_force(t, start=0.1, duration=0.1)
        )
        assert_allclose(info["disturbance"]["force_world"], expected, atol=1e-12)
        assert_allclose(info["external_force_world"], expected, atol=1e-12)
        assert_allclose(info["sim_time"], (k + 1) * dt)


def test_fault_randomization_and_payload_mass_leave_nominal_params(env: gym.Env, hover_action: np.ndarray) -> None:
    nominal = env.unwrapped.params
    randomized = ParameterRandomization(PayloadMass(env, start=0.02), mass=0.1, inertia=0.2)
    wrapped = MotorFault(randomized, rotor=5, fraction=0.25, start=0.04)
    _, info = wrapped.reset(seed=4)
    drawn = info["disturbance"]["sources"]["ParameterRandomization"]["true_params"]
    assert env.unwrapped.true_params == drawn != nominal
    for _ in range(15):
        _, _, term, _, info = wrapped.step(hover_action)
        assert not term
    true = env.unwrapped.true_params
    assert_allclose(true.mass, drawn.mass + 5.0 / 9.81)
    assert_allclose(env.unwrapped.rotor_effectiveness, [1, 1, 1, 1, 1, 0.75])
    assert env.unwrapped.params is nominal
    assert info["disturbance"]["sources"]["MotorFault"]["active"]


def test_noise_and_dryden_are_deterministic_on_the_real_env(hover_action: np.ndarray) -> None:
    def trace(seed: int) -> np.ndarray:
        e = SensorNoise(DrydenWind(gym.make("TiltedHexarotor-v0")))
        obs, _ = e.reset(seed=seed)
        rows = [obs]
        for _ in range(20):
            obs, _, _, _, info = e.step(hover_action)
            rows.append(np.concatenate([obs, info["disturbance"]["force_world"]]))
        e.close()
        return np.concatenate(rows)

    a = trace(5)
    assert_array_equal(a, trace(5))
    assert not np.array_equal(a, trace(6))


def test_wrapped_spec_records_constructor_args(env: gym.Env) -> None:
    wrapped = WindShear(env, amplitude=0.3)
    spec = wrapped.spec
    assert spec is not None
    assert spec.additional_wrappers[-1].kwargs["amplitude"] == 0.3


def test_gymnasium_check_env_passes_on_a_wrapped_stack() -> None:
    """Wind + payload + fault + randomization + RotorS-like sensing still pass Gymnasium's checker
    (fresh info objects every call, deterministic reset with a seed)."""
    from gymnasium.utils.env_checker import check_env

    env = gym.make("TiltedHexarotor-v0")
    env = PayloadMass(WindShear(env, start=0.0), start=0.0)
    env = ParameterRandomization(MotorFault(DrydenWind(env), rotor=1, fraction=0.3))
    env = SensorNoise(env, preset="rotors")
    check_env(env, skip_render_check=True)
    env.close()


def test_rotors_preset_on_the_real_env_holds_for_measurement_periods(hover_action: np.ndarray) -> None:
    """At 250 Hz control, the 100 Hz preset delivers a new measurement at steps ceil(2.5 m)."""
    env = SensorNoise(gym.make("TiltedHexarotor-v0"), preset="rotors")
    obs, _ = env.reset(seed=0)
    rows = [obs]
    for _ in range(20):
        rows.append(env.step(hover_action)[0])
    env.close()
    x = np.array(rows)[:, 0]
    changes = [k for k in range(1, 21) if x[k] != x[k - 1]]
    assert changes == [3, 5, 8, 10, 13, 15, 18, 20]
