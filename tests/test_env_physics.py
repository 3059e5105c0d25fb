"""TiltedHexarotor-v0: the physics against closed form (hover, free fall, known force and torque, motor lag), the
crash rules and the reward."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from hexa_gym.envs.tilted_hexarotor import GROUND_CLEARANCE, TiltedHexarotorEnv
from hexa_gym.model.params import GRAVITY
from hexa_gym.task.observation import split_observation
from hexa_gym.task.trajectories import Hover


@pytest.fixture
def env():
    e = TiltedHexarotorEnv(duration=60.0)
    yield e
    e.close()


def run(env, action, seconds):
    obs = None
    for _ in range(int(round(seconds * env.control_hz))):
        obs, _, term, trunc, info = env.step(action)
        assert not term, info["crash_reason"]
    return obs, info


def test_hover_speeds_hold_position_within_1mm(env, hover_action):
    obs, _ = env.reset(seed=0, options={"task": Hover((0.5, -0.3, 2.0))})
    obs, info = run(env, hover_action, 5.0)
    o = split_observation(obs)
    np.testing.assert_allclose(o.position, [0.5, -0.3, 2.0], atol=1e-3)
    np.testing.assert_allclose(o.euler, 0.0, atol=1e-6)
    np.testing.assert_allclose(info["thrusts"].sum() * np.cos(env.params.alpha), env.params.mass * GRAVITY, rtol=1e-9)


def test_zero_thrust_free_falls(params):
    env = TiltedHexarotorEnv(task=Hover((0, 0, 15.0)), initial_state={"rotor_speeds": "zero"})
    env.reset(seed=0)
    t = 1.0
    obs, _ = run(env, np.zeros(6), t)
    o = split_observation(obs)
    np.testing.assert_allclose(o.velocity, [0, 0, -GRAVITY * t], rtol=1e-9, atol=1e-9)
    # semi-implicit Euler: error of the position is g dt t / 2 at most
    np.testing.assert_allclose(o.position[2], 15.0 - 0.5 * GRAVITY * t**2, atol=GRAVITY * env.physics_dt * t)
    env.close()


def test_known_external_force_gives_f_over_m(env, hover_action):
    env.reset(seed=0)
    force = np.array([0.7, -0.4, 0.3])
    env.set_external_wrench("test", force_world=force)
    t = 0.5
    obs, info = run(env, hover_action, t)
    np.testing.assert_allclose(split_observation(obs).velocity, force / env.params.mass * t, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(info["external_force_world"], force)


def test_known_body_torque_gives_inverse_inertia_times_torque(env, hover_action):
    env.reset(seed=0)
    torque = np.array([0.0, 0.02, 0.0])
    env.set_external_wrench("test", torque_body=torque)
    t = 0.2
    run(env, hover_action, t)
    omega = env.true_state.angular_velocity_body
    np.testing.assert_allclose(omega, torque / np.array(env.params.inertia) * t, rtol=1e-6, atol=1e-9)


def test_wrench_sources_add_up(env):
    env.reset(seed=0)
    env.set_external_wrench("a", force_world=[1, 0, 0], torque_body=[0, 0, 0.1])
    env.set_external_wrench("b", force_world=[0.5, 2, 0])
    f, t = env.external_wrench
    np.testing.assert_allclose(f, [1.5, 2, 0])
    np.testing.assert_allclose(t, [0, 0, 0.1])
    env.set_external_wrench("a", force_world=[0, 0, 0])
    np.testing.assert_allclose(env.external_wrench[0], [0.5, 2, 0])
    env.clear_external_wrench("b")
    np.testing.assert_allclose(env.external_wrench[0], 0.0)


def test_motor_lag_is_first_order_with_up_and_down_constants(env, params):
    env.reset(seed=0)
    h = params.hover_speed
    obs, _, _, _, info = env.step(np.full(6, h + 100.0))
    np.testing.assert_allclose(
        info["rotor_speeds"], h + 100.0 * (1 - np.exp(-env.control_dt / params.tau_up)), rtol=1e-12
    )
    env.reset(seed=0)
    obs, _, _, _, info = env.step(np.full(6, h - 100.0))
    np.testing.assert_allclose(
        info["rotor_speeds"], h - 100.0 * (1 - np.exp(-env.control_dt / params.tau_down)), rtol=1e-12
    )


def test_ground_start_rests_and_takes_off(params):
    env = TiltedHexarotorEnv(task=Hover((0, 0, 2.0)), initial_state="ground")
    obs, _ = env.reset(seed=0)
    np.testing.assert_allclose(obs[2], GROUND_CLEARANCE)
    obs, _ = run(env, np.zeros(6), 1.0)  # resting on the ground is not a crash
    np.testing.assert_allclose(obs[2], GROUND_CLEARANCE, atol=2e-3)
    obs, _ = run(env, np.full(6, params.hover_speed * 1.05), 1.5)
    assert obs[2] > GROUND_CLEARANCE + 0.2
    env.close()


def test_crash_on_ground_impact_terminates(params):
    env = TiltedHexarotorEnv(initial_state={"rotor_speeds": "zero"})
    env.reset(seed=0)
    for _ in range(1000):
        obs, reward, term, trunc, info = env.step(np.zeros(6))
        if term:
            break
    assert term and info["crash_reason"] == "ground_impact" and info["crashed"]
    assert reward < 0 and np.all(np.isfinite(obs))
    with pytest.raises(RuntimeError):
        env.step(np.zeros(6))
    env.close()


def test_tilt_limit_terminates(env, hover_action):
    env.reset(seed=0)
    env.set_external_wrench("flip", torque_body=[1.0, 0, 0])
    for _ in range(500):
        _, _, term, _, info = env.step(hover_action)
        if term:
            break
    assert info["crash_reason"] == "tilt"


def test_wrench_mode_allocates_and_reports_saturation(params):
    env = TiltedHexarotorEnv(action_mode="wrench")
    env.reset(seed=0)
    hover = np.array([0, 0, params.mass * GRAVITY, 0, 0, 0])
    obs, info = run(env, hover, 1.0)
    np.testing.assert_allclose(obs[:3], [0, 0, 1], atol=1e-6)
    assert not info["saturated"].any()
    _, _, _, _, info = env.step(np.array([0, 0, 20.6, 30.0, 0, 0]))
    assert info["saturated"].any() and info["n_clipped"] > 0
    env.close()


def test_reward_is_alive_bonus_at_the_reference(env, hover_action):
    env.reset(seed=0)
    _, reward, *_ = env.step(hover_action)
    np.testing.assert_allclose(reward, env.reward_weights.alive, atol=1e-6)


def test_heavier_true_mass_falls_at_the_expected_rate(env, params, hover_action):
    from dataclasses import replace

    env.reset(seed=0)
    env.set_true_params(replace(params, mass=2.5))
    t = 0.4
    obs, _ = run(env, hover_action, t)
    expected_acc = params.mass * GRAVITY / 2.5 - GRAVITY
    np.testing.assert_allclose(obs[8], expected_acc * t, rtol=1e-6)


def test_matrix_from_quaternion_matches_pybullet_and_eq_16():
    from hexa_gym.model.kinematics import matrix_from_quaternion, rotation_matrix

    rng = np.random.default_rng(0)
    for _ in range(20):
        eta = rng.uniform([-1.2, -1.2, -3.0], [1.2, 1.2, 3.0])
        q = p.getQuaternionFromEuler(eta.tolist())
        R = np.array(matrix_from_quaternion(q)).reshape(3, 3)
        np.testing.assert_allclose(R, np.array(p.getMatrixFromQuaternion(q)).reshape(3, 3), atol=1e-12)
        np.testing.assert_allclose(R, rotation_matrix(eta), atol=1e-12)


def test_tracking_reward_closed_form():
    from hexa_gym.task.reward import RewardWeights, tracking_reward

    obs = np.zeros(30)
    obs[12:15] = [0.3, 0.0, 0.4]  # 0.5 m position error
    obs[17] = np.pi + 0.2  # a yaw reference just past pi: wrapped error -pi + 0.2
    w = RewardWeights()
    speeds = [600.0] * 6
    r = tracking_reward(obs.tolist(), speeds, 650.0, 1500.0, w, crashed=False)
    expected = 1.0 - 0.5 - 0.3 * (np.pi - 0.2) - 0.1 * (50.0 / 1500.0) ** 2
    np.testing.assert_allclose(r, expected, rtol=1e-12)
    np.testing.assert_allclose(tracking_reward(obs.tolist(), speeds, 650.0, 1500.0, w, crashed=True), expected - 10.0)


def test_non_finite_engine_state_terminates_with_last_finite_observation(env, hover_action, monkeypatch):
    obs0, _ = env.reset(seed=0)
    real_observe = env._observe

    def broken(ref):
        obs, values = real_observe(ref)
        obs[4] = values[4] = np.nan
        return obs, values

    monkeypatch.setattr(env, "_observe", broken)
    obs, reward, term, trunc, info = env.step(hover_action)
    assert term and info["crash_reason"] == "numerical"
    assert np.all(np.isfinite(obs)) and np.isfinite(reward)
    np.testing.assert_array_equal(obs, obs0)
