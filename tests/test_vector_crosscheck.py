"""The vector engine against the PyBullet env: same airframe, start and commands in both (issue 10)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from hexa_gym.controllers import ADRCPolicy
from hexa_gym.disturbances.schedules import wind_shear_force
from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv
from hexa_gym.model.params import HexarotorParams
from hexa_gym.task.trajectories import Hover
from hexa_gym.vector import TiltedHexarotorVectorEnv
from hexa_gym.wrappers import WindShear

SHEAR = {"amplitude": 0.5, "start": 2.0, "duration": 14.0}  # eq. 41 inside a 20 s episode


def _pair(**kwargs):
    single = TiltedHexarotorEnv(**kwargs)
    vector = TiltedHexarotorVectorEnv(num_envs=1, **kwargs)
    return single, vector


def test_same_hover_speed_holds_both_engines_still():
    """At the hover speed sqrt(m g / (6 cos(alpha) k_f)) both engines hold the start pose for 2 s."""
    p = HexarotorParams()
    hover = np.sqrt(p.mass * p.g / (6 * np.cos(np.radians(20.0)) * p.k_f))  # derived here, rad/s
    single, vector = _pair(duration=2.0)
    o1, _ = single.reset(seed=0)
    o2, _ = vector.reset(seed=0)
    for _ in range(500):
        o1, *_ = single.step(np.full(6, hover))
        o2, *_ = vector.step(np.full((1, 6), hover))
    assert_allclose(o1[:12], [0, 0, 1] + [0] * 9, atol=1e-6)
    assert_allclose(o2[0, :12], [0, 0, 1] + [0] * 9, atol=1e-6)
    single.close()


def _run_with_wrench(engine, force, torque, steps):
    p = HexarotorParams()
    env = TiltedHexarotorEnv(duration=1.0) if engine == "pybullet" else TiltedHexarotorVectorEnv(1, duration=1.0)
    env.reset(seed=0)
    env.set_external_wrench("test", force, torque)
    for _ in range(steps):
        env.step(np.full((6,) if engine == "pybullet" else (1, 6), p.hover_speed))
    state = env.true_state
    if engine == "pybullet":
        env.close()
    return np.asarray(state.position).reshape(3), np.asarray(state.angular_velocity_body).reshape(3)


@pytest.mark.parametrize("engine", ["pybullet", "vector"])
def test_known_wrench_gives_known_acceleration(engine):
    """At hover, an extra world force F gives a = F / m; a body torque tau gives omega_dot = I^-1 tau.

    Semi-implicit Euler at dt = 1 ms from rest: after n steps x_n = a dt^2 n (n + 1) / 2 exactly and
    omega_n = omega_dot n dt (the rates stay small enough for the gyroscopic term to be below 1e-4 of tau).
    """
    p = HexarotorParams()
    F = np.array([0.42, -0.21, 0.63])  # N
    tau = np.array([2e-3, -1e-3, 1.5e-3])  # N m
    n = 100  # physics steps: 25 control steps at 1000 / 250 Hz
    pos, omega = _run_with_wrench(engine, F, np.zeros(3), n // 4)
    assert_allclose(pos - [0, 0, 1], F / p.mass * 1e-6 * n * (n + 1) / 2, rtol=1e-6, atol=1e-12)
    assert_allclose(omega, 0.0, atol=1e-12)
    _, omega = _run_with_wrench(engine, np.zeros(3), tau, n // 4)
    assert_allclose(omega, tau / np.array(p.inertia) * n * 1e-3, rtol=1e-3)


def test_open_loop_rotor_commands_give_the_same_trajectory():
    """A sequence of unequal rotor commands (spin-up, roll, yaw) gives the same state in both engines."""
    p = HexarotorParams()
    rng = np.random.default_rng(3)
    commands = p.hover_speed + rng.uniform(-15.0, 15.0, (250, 6))  # rad/s, 1 s
    single, vector = _pair(duration=2.0)
    single.reset(seed=0)
    vector.reset(seed=0)
    for c in commands:
        o1, *_ = single.step(c)
        o2, *_ = vector.step(c[None])
    assert_allclose(o2[0, :12], o1[:12], atol=1e-9)
    single.close()


def test_adrc_under_wind_shear_matches_pybullet():
    """Closed-loop ADRC under the eq. 41 wind shear, 20 s: max lateral deviation within 10 %, traces within 1 mm RMS."""
    single = WindShear(TiltedHexarotorEnv(task=Hover((0, 0, 1)), duration=20.0), **SHEAR)
    vector = TiltedHexarotorVectorEnv(1, task=Hover((0, 0, 1)), duration=20.0)
    pol1, pol2 = ADRCPolicy(), ADRCPolicy()
    o1, _ = single.reset(seed=0)
    o2, _ = vector.reset(seed=0)
    traces = []
    for k in range(5000):
        t = k / 250.0
        vector.set_external_wrench("WindShear", wind_shear_force(t, **SHEAR))
        a1, _ = pol1.predict(o1)
        a2, _ = pol2.predict(o2)
        o1, _, term1, trunc1, _ = single.step(a1)
        o2, _, term2, trunc2, _ = vector.step(a2)
        assert not (term1 or term2[0])
        traces.append((o1[:3].copy(), o2[0, :3].copy()))
    assert trunc1 and trunc2[0]
    pb = np.array([a for a, _ in traces])
    vec = np.array([b for _, b in traces])
    lat_pb = np.max(np.hypot(pb[:, 0], pb[:, 1]))
    lat_vec = np.max(np.hypot(vec[:, 0], vec[:, 1]))
    assert lat_pb > 1e-3  # the shear does push the vehicle off its set point
    assert abs(lat_vec - lat_pb) <= 0.1 * lat_pb
    rms = np.sqrt(np.mean(np.sum((pb - vec) ** 2, axis=1)))
    assert rms < 1e-3
    assert rms < 1e-9  # the same semi-implicit Euler step: measured 1.6e-15 m (rounding only)
    single.close()


def test_ground_start_takes_off_in_both():
    """From the ground with rotors stopped, a constant 1.05 x hover command lifts both engines alike."""
    p = HexarotorParams()
    single, vector = _pair(initial_state="ground", duration=3.0)
    o1, _ = single.reset(seed=0)
    o2, _ = vector.reset(seed=0)
    assert_allclose(o2[0, :3], o1[:3], atol=1e-9)
    for _ in range(250):
        o1, *_ = single.step(np.full(6, 1.05 * p.hover_speed))
        o2, *_ = vector.step(np.full((1, 6), 1.05 * p.hover_speed))
    assert o1[2] > 0.3 and o2[0, 2] > 0.3
    assert_allclose(o2[0, 2], o1[2], atol=5e-3)  # contact resolution differs (README)
    single.close()
