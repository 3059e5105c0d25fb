"""VectorWrenchSchedule's forms: fn(t), fn(t, state) (per vehicle or vectorized) and the piecewise-constant table."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from numpy.testing import assert_allclose

from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv
from hexa_gym.model.params import HexarotorParams
from hexa_gym.vector import TiltedHexarotorVectorEnv
from hexa_gym.wrappers import WrenchSchedule
from hexa_gym.wrappers.vector import VectorWrenchSchedule

P = HexarotorParams()
CLIMB = np.full((2, 6), 1.02 * P.hover_speed)  # rad/s: the vehicles climb, so the velocity is not zero
TABLE = [(0.02, (1.0, 0.0, 0.0)), (0.04, (0.0, -2.0, 0.0), (0.0, 0.0, 0.1)), (0.06, (0.0, 0.0, 0.0))]


def forces(env, steps):
    """The force and torque that VectorWrenchSchedule set at each step (read back from the engine), (steps, N, 3)."""
    out = []
    for _ in range(steps):
        env.step(CLIMB)
        out.append(env.env.unwrapped.source_wrench(env.source))
    return np.array([f for f, _ in out]), np.array([t for _, t in out])


def test_table_rows_hold_from_their_start_at_each_vehicles_own_time():
    """Control step k starts at t = k / 250 s: rows start at 0.02, 0.04, 0.06 s, i.e. steps 5, 10 and 15; vehicle 1
    is set 3 steps behind (as after an autoreset) and sees each row 3 steps later."""
    envs = TiltedHexarotorVectorEnv(2)
    wrapped = VectorWrenchSchedule(envs, table=TABLE)
    wrapped.reset(seed=0)
    f, t = forces(wrapped, 3)
    envs._state.steps[1] = 0
    f2, t2 = forces(wrapped, 17)
    f, t = np.concatenate([f, f2]), np.concatenate([t, t2])
    k0 = np.arange(20)  # vehicle 0's step index
    k1 = np.concatenate([np.arange(3), np.arange(17)])
    for k, veh in ((k0, 0), (k1, 1)):
        want_fx = np.where((k >= 5) & (k < 10), 1.0, 0.0)
        want_fy = np.where((k >= 10) & (k < 15), -2.0, 0.0)
        assert_allclose(f[:, veh, 0], want_fx)
        assert_allclose(f[:, veh, 1], want_fy)
        assert_allclose(t[:, veh, 2], np.where((k >= 10) & (k < 15), 0.1, 0.0))


def test_function_of_time_and_state_is_called_per_vehicle_as_the_single_env_calls_it():
    """Linear drag fn(t, s) = -0.5 s.velocity: the force is -0.5 times each vehicle's velocity at the step's start;
    vectorized=True gives the same forces; each vehicle flies as a single env under WrenchSchedule (to 1e-9 m)."""

    def drag(t, s):
        return -0.5 * s.velocity

    per = VectorWrenchSchedule(TiltedHexarotorVectorEnv(2), fn=drag)
    batch = VectorWrenchSchedule(TiltedHexarotorVectorEnv(2), fn=drag, vectorized=True)
    sync = gym.vector.SyncVectorEnv([lambda: WrenchSchedule(TiltedHexarotorEnv(), fn=drag)] * 2)
    for env in (per, batch, sync):
        env.reset(seed=1)
    for _ in range(40):
        v = per.env.unwrapped.true_state.velocity
        o1, *_ = per.step(CLIMB)
        o2, *_ = batch.step(CLIMB)
        o3, *_, info = sync.step(CLIMB)
        assert_allclose(per.env.unwrapped.source_wrench("WrenchSchedule")[0], -0.5 * v, rtol=0, atol=1e-15)
        assert_allclose(o1, o2, rtol=0, atol=1e-15)
        assert_allclose(o1[:, :12], o3[:, :12], rtol=0, atol=1e-9)
    assert np.all(v[:, 2] > 0.01)  # m/s: climbing, so the drag is a real force
    sync.close()


def test_bad_forms_raise_errors_naming_the_argument():
    envs = TiltedHexarotorVectorEnv(2)
    with pytest.raises(ValueError, match="exactly one of fn"):
        VectorWrenchSchedule(envs)
    with pytest.raises(ValueError, match="exactly one of fn"):
        VectorWrenchSchedule(envs, fn=lambda t: (0, 0, 0), table=TABLE)
    with pytest.raises(ValueError, match="strictly increasing"):
        VectorWrenchSchedule(envs, table=[(1.0, (0, 0, 0)), (0.5, (0, 0, 0))])
    with pytest.raises(ValueError, match="vectorized=True needs fn"):
        VectorWrenchSchedule(envs, fn=lambda t: (0, 0, 0), vectorized=True)
    with pytest.raises(TypeError, match="fn must be callable"):
        VectorWrenchSchedule(envs, fn=3)
    wrapped = VectorWrenchSchedule(envs, fn=lambda t, s: np.zeros((2, 2)), vectorized=True)
    wrapped.reset(seed=0)
    with pytest.raises(ValueError, match=r"forces \(2, 3\), wrenches \(2, 6\)"):
        wrapped.step(CLIMB)
    wrapped = VectorWrenchSchedule(TiltedHexarotorVectorEnv(2), fn=lambda t, s: (1e9, 0.0, 0.0))
    wrapped.reset(seed=0)
    with pytest.raises(ValueError, match="out-of-bounds wrench"):
        wrapped.step(CLIMB)
