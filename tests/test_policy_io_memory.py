"""policy_io's per-env state handling (renew_memory, list_memory) and the quick accept of the value check."""

from __future__ import annotations

import numpy as np
import pytest

from hexa_gym.controllers.policy_io import OBS_LIMIT, list_memory, observation_batch, renew_memory
from hexa_gym.task.observation import OBS_SIZE


def test_list_memory_renews_only_the_envs_that_start():
    new, reset = list_memory(dict)
    memories = renew_memory(None, np.zeros(3, dtype=bool), new, reset)
    assert memories == [{}, {}, {}]
    for i, m in enumerate(memories):
        m["count"] = i + 1
    kept = renew_memory(memories, np.array([False, True, False]), new, reset)
    assert kept is memories and kept == [{"count": 1}, {}, {"count": 3}]


def test_another_number_of_envs_gives_a_fresh_state():
    new, reset = list_memory(dict)
    memories = [{"count": 5}, {"count": 6}]
    fresh = renew_memory(memories, np.zeros(3, dtype=bool), new, reset)
    assert fresh == [{}, {}, {}] and memories == [{"count": 5}, {"count": 6}]


@pytest.mark.parametrize("start", [False, True])
def test_a_single_env_is_reset_only_when_its_episode_starts(start):
    new, reset = list_memory(dict)
    memories = [{"count": 9}]
    _, starts, single = observation_batch(np.zeros(OBS_SIZE), episode_start=start)
    assert single
    assert renew_memory(memories, starts, new, reset) == ([{}] if start else [{"count": 9}])


def test_array_state_with_its_own_reset_and_size():
    """The batch memory of the classical policies: arrays with a leading env axis, reset by mask."""

    def reset(state, mask):
        state[mask] = 0.0

    state = np.arange(8.0).reshape(4, 2)
    out = renew_memory(state, np.array([True, False, False, True]), lambda n: np.zeros((n, 2)), reset, size=len)
    assert out is state
    np.testing.assert_array_equal(state, [[0, 0], [2, 3], [4, 5], [0, 0]])
    assert renew_memory(state, np.zeros(2, dtype=bool), lambda n: np.full((n, 2), -1.0), reset).shape == (2, 2)


def test_entries_within_the_limit_pass_even_when_their_squares_add_up_beyond_it():
    """The sum of squares only accepts quickly; 30 entries of 0.9 * limit (squares summing to 24 limit^2) pass."""
    batch, _, _ = observation_batch(np.full(OBS_SIZE, 0.9 * OBS_LIMIT))
    assert batch.shape == (1, OBS_SIZE)
    observation_batch(np.full((5, OBS_SIZE), -OBS_LIMIT))  # the limit itself, every entry
    obs = np.full(OBS_SIZE, 0.9 * OBS_LIMIT)
    obs[7] = 1.01 * OBS_LIMIT
    with pytest.raises(ValueError, match="exceed"):
        observation_batch(obs)
