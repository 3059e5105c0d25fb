"""The shared input check of ``predict``: shapes, episode_start masks, and the overflow-free value test."""

from __future__ import annotations

import numpy as np
import pytest

from hexa_gym.controllers.policy_io import OBS_LIMIT, observation_batch
from hexa_gym.task.observation import FIELD_NAMES, OBS_SIZE


def test_single_observation_is_one_row_and_batch_keeps_its_rows():
    obs = np.arange(OBS_SIZE, dtype=float) / 100.0
    batch, starts, single = observation_batch(obs)
    assert single and batch.shape == (1, OBS_SIZE) and starts.tolist() == [False]
    np.testing.assert_array_equal(batch[0], obs)
    rows = np.stack([obs, -obs, 2 * obs])
    batch, starts, single = observation_batch(rows, episode_start=np.array([False, True, False]))
    assert not single and starts.tolist() == [False, True, False]
    np.testing.assert_array_equal(batch, rows)


def test_scalar_episode_start_broadcasts_over_a_batch():
    _, starts, _ = observation_batch(np.zeros((4, OBS_SIZE)), episode_start=True)
    assert starts.tolist() == [True] * 4


@pytest.mark.parametrize("shape", [(29,), (OBS_SIZE, 1), (0, OBS_SIZE), (2, 3, OBS_SIZE)])
def test_wrong_shapes_name_the_observation(shape):
    with pytest.raises(ValueError, match=r"observation must have shape \(30,\) or \(n_envs, 30\)"):
        observation_batch(np.zeros(shape))


def test_non_real_observations_are_type_errors():
    with pytest.raises(TypeError, match="observation must hold real numbers"):
        observation_batch(np.full(OBS_SIZE, 1 + 1j))
    with pytest.raises(TypeError, match="observation must hold real numbers"):
        observation_batch(["x"] * OBS_SIZE)


def test_episode_start_of_the_wrong_size_is_rejected():
    with pytest.raises(ValueError, match="episode_start must be a bool .* for a single observation"):
        observation_batch(np.zeros(OBS_SIZE), episode_start=[True, False, True])
    with pytest.raises(ValueError, match=r"episode_start must be a bool or have shape \(2,\) for 2 envs"):
        observation_batch(np.zeros((2, OBS_SIZE)), episode_start=[True, False, True])
    with pytest.raises(TypeError, match="episode_start must be a bool"):
        observation_batch(np.zeros(OBS_SIZE), episode_start="yes")


def test_huge_finite_entries_are_not_called_non_finite():
    """Issue 11 #2's twin: two entries of 1e308 overflow a sum, but each is finite."""
    obs = np.zeros(OBS_SIZE)
    obs[0] = obs[1] = 1e308
    with pytest.raises(ValueError, match=f"entries {FIELD_NAMES[0]}, {FIELD_NAMES[1]} exceed") as err:
        observation_batch(obs)
    assert "non-finite" not in str(err.value)
    obs[0] = np.nan
    with pytest.raises(ValueError, match=f"non-finite entries: {FIELD_NAMES[0]}$"):
        observation_batch(obs)
    obs[:] = 0.0
    obs[5] = OBS_LIMIT  # the limit itself is accepted
    observation_batch(obs)
