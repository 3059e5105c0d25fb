"""Vector wrappers: the same disturbance as the single-env wrappers, per vehicle, each with its own stream."""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_allclose

from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv
from hexa_gym.params import HexarotorParams
from hexa_gym.vector import TiltedHexarotorVectorEnv
from hexa_gym.vector.wrappers import (
    VectorMotorFault,
    VectorParameterRandomization,
    VectorPayload,
    VectorSensorNoise,
    VectorWindBlow,
    VectorWindShear,
    VectorWrenchSchedule,
)
from hexa_gym.wrappers import ParameterRandomization, SensorNoise, WindShear

P = HexarotorParams()


def hover(n):
    return np.full((n, 6), P.hover_speed)


def test_wind_shear_pushes_like_the_single_env_wrapper():
    """Open loop at hover, eq. 41 from t = 0: both engines drift alike (same force at the same times)."""
    single = WindShear(TiltedHexarotorEnv(), start=0.0, duration=1.0)
    vector = VectorWindShear(TiltedHexarotorVectorEnv(2), start=0.0, duration=1.0)
    single.reset(seed=0)
    vector.reset(seed=0)
    for _ in range(50):
        o1, *_ = single.step(np.full(6, P.hover_speed))
        o2, *_ = vector.step(hover(2))
    assert_allclose(o2[:, :12], np.tile(o1[:12], (2, 1)), atol=1e-9)
    assert abs(o1[0]) > 1e-3  # 0.5 N for 0.2 s on 2.1 kg moves it about 5 mm
    single.close()


def test_schedules_follow_each_vehicles_own_time():
    """After an autoreset vehicle 1 is 3 steps behind vehicle 0; each sees the force of its own time."""
    envs = TiltedHexarotorVectorEnv(2, duration=1.0)
    wrapped = VectorWrenchSchedule(envs, lambda t: (t, 0.0, 0.0))
    wrapped.reset(seed=0)
    for _ in range(3):
        wrapped.step(hover(2))
    envs._steps[1] = 0  # as if vehicle 1 had just been reset
    wrapped.step(hover(2))
    assert_allclose(envs.external_wrench[0][:, 0], [3 / 250, 0.0])
    VectorWindBlow(envs).reset(seed=0)
    VectorPayload(envs).reset(seed=0)


def test_parameter_randomization_draws_what_a_single_env_with_seed_s_plus_i_draws():
    vector = VectorParameterRandomization(TiltedHexarotorVectorEnv(3), mass=0.2, inertia=0.3)
    vector.reset(seed=5)
    masses = vector.env.unwrapped.true_params.mass
    for i in range(3):
        single = ParameterRandomization(TiltedHexarotorEnv(), mass=0.2, inertia=0.3)
        _, info = single.reset(seed=5 + i)
        assert_allclose(masses[i], info["disturbance"]["sources"]["ParameterRandomization"]["true_params"].mass)
        single.close()
    assert len(set(masses.tolist())) == 3


def test_sensor_noise_per_vehicle_stream():
    std = [0.01] * 6 + [0.05] * 6
    vector = VectorSensorNoise(TiltedHexarotorVectorEnv(2), std=std)
    obs, _ = vector.reset(seed=7)
    for i in range(2):
        single = SensorNoise(TiltedHexarotorEnv(), std_x1=std[:6], std_x2=std[6:])
        o, _ = single.reset(seed=7 + i)
        assert_allclose(obs[i], o, atol=1e-12)
        single.close()


def test_motor_fault_switches_on_and_off_at_its_times():
    envs = TiltedHexarotorVectorEnv(2)
    fault = VectorMotorFault(envs, rotor=2, fraction=0.4, start=0.02, duration=0.02)
    fault.reset(seed=0)
    eff = []
    for _ in range(12):
        fault.step(hover(2))
        eff.append(envs.rotor_effectiveness[:, 2].copy())
    eff = np.array(eff)
    # control step k starts at t = k / 250: on at k = 5 (t = 0.02 s), off after t > 0.04 s (k = 11)
    assert_allclose(eff[:5], 1.0)
    assert_allclose(eff[5:11], 0.6)
    assert_allclose(eff[11:], 1.0)


def test_dryden_wind_matches_the_single_env_wrapper_per_vehicle():
    """Vehicle i under VectorDrydenWind flies as a single env under DrydenWind reset with seed s + i."""
    from hexa_gym.vector.wrappers import VectorDrydenWind
    from hexa_gym.wrappers import DrydenWind

    vector = VectorDrydenWind(TiltedHexarotorVectorEnv(2), w20=8.0)
    obs, _ = vector.reset(seed=11)
    for _ in range(100):
        obs, *_ = vector.step(hover(2))
    for i in range(2):
        single = DrydenWind(TiltedHexarotorEnv(), w20=8.0)
        single.reset(seed=11 + i)
        for _ in range(100):
            o, *_ = single.step(np.full(6, P.hover_speed))
        assert_allclose(obs[i, :12], o[:12], atol=1e-9)
        single.close()
    assert np.linalg.norm(obs[0, :3] - obs[1, :3]) > 1e-3  # each vehicle its own gusts
