"""The vector env's numba path against its numpy path and the single env's arithmetic, and its reward switch."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from hexa_gym.model.params import HexarotorParams
from hexa_gym.vector import BatchParams, TiltedHexarotorVectorEnv

P = HexarotorParams()


def test_numba_kernel_takes_the_numpy_step():
    """engine="numba" compiles the same kernels: the same states as engine="numpy" (per-env params, wrench, fault)."""
    pytest.importorskip("numba")
    batch = BatchParams.from_arrays(P, 3, mass=[2.1, 2.3, 1.9], alpha_deg=[20.0, 18.0, 22.0])
    runs = []
    for engine in ("numpy", "numba"):
        envs = TiltedHexarotorVectorEnv(3, true_params=batch, engine=engine, initial_state="ground")
        envs.reset(seed=0)
        envs.set_external_wrench("w", np.array([[0.3, 0, 0], [0, -0.2, 0], [0, 0, 0]]), (0.0, 0.01, 0.0))
        envs.set_rotor_effectiveness([1, 1, 0.7, 1, 1, 1], env_ids=[1])
        rng = np.random.default_rng(1)
        for _ in range(200):
            obs, *_ = envs.step(1.02 * P.hover_speed + rng.uniform(-20, 20, (3, 6)))
        runs.append(obs)
    assert_allclose(runs[1], runs[0], atol=1e-9)


def test_numba_observation_is_the_single_envs_float_arithmetic():
    """engine="numba" computes the observed Euler angles and rates in the compiled loop, from the same kernels on
    floats: bit for bit what the single env's math gives for each vehicle's quaternion and body rates (numpy's
    vectorised arctan2 and arcsin may differ from them in the last bit)."""
    pytest.importorskip("numba")
    from hexa_gym.model.kinematics import euler_from_matrix, euler_rates_from_body_components, matrix_from_quaternion

    envs = TiltedHexarotorVectorEnv(64, engine="numba", initial_state="air")
    envs.reset(seed=4)
    rng = np.random.default_rng(5)
    s = envs._state
    q = rng.normal(size=(4, 64))
    s.quaternion[:] = q / np.sqrt((q * q).sum(axis=0))
    s.quaternion[:, 0] = (0.0, math.sin(0.7), 0.0, math.cos(0.7))  # pitch 80 deg: near the Euler singularity
    s.omega_body[:] = rng.normal(scale=3.0, size=(3, 64))
    obs = envs._observe()
    for i in range(64):
        phi, theta, psi = euler_from_matrix(matrix_from_quaternion(tuple(s.quaternion[:, i].tolist())))
        rates = euler_rates_from_body_components(phi, theta, *s.omega_body[:, i].tolist())
        assert obs[3:6, i].tolist() == [phi, theta, psi]
        assert obs[9:12, i].tolist() == list(rates)
    numpy_envs = TiltedHexarotorVectorEnv(64, engine="numpy", initial_state="air")
    numpy_envs.reset(seed=4)
    numpy_envs._state.quaternion[:], numpy_envs._state.omega_body[:] = s.quaternion, s.omega_body
    assert_allclose(numpy_envs._observe(), obs, rtol=1e-13, atol=1e-15)


def test_an_env_whose_rewards_nobody_reads_returns_zeros_and_flies_the_same():
    runs = []
    for compute in (True, False):
        envs = TiltedHexarotorVectorEnv(3, duration=0.2, initial_state="air")
        envs.compute_rewards = compute
        envs.reset(seed=1)
        rng = np.random.default_rng(2)
        steps = [envs.step(P.hover_speed + rng.uniform(-40, 40, (3, 6)))[:4] for _ in range(60)]  # autoresets too
        runs.append([np.array([step[k] for step in steps]) for k in range(4)])
    (obs, rewards, term, trunc), (obs_off, rewards_off, term_off, trunc_off) = runs
    assert np.array_equal(obs, obs_off) and np.array_equal(term, term_off) and np.array_equal(trunc, trunc_off)
    assert np.all(rewards_off == 0.0) and np.count_nonzero(rewards) > 100  # the tracking reward on (almost) every step
