"""DrydenWind and DrydenGust on the toy env of ``toy_env.py``: the spec, the filter statistics, the drag, and
the wrapper's own random stream."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from toy_env import ToyPointMassEnv

from hexa_gym.disturbances.turbulence import DrydenGust, dryden_low_altitude
from hexa_gym.wrappers import DrydenWind, ParameterRandomization, SensorNoise


def run(env: gym.Env, n: int, seed: int = 0) -> list[dict]:
    """Reset with ``seed``, hold the toy's nominal hover command for ``n`` steps, return the infos."""
    _, info = env.reset(seed=seed)
    infos = [info]
    for _ in range(n):
        infos.append(env.step(env.unwrapped.hover_action())[4])
    return infos


# ------------------------------------------------------------------------ Dryden
def test_dryden_spec_at_1000_ft_is_isotropic() -> None:
    w20 = 10.0
    s = dryden_low_altitude(1000 * 0.3048, w20)
    assert_allclose(s["sigma"], [0.1 * w20] * 3)  # 0.177 + 0.000823 * 1000 = 1
    assert_allclose(s["length"], [304.8] * 3)


def test_dryden_filters_have_the_specified_variance() -> None:
    s = dryden_low_altitude(2.0, 7.72)
    gust = DrydenGust(s["sigma"], s["length"], s["mean_wind"])
    assert_allclose(gust.stationary_std(), s["sigma"], rtol=1e-9)


def test_dryden_long_run_std_within_15_percent() -> None:
    dt = 0.1
    env = DrydenWind(ToyPointMassEnv(dt), w20=7.72, include_mean_wind=False)
    infos = run(env, 20000, seed=3)  # 2000 s, several hundred correlation times
    gust = np.array([i["disturbance"]["sources"]["DrydenWind"]["gust_uvw"] for i in infos[1:]])
    assert_allclose(gust.std(axis=0), env.sigma, rtol=0.15)
    assert np.all(np.abs(gust.mean(axis=0)) < 0.15 * env.sigma)


def test_dryden_force_is_the_documented_drag_of_the_wind() -> None:
    env = DrydenWind(ToyPointMassEnv(0.1), relative_to_body=False, direction_deg=90.0)
    info = run(env, 5)[-1]["disturbance"]["sources"]["DrydenWind"]
    wind = info["wind_world"]
    expected = 0.5 * 1.225 * np.array([1.0, 1.0, 1.2]) * np.array([0.04, 0.04, 0.09]) * np.abs(wind) * wind
    assert_allclose(info["force_world"], expected)
    mean = dryden_low_altitude(2.0, 15 * 0.514444)["mean_wind"]
    assert_allclose(wind - np.array([-info["gust_uvw"][1], info["gust_uvw"][0], info["gust_uvw"][2]]),
                    [0.0, mean, 0.0], atol=1e-12)  # fmt: skip


@pytest.mark.parametrize("w20", [1e-300, 1e-30, 1e-6])
def test_dryden_with_vanishing_intensity_runs_and_gives_vanishing_force(w20: float) -> None:
    """Issue 11 #10: w20 = 1e-300 used to raise LinAlgError ("Singular matrix") at reset."""
    env = DrydenWind(ToyPointMassEnv(0.01), w20=w20)
    infos = run(env, 50)
    forces = np.array([i["disturbance"]["force_world"] for i in infos[1:]])
    assert np.all(np.isfinite(forces))
    # drag of a wind below 10 * w20 on the default areas: 0.5 rho Cd A v^2 < 0.1 * (10 w20)^2
    assert np.all(np.abs(forces) <= 0.1 * (10 * w20) ** 2)


def test_dryden_calm_air_gives_exactly_zero_force() -> None:
    env = DrydenWind(ToyPointMassEnv(0.01), w20=0.0)
    infos = run(env, 20)
    for info in infos[1:]:
        assert_array_equal(info["disturbance"]["force_world"], 0.0)
        assert_array_equal(info["disturbance"]["sources"]["DrydenWind"]["wind_world"], 0.0)


def test_dryden_gust_with_zero_airspeed_is_frozen() -> None:
    gust = DrydenGust([1.0, 1.0, 0.5], [50.0, 50.0, 3.0], airspeed=0.0)
    rng = np.random.default_rng(0)
    first = gust.reset(rng)
    assert np.all(first != 0)
    for _ in range(10):
        assert_array_equal(gust.step(0.01, rng), first)


def test_dryden_force_scales_with_the_given_area() -> None:
    """Same seed, same gusts (own stream): F_i is proportional to A_i, a Crazyflie's area gives a
    Crazyflie-sized force."""
    big = run(DrydenWind(ToyPointMassEnv(0.02), relative_to_body=False), 40, seed=9)
    small_area = np.array([0.0015, 0.0015, 0.004])  # m^2, a 27 g quadrotor
    small = run(DrydenWind(ToyPointMassEnv(0.02), relative_to_body=False, area=small_area), 40, seed=9)
    for b, s in zip(big[1:], small[1:]):
        assert_allclose(
            s["disturbance"]["force_world"], b["disturbance"]["force_world"] * small_area / (0.04, 0.04, 0.09)
        )


# ------------------------------------------------------------------------ independent random streams
def gusts(env: gym.Env, n: int = 50, seed: int = 4) -> np.ndarray:
    return np.array([i["disturbance"]["sources"]["DrydenWind"]["gust_uvw"] for i in run(env, n, seed=seed)])


def test_adding_a_zero_std_sensor_noise_leaves_dryden_gusts_bit_identical() -> None:
    alone = gusts(DrydenWind(ToyPointMassEnv(0.02)))
    assert_array_equal(gusts(SensorNoise(DrydenWind(ToyPointMassEnv(0.02)), std_x1=0.0, std_x2=0.0)), alone)
    assert_array_equal(gusts(DrydenWind(SensorNoise(ToyPointMassEnv(0.02), std_x1=0.0, std_x2=0.0))), alone)
    # other random wrappers around it, inside it or beside it change nothing either
    inner = ParameterRandomization(ToyPointMassEnv(0.02), mass=0.1)
    crowded = ParameterRandomization(DrydenWind(SensorNoise(inner)), mass=0.1)
    assert_array_equal(gusts(crowded), alone)
    assert not np.array_equal(gusts(DrydenWind(ToyPointMassEnv(0.02)), seed=5), alone)


def test_two_wrappers_of_one_kind_draw_different_streams() -> None:
    env = DrydenWind(DrydenWind(ToyPointMassEnv(0.02)))
    infos = run(env, 20, seed=0)
    a = np.array([i["disturbance"]["sources"]["DrydenWind"]["gust_uvw"] for i in infos])
    b = np.array([i["disturbance"]["sources"]["DrydenWind#2"]["gust_uvw"] for i in infos])
    assert not np.any(a == b)


def test_reset_without_seed_continues_the_stream() -> None:
    env = DrydenWind(ToyPointMassEnv(0.02))
    first = gusts(env, seed=3)
    env.reset()
    again = gusts_unseeded(env)
    assert not np.array_equal(again, first)
    assert_array_equal(gusts(DrydenWind(ToyPointMassEnv(0.02)), seed=3), first)


def gusts_unseeded(env: gym.Env, n: int = 50) -> np.ndarray:
    _, info = env.reset()
    rows = [info]
    for _ in range(n):
        rows.append(env.step(env.unwrapped.hover_action())[4])
    return np.array([i["disturbance"]["sources"]["DrydenWind"]["gust_uvw"] for i in rows])
