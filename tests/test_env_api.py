"""TiltedHexarotor-v0: the Gymnasium and SB3 API, the episode life cycle, isolation, rendering and closing."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pybullet as p
import pytest

from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv
from hexa_gym.model.params import HexarotorParams
from hexa_gym.task.trajectories import Hover


@pytest.fixture
def env():
    e = TiltedHexarotorEnv(duration=60.0)
    yield e
    e.close()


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


def test_truncates_at_duration(hover_action):
    env = TiltedHexarotorEnv(duration=0.1)
    env.reset(seed=0)
    flags = [env.step(hover_action)[3] for _ in range(25)]
    assert flags == [False] * 24 + [True]
    env.close()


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


def test_astronomical_duration_never_truncates(hover_action):
    env = TiltedHexarotorEnv(duration=1e306)
    env.reset(seed=0)
    assert not any(env.step(hover_action)[3] for _ in range(5))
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
    import hexa_gym.task.settings as module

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

    import hexa_gym.task.settings as module

    if ctypes.util.find_library("X11") is None:
        pytest.skip("libX11 is not installed: DISPLAY cannot be probed and is trusted")
    monkeypatch.setattr(module.sys, "platform", "linux")
    monkeypatch.setenv("DISPLAY", ":97")  # no X server listens there (a stale ssh -X variable, say)
    assert not module.display_available()
    with pytest.raises(RuntimeError, match="needs a display"):
        TiltedHexarotorEnv(render_mode="human")
