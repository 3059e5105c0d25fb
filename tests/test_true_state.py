"""The env's true state is the engine read of the last step, built once per step: the observation's own numbers."""

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from hexa_gym.envs.host import pybullet_true_state
from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv
from hexa_gym.task.observation import split_observation

START = {
    "position": (0.2, -0.1, 1.0),
    "euler": (0.1, -0.2, 0.3),
    "velocity": (0.3, 0.1, -0.2),
    "euler_rates": (0.2, 0.1, -0.3),
}


@pytest.fixture
def env():
    e = TiltedHexarotorEnv(duration=2.0, initial_state=START)
    yield e
    e.close()


def test_true_state_is_the_observation_and_the_engine(env):
    obs, _ = env.reset(seed=0)
    hover = np.full(6, env.params.hover_speed)
    for _ in range(3):
        obs, *_ = env.step(hover)
    s = env.true_state
    o = split_observation(obs)
    assert_array_equal(s.position, o.position)
    assert_array_equal(s.euler, o.euler)
    assert_array_equal(s.velocity, o.velocity)
    assert_array_equal(s.euler_rates, o.euler_rates)
    fresh = pybullet_true_state(env._body, env.client_id)  # the engine read anew
    for name in ("position", "euler", "velocity", "euler_rates", "angular_velocity_body", "rotation"):
        assert_array_equal(getattr(s, name), getattr(fresh, name), err_msg=name)


def test_true_state_follows_each_step_and_is_read_only(env):
    env.reset(seed=0)
    before = env.true_state
    assert env.true_state is before  # built once per step
    env.step(np.full(6, env.params.hover_speed))
    after = env.true_state
    assert after is not before and not np.array_equal(after.position, before.position)
    with pytest.raises(ValueError):
        after.position[0] = 1.0
