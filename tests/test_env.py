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
        ({"physics_hz": -5}, r"physics_hz must be an integer in \[1, 10000\] Hz"),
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


# ---------------------------------------------------------------- issue 11: hardening regressions
def test_rate_mismatch_message_names_the_nearest_multiples_without_listing_divisors():
    # 7 * 1428 = 9996 and 7 * 1429 = 10003 bracket 10000 Hz; a 1e9 Hz physics rate is beyond the limit.
    with pytest.raises(ValueError, match=r"physics_hz=9996 or 10003$"):
        TiltedHexarotorEnv(physics_hz=10_000, control_hz=7)
    with pytest.raises(ValueError, match=r"physics_hz must be an integer in \[1, 10000\] Hz, got 1000000000"):
        gym.make("TiltedHexarotor-v0", physics_hz=10**9, control_hz=7)
    with pytest.raises(ValueError, match=r"control_hz must be an integer in \[1, 1000\]"):
        TiltedHexarotorEnv(physics_hz=1000, control_hz=2000)


def test_huge_finite_speeds_are_clipped_to_the_box_and_the_motor_lag_follows(env, params):
    env.reset(seed=0)
    _, reward, term, _, info = env.step(np.full(6, 1e308))
    assert info["n_clipped"] == 6 and not term and np.isfinite(reward)
    np.testing.assert_array_equal(info["rotor_commands"], params.omega_max)
    # a held command c: w = c + (w0 - c) exp(-T / tau_up) over one control period T
    expected = params.omega_max + (params.hover_speed - params.omega_max) * np.exp(-env.control_dt / params.tau_up)
    np.testing.assert_allclose(info["rotor_speeds"], expected, rtol=1e-12)
    _, _, _, _, info = env.step(np.full(6, -1e308))
    np.testing.assert_array_equal(info["rotor_commands"], 0.0)


def test_huge_wrench_is_bounded_to_the_action_box_before_allocation(params):
    big = TiltedHexarotorEnv(action_mode="wrench")
    boxed = TiltedHexarotorEnv(action_mode="wrench")
    big.reset(seed=0)
    boxed.reset(seed=0)
    obs, reward, term, _, info = big.step([1e308, -1e308] * 3)
    high = boxed.action_space.high.astype(np.float64)
    obs_b, reward_b, _, _, info_b = boxed.step(high * [1, -1, 1, -1, 1, -1])
    assert not term and info["crash_reason"] is None
    assert np.all(np.isfinite(obs)) and np.isfinite(reward)
    assert np.all((0.0 <= info["rotor_commands"]) & (info["rotor_commands"] <= params.omega_max))
    np.testing.assert_array_equal(info["rotor_commands"], info_b["rotor_commands"])
    np.testing.assert_array_equal(obs, obs_b)
    big.close()
    boxed.close()


@pytest.mark.parametrize(
    "action",
    [np.full(6, 650 + 1j), np.ones(6, dtype=bool), np.array(["650"] * 6), [650.0, None, 650.0, 650.0, 650.0, 650.0]],
    ids=["complex", "bool", "str", "none"],
)
def test_non_real_actions_raise_type_error(env, action):
    env.reset(seed=0)
    with pytest.raises(TypeError, match="action must hold real numbers"):
        env.step(action)


def test_numpy_scalars_are_numbers_everywhere(hover_action):
    env = TiltedHexarotorEnv(
        duration=np.float32(0.1),
        physics_hz=np.int64(1000),
        control_hz=np.int32(250),
        max_tilt_deg=np.float64(45.0),
        params=HexarotorParams(mass=np.float32(2.0), n_rotors=np.int64(6)),
    )
    assert type(env.duration) is float and type(env.params.mass) is float
    env.reset(seed=0)
    flags = [env.step(np.full(6, env.params.hover_speed))[3] for _ in range(25)]  # 0.1 s at 250 Hz: 25 steps
    assert flags == [False] * 24 + [True]
    env.close()
    env = gym.make("TiltedHexarotor-v0", duration=np.int64(3))
    assert env.unwrapped.duration == 3.0
    env.close()


def test_astronomical_duration_never_truncates(hover_action):
    env = TiltedHexarotorEnv(duration=1e306)
    env.reset(seed=0)
    assert not any(env.step(hover_action)[3] for _ in range(5))
    env.close()


def test_reward_weights_mapping_is_accepted_and_bad_weights_rejected(hover_action):
    from hexa_gym.envs.reward import RewardWeights

    env = TiltedHexarotorEnv(reward_weights={"alive": 2.5})
    assert env.reward_weights == RewardWeights(alive=2.5)
    env.reset(seed=0)
    _, reward, *_ = env.step(hover_action)
    np.testing.assert_allclose(reward, 2.5, atol=1e-6)  # at the reference: the alive bonus only
    env.close()
    with pytest.raises(ValueError, match=r"reward_weights has unknown keys \['alive_bonus'\]"):
        TiltedHexarotorEnv(reward_weights={"alive_bonus": 1.0})
    with pytest.raises(TypeError, match="reward_weights must be a RewardWeights or a mapping"):
        TiltedHexarotorEnv(reward_weights=[1.0])
    with pytest.raises(ValueError, match=r"RewardWeights.position must be a number in \[0, 1e\+06\], got nan"):
        RewardWeights(position=float("nan"))
    with pytest.raises(ValueError, match=r"RewardWeights.alive must be a number in \[0, 1e\+06\], got inf"):
        RewardWeights(alive=float("inf"))
    with pytest.raises(TypeError, match="RewardWeights.crash"):
        RewardWeights(crash=True)


class _NoneTask:
    def sample(self, t):
        return None


class _NaNAfter:
    """A hover whose yaw reference turns NaN from ``t_bad`` s on."""

    def __init__(self, t_bad):
        self.t_bad = t_bad

    def sample(self, t):
        from hexa_gym.trajectories import Reference

        return Reference(np.array([0.0, 0.0, 1.0, 0.0, 0.0, np.nan if t >= self.t_bad else 0.0]))


def test_bad_task_references_raise_instead_of_nan_observations(hover_action):
    with pytest.raises(TypeError, match=r"task.sample\(0.0\) must return a Reference.*got NoneType"):
        TiltedHexarotorEnv(task=_NoneTask())
    with pytest.raises(ValueError, match=r"task.sample\(0.0\) returned a Reference with NaN or inf in pose\[5\]"):
        TiltedHexarotorEnv(task=_NaNAfter(0.0))
    env = TiltedHexarotorEnv(task=_NaNAfter(0.01))  # third control step, t = 0.012 s
    env.reset(seed=0)
    env.step(hover_action)
    env.step(hover_action)
    with pytest.raises(ValueError, match=r"task.sample\(0.012\) returned a Reference with NaN or inf in pose\[5\]"):
        env.step(hover_action)
    env.close()


@pytest.mark.parametrize(
    ("spec", "error", "match"),
    [
        ({"position": [0, 0, 0.05]}, ValueError, "below the ground"),
        ({"position": [0, 0, "1"]}, TypeError, r"initial_state\['position'\].*real numbers"),
        ({"euler": [0, 0]}, ValueError, r"initial_state\['euler'\].*shape \(3,\)"),
        ({"velocity": [0, np.nan, 0]}, ValueError, r"initial_state\['velocity'\].*finite"),
        ({"rotor_speeds": [600.0] * 5}, ValueError, r"initial_state\['rotor_speeds'\].*shape \(6,\)"),
        ({"rotor_speeds": [-1.0] * 6}, ValueError, r"initial_state\['rotor_speeds'\].*>= 0"),
        ({"rotor_speeds": "idle"}, ValueError, r"'hover', 'zero'"),
        ({"position": [50.0, 0, 1]}, ValueError, "outside bounds"),
    ],
    ids=["below-ground", "str", "short", "nan", "few-speeds", "negative", "unknown-str", "out-of-bounds"],
)
def test_bad_initial_states_are_rejected_at_construction(spec, error, match):
    with pytest.raises(error, match=match):
        gym.make("TiltedHexarotor-v0", initial_state=spec)
    env = TiltedHexarotorEnv()
    with pytest.raises(error, match=match):  # and through reset options, before anything changes
        env.reset(options={"initial_state": spec})
    assert env.initial_state == "air"
    env.close()


def test_air_start_below_the_ground_is_rejected():
    with pytest.raises(ValueError, match=r"'air' .* starts at z = 0.0 m, below the ground"):
        TiltedHexarotorEnv(task=Hover((0.0, 0.0, 0.0)))


def test_init_noise_never_starts_inside_the_ground():
    env = TiltedHexarotorEnv(task=Hover((0.0, 0.0, GROUND_CLEARANCE)), init_noise=(0.5, 0.0))
    heights = [env.reset(seed=s)[0][2] for s in range(20)]
    assert min(heights) == GROUND_CLEARANCE and max(heights) > GROUND_CLEARANCE
    env.close()


def test_closed_env_says_it_is_closed():
    env = TiltedHexarotorEnv(render_mode="rgb_array")
    env.reset(seed=0)
    env.close()
    for call in (lambda: env.reset(), lambda: env.step(np.zeros(6)), lambda: env.true_state, env.render):
        with pytest.raises(RuntimeError, match="env is closed"):
            call()
    with pytest.raises(RuntimeError, match="env is closed"):
        env.set_true_params(HexarotorParams())


def test_human_render_without_a_display_raises_instead_of_ending_the_process(monkeypatch):
    import hexa_gym.envs.config as module

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.setattr(module.sys, "platform", "linux")
    assert not module.display_available()
    with pytest.raises(RuntimeError, match="render_mode='human' needs a display"):
        gym.make("TiltedHexarotor-v0", render_mode="human")
    env = TiltedHexarotorEnv()
    assert env.metadata["render_modes"] == ["rgb_array"]  # what check_env will open
    env.close()


def test_default_check_env_with_render_checks_passes_headless(monkeypatch):
    from gymnasium.utils.env_checker import check_env

    monkeypatch.delenv("DISPLAY", raising=False)
    env = gym.make("TiltedHexarotor-v0")
    check_env(env.unwrapped)  # opens every listed render mode through env.spec
    env.close()


def test_a_display_variable_without_a_server_is_no_display(monkeypatch):
    import ctypes.util

    import hexa_gym.envs.config as module

    if ctypes.util.find_library("X11") is None:
        pytest.skip("libX11 is not installed: DISPLAY cannot be probed and is trusted")
    monkeypatch.setattr(module.sys, "platform", "linux")
    monkeypatch.setenv("DISPLAY", ":97")  # no X server listens there (a stale ssh -X variable, say)
    assert not module.display_available()
    with pytest.raises(RuntimeError, match="needs a display"):
        TiltedHexarotorEnv(render_mode="human")
