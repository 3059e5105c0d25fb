"""TiltedHexarotor-v0: API, physics against closed form, isolation and bad input."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pybullet as p
import pytest

from hexa_gym.envs.tilted_hexarotor import GROUND_CLEARANCE, TiltedHexarotorEnv
from hexa_gym.observation import split_observation
from hexa_gym.params import GRAVITY, HexarotorParams
from hexa_gym.trajectories import Hover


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


def test_gymnasium_check_env():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("TiltedHexarotor-v0")
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_sb3_check_env():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env

    env = gym.make("TiltedHexarotor-v0")
    with pytest.warns(UserWarning):  # SB3 recommends a normalised [-1, 1] action box; ours is rad/s by design
        check_env(env.unwrapped, warn=True)
    env.close()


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


def test_out_of_range_speeds_are_clipped_and_counted(env, params):
    env.reset(seed=0)
    action = np.full(6, params.hover_speed)
    action[1], action[4] = 5000.0, -10.0
    _, _, _, _, info = env.step(action)
    assert info["n_clipped"] == 2
    np.testing.assert_array_equal(info["saturated"], [False, True, False, False, True, False])
    assert info["rotor_commands"][1] == params.omega_max and info["rotor_commands"][4] == 0.0


@pytest.mark.parametrize(
    ("action", "match"),
    [
        (np.array([np.nan, 1, 1, 1, 1, 1]), r"entries \[0\] are NaN or inf"),
        (np.array([1, 1, 1, np.inf, 1, 1]), r"entries \[3\] are NaN or inf"),
        (np.ones(5), r"shape \(6,\)"),
        (np.ones((1, 6)), r"shape \(6,\)"),
    ],
    ids=["nan", "inf", "short", "batched"],
)
def test_bad_actions_raise(env, action, match):
    env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        env.step(action)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"physics_hz": 1000, "control_hz": 300}, "must be a multiple of control_hz"),
        ({"physics_hz": -5}, "positive integer"),
        ({"action_mode": "thrust"}, "action_mode must be"),
        ({"render_mode": "video"}, "render_mode must be"),
        ({"duration": -1.0}, "duration must be"),
        ({"initial_state": "moon"}, "initial_state must be"),
        ({"initial_state": {"speed": 1}}, "unknown keys"),
        ({"max_tilt_deg": 120}, "max_tilt_deg"),
        ({"bounds": ((1, -1), (0, 1), (0, 1))}, "bounds"),
    ],
    ids=lambda v: str(v),
)
def test_bad_constructor_arguments_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        TiltedHexarotorEnv(**kwargs)


def test_bad_params_and_task_raise():
    with pytest.raises(TypeError, match="HexarotorParams"):
        TiltedHexarotorEnv(params={"mass": 2.0})
    with pytest.raises(TypeError, match="sample"):
        TiltedHexarotorEnv(task=(0, 0, 1))
    with pytest.raises(ValueError, match="mass must be"):
        TiltedHexarotorEnv(params=HexarotorParams(mass=-2.0))


def test_step_before_reset_raises():
    env = TiltedHexarotorEnv()
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(6))
    env.close()


def test_same_seed_gives_bit_identical_trajectories():
    def rollout(env, seed):
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(123)
        out = [obs]
        for _ in range(300):
            obs, *_ = env.step(env.params.hover_speed + rng.normal(0, 5, 6))
            out.append(obs)
        return np.array(out)

    kw = {"init_noise": (0.1, 0.05)}
    e1, e2 = TiltedHexarotorEnv(**kw), TiltedHexarotorEnv(**kw)
    a = rollout(e1, 7)
    b = rollout(e2, 7)
    c = rollout(e1, 7)  # same env again, after another episode
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, c)
    assert not np.array_equal(a, rollout(e2, 8))
    e1.close()
    e2.close()


def test_two_envs_do_not_interact(hover_action):
    e1, e2 = TiltedHexarotorEnv(), TiltedHexarotorEnv()
    assert e1.client_id != e2.client_id
    e1.reset(seed=0)
    e2.reset(seed=0)
    e1.set_external_wrench("push", force_world=[2.0, 0, 0])
    for _ in range(250):
        o1, *_ = e1.step(hover_action)
        o2, *_ = e2.step(hover_action)
    assert o1[0] > 0.1
    np.testing.assert_allclose(o2[:3], [0, 0, 1], atol=1e-9)
    e1.close()
    e2.close()


def test_close_releases_the_pybullet_client():
    env = TiltedHexarotorEnv()
    cid = env.client_id
    assert p.isConnected(physicsClientId=cid)
    env.close()
    assert not p.isConnected(physicsClientId=cid)
    env.close()  # idempotent


def test_reset_reposes_without_reloading(env, hover_action):
    n_bodies = p.getNumBodies(physicsClientId=env.client_id)
    body = env._body
    for seed in range(3):
        env.reset(seed=seed, options={"task": Hover((1.0, 2.0, 3.0))})
        obs, *_ = env.step(hover_action)
        np.testing.assert_allclose(obs[:3], [1, 2, 3], atol=1e-4)
    assert env._body == body and p.getNumBodies(physicsClientId=env.client_id) == n_bodies


def test_make_vec_sync():
    envs = gym.make_vec("TiltedHexarotor-v0", num_envs=2, vectorization_mode="sync")
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (2, 30)
    obs, rew, term, trunc, _ = envs.step(np.full((2, 6), HexarotorParams().hover_speed, dtype=np.float32))
    assert obs.shape == (2, 30) and rew.shape == (2,)
    np.testing.assert_allclose(obs[:, 2], 1.0, atol=1e-4)
    envs.close()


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


def test_truncates_at_duration(hover_action):
    env = TiltedHexarotorEnv(duration=0.1)
    env.reset(seed=0)
    flags = [env.step(hover_action)[3] for _ in range(25)]
    assert flags == [False] * 24 + [True]
    env.close()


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


def test_rgb_array_render():
    env = TiltedHexarotorEnv(render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8 and frame.std() > 0
    env.close()


def test_true_params_and_effectiveness_restore_on_reset(env, params, hover_action):
    from dataclasses import replace

    env.reset(seed=0)
    env.set_true_params(replace(params, mass=3.0))
    env.set_rotor_effectiveness([1, 1, 0.5, 1, 1, 1])
    assert env.true_params.mass == 3.0 and env.params.mass == params.mass
    env.reset(seed=0)
    assert env.true_params == params
    np.testing.assert_array_equal(env.rotor_effectiveness, 1.0)
    with pytest.raises(ValueError, match=r"in \[0, 1\]"):
        env.set_rotor_effectiveness([1, 1, 1.5, 1, 1, 1])


def test_heavier_true_mass_falls_at_the_expected_rate(env, params, hover_action):
    from dataclasses import replace

    env.reset(seed=0)
    env.set_true_params(replace(params, mass=2.5))
    t = 0.4
    obs, _ = run(env, hover_action, t)
    expected_acc = params.mass * GRAVITY / 2.5 - GRAVITY
    np.testing.assert_allclose(obs[8], expected_acc * t, rtol=1e-6)


def test_matrix_from_quaternion_matches_pybullet_and_eq_16():
    from hexa_gym.kinematics import matrix_from_quaternion, rotation_matrix

    rng = np.random.default_rng(0)
    for _ in range(20):
        eta = rng.uniform([-1.2, -1.2, -3.0], [1.2, 1.2, 3.0])
        q = p.getQuaternionFromEuler(eta.tolist())
        R = np.array(matrix_from_quaternion(q)).reshape(3, 3)
        np.testing.assert_allclose(R, np.array(p.getMatrixFromQuaternion(q)).reshape(3, 3), atol=1e-12)
        np.testing.assert_allclose(R, rotation_matrix(eta), atol=1e-12)


def test_tracking_reward_closed_form():
    from hexa_gym.envs.reward import RewardWeights, tracking_reward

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
        obs = real_observe(ref)
        obs[4] = np.nan
        return obs

    monkeypatch.setattr(env, "_observe", broken)
    obs, reward, term, trunc, info = env.step(hover_action)
    assert term and info["crash_reason"] == "numerical"
    assert np.all(np.isfinite(obs)) and np.isfinite(reward)
    np.testing.assert_array_equal(obs, obs0)
