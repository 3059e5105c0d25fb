"""Batched predict of the classical policies: one state per env, a batch equals one policy per env (issue 10 #3)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from hexa_gym.controllers import ADRCPolicy, PDPolicy, SMCPolicy
from hexa_gym.task.observation import build_observation


def hover_obs(pose=(0.0, 0.0, 2.0, 0.0, 0.0, 0.0), ref=(0.0, 0.0, 2.0, 0.0, 0.0, 0.0)) -> np.ndarray:
    return build_observation(pose, np.zeros(6), ref, np.zeros(6), np.zeros(6))


def test_batched_predict_keeps_one_state_per_env() -> None:
    rng = np.random.default_rng(1)
    obs = [[hover_obs(pose=(0.01 * rng.normal(), 0, 2, 0, 0, 0.01 * rng.normal())) for _ in range(5)] for _ in range(2)]
    batched, singles = ADRCPolicy(), [ADRCPolicy(), ADRCPolicy()]
    for k in range(5):
        acts, _ = batched.predict(np.stack([obs[0][k], obs[1][k]]), episode_start=np.array([k == 0, k == 0]))
        assert acts.shape == (2, 6)
        for i in range(2):
            assert_allclose(acts[i], singles[i].predict(obs[i][k], episode_start=k == 0)[0], rtol=1e-12)
    one = ADRCPolicy()
    first = one.predict(obs[0][0][None, :])[0]
    assert first.shape == (1, 6)
    one.predict(obs[0][1][None, :])
    assert_allclose(one.predict(obs[0][0][None, :], episode_start=[True])[0], first)  # episode_start resets
    one.reset()
    assert_allclose(one.predict(obs[0][0][None, :])[0], first)


# ----------------------------------------------------------------------------- batches (array code)
def _obs_sequence(n_envs: int, steps: int, seed: int = 0) -> np.ndarray:
    """Smooth hover-like observations (steps, n_envs, 30), one yaw near +pi to exercise the wrap."""
    rng = np.random.default_rng(seed)
    t = np.arange(steps)[:, None] * 0.004
    out = np.zeros((steps, n_envs, 30))
    phase = rng.uniform(0, 2 * np.pi, (n_envs, 6))
    amp = np.array([0.05, 0.05, 0.05, 0.05, 0.05, 0.1])
    for k in range(n_envs):
        x1 = np.array([0.0, 0.0, 2.0, 0.0, 0.0, 0.3 * k]) + amp * np.sin(2.0 * t + phase[k])
        x2 = amp * 2.0 * np.cos(2.0 * t + phase[k])
        out[:, k] = [build_observation(a, b, (0.2, 0.0, 2.0, 0.0, 0.0, np.pi - 0.05), np.zeros(6), np.zeros(6))
                     for a, b in zip(x1, x2)]  # fmt: skip
    return out


@pytest.mark.parametrize("cls", [ADRCPolicy, SMCPolicy, PDPolicy], ids=lambda c: c.__name__)
def test_a_batch_equals_one_policy_per_env(cls) -> None:
    n, steps = 4, 120
    seq = _obs_sequence(n, steps)
    batch = cls(observer_on_after_s=0.1) if cls is ADRCPolicy else cls()
    singles = [cls(observer_on_after_s=0.1) if cls is ADRCPolicy else cls() for _ in range(n)]
    for j in range(steps):
        starts = np.zeros(n, dtype=bool) if j else np.ones(n, dtype=bool)
        if j == 60:
            starts[2] = True  # env 2 starts a new episode mid-way
        actions, _ = batch.predict(seq[j], episode_start=starts)
        expected = [p.predict(seq[j, k], episode_start=bool(starts[k]))[0] for k, p in enumerate(singles)]
        assert_allclose(actions, np.array(expected), rtol=1e-9, atol=1e-4)  # rad/s; sqrt of ~1e-15 N near 0
    assert_allclose(batch.last_wrench, singles[0].last_wrench, rtol=1e-9, atol=1e-9)
    if cls is ADRCPolicy:
        assert_allclose(batch.disturbance_estimate, singles[0].disturbance_estimate, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("cls", [ADRCPolicy, SMCPolicy, PDPolicy], ids=lambda c: c.__name__)
def test_the_compiled_wrench_rows_give_the_numpy_batch_to_the_bit(cls, monkeypatch) -> None:
    """Where numba is installed, a batch's wrench (and ADRC's acceleration of the achieved wrench) come from
    compiled loops over the same kernels: the actions, wrenches and estimates equal the numpy path's to the bit,
    saturated steps included (a large reference jump)."""
    pytest.importorskip("numba")
    from hexa_gym.controllers import base

    seq = _obs_sequence(6, 80, seed=3)
    seq[40:, :, 12] += 3.0  # the reference x jumps 3 m: the rotors saturate
    runs = []
    for compiled in (base._numba, None):
        monkeypatch.setattr(base, "_numba", compiled)
        policy = cls(observer_on_after_s=0.1) if cls is ADRCPolicy else cls()
        actions, wrenches, cut = [], [], 0
        for j in range(80):
            actions.append(policy.predict(seq[j], episode_start=np.full(6, j == 0))[0])
            wrenches.append(policy._batch.last_wrench.copy())
            cut += int(np.abs(policy._batch.last_wrench - policy._batch.last_achieved).max() > 1e-6)
        extra = policy._batch.observer.estimates.copy() if cls is ADRCPolicy else policy._batch.last_achieved
        runs.append((np.array(actions), np.array(wrenches), np.array(extra)))
        assert cut > 0  # some steps asked for a wrench the rotors could not give
    for got, numpy_path in zip(*runs):
        assert np.array_equal(got, numpy_path)


def test_batch_and_single_bad_episode_start() -> None:
    policy = PDPolicy()
    with pytest.raises(ValueError, match="episode_start must be a bool"):
        policy.predict(hover_obs(), episode_start=[True, False, True])
    with pytest.raises(ValueError, match="episode_start must be a bool or have shape \\(2,\\)"):
        policy.predict(np.stack([hover_obs()] * 2), episode_start=[True, False, True])


def test_smc_batch_of_saturated_envs_equals_one_call_per_env() -> None:
    """Most envs here ask for wrenches the rotors cannot give (eq. 43 has no gravity term, so little thrust
    near the set point): the batched constrained allocation must give each env what a single call gives."""
    rng = np.random.default_rng(2)
    ref = np.array([0.0, 0.0, 2.0, 0.0, 0.0, 0.2])
    obs = np.stack(
        [build_observation(ref + rng.normal(0, 0.02, 6), rng.normal(0, 0.05, 6), ref, np.zeros(6), np.zeros(6))
         for _ in range(256)]
    )  # fmt: skip
    batch, single = SMCPolicy(), SMCPolicy()
    actions = batch.predict(obs)[0]
    saturated = []
    for o, a in zip(obs, actions):
        assert_allclose(a, single.predict(o)[0], rtol=1e-9, atol=1e-4)  # rad/s; sqrt of ~1e-15 N near 0
        saturated.append(single.saturated)
    assert np.mean(saturated) > 0.5
