"""Classical policies in closed loop in TiltedHexarotor-v0 (issue 3), their default gains and the closed-form B2.

Interface and bad input: tests/test_controllers_input.py; batched predict: tests/test_controllers_batch.py.
"""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from numpy.testing import assert_allclose

from hexa_gym.controllers import ADRCPolicy, ObserverGains, PDPolicy, SMCGains, SMCPolicy
from hexa_gym.controllers.gains import CHANNELS
from hexa_gym.controllers.stability import worst_spectral_radius
from hexa_gym.model.dynamics import delta_1, input_matrix, input_matrix_inverse
from hexa_gym.model.params import HexarotorParams
from hexa_gym.task.observation import build_observation
from hexa_gym.task.trajectories import Hover, YawSetPoint

P = HexarotorParams()
SETTLED_S = 1.0  # the error is judged over the last second of each run


def hover_obs(pose=(0.0, 0.0, 2.0, 0.0, 0.0, 0.0), ref=(0.0, 0.0, 2.0, 0.0, 0.0, 0.0)) -> np.ndarray:
    return build_observation(pose, np.zeros(6), ref, np.zeros(6), np.zeros(6))


def fly(policy_cls, task, duration: float, initial_state="air", force=None, seed: int = 0, **kwargs):
    """Run one episode; return the policy, the errors x1d - x1 (n, 6) and the actions (n, 6)."""
    env = gym.make("TiltedHexarotor-v0", task=task, duration=duration, initial_state=initial_state)
    policy = policy_cls.from_env(env, **kwargs)
    obs, _ = env.reset(seed=seed)
    if force is not None:
        env.unwrapped.set_external_wrench("test", force, (0.0, 0.0, 0.0))
    errors, actions, start, done = [], [], True, False
    while not done:
        action, _ = policy.predict(obs, episode_start=start)
        start = False
        obs, _, terminated, truncated, _ = env.step(action)
        assert not terminated, "crashed"
        done = truncated
        errors.append(obs[12:18] - obs[0:6])
        actions.append(action)
    env.close()
    return policy, np.array(errors), np.array(actions)


def settled(errors: np.ndarray, hz: float = 250.0) -> np.ndarray:
    return errors[-int(SETTLED_S * hz) :]


# ----------------------------------------------------------------------------- construction
@pytest.mark.parametrize("cls", [ADRCPolicy, SMCPolicy, PDPolicy], ids=lambda c: c.__name__)
def test_default_construction_and_from_env(cls) -> None:
    policy = cls()
    assert policy.control_dt == pytest.approx(1.0 / 250.0)
    assert policy.params == HexarotorParams()
    action, state = policy.predict(hover_obs())
    assert action.shape == (6,) and state is None
    if cls is not SMCPolicy:  # eq. 43 has no gravity compensation (docs/paper-notes.md#e10)
        assert_allclose(action, P.hover_speed, rtol=1e-6)  # at rest on the set point: hover speeds
    env = gym.make("TiltedHexarotor-v0", control_hz=100, params=HexarotorParams(mass=2.3))
    policy = cls.from_env(env)
    assert policy.control_dt == pytest.approx(env.unwrapped.control_dt)
    assert policy.params is env.unwrapped.params
    assert policy.predict(hover_obs())[0].dtype == env.action_space.dtype
    env.close()


def test_default_gains_are_stable_at_250_hz_and_paper_gains_warn() -> None:
    """docs/paper-notes.md#e9: the sampled loop (ZOH + motor lag + observer) is stable with the defaults only."""
    radii = ADRCPolicy().stability_margins
    assert set(radii) == set(CHANNELS) and max(radii.values()) < 0.99
    with pytest.warns(RuntimeWarning, match="roll.*pitch.*yaw"):
        ADRCPolicy(gains="paper")
    with pytest.warns(
        RuntimeWarning, match=r"channel\(s\) yaw \("
    ):  # docs/paper-notes.md#e9: at 1 kHz only yaw is lost
        ADRCPolicy(gains="paper", control_hz=1000.0, observer_gains=ObserverGains(eps=0.01))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ADRCPolicy(control_hz=1000.0)
    assert worst_spectral_radius(2500.0, 5000.0, 0.004, (0.0125, 0.025)) > 1.0  # yaw, Table 1
    # the docs/paper-notes.md#e9 table: roll/pitch derivative gains about 30-490 at 250 Hz
    assert worst_spectral_radius(800.0, 30.0, 0.004, (0.0125, 0.025)) < 1.0
    assert worst_spectral_radius(800.0, 520.0, 0.004, (0.0125, 0.025)) > 1.0


def test_smc_default_is_scaled_to_authority() -> None:
    """docs/paper-notes.md#e11: attitude switching torques within the rotors' authority at hover."""
    g = SMCPolicy().gains
    torque = np.asarray(g.kp[3:]) * np.asarray(P.inertia)
    a = P.alpha
    t_h = P.mass * P.g / (6.0 * math.cos(a))  # hover thrust per rotor, N
    p_arm = P.arm_length * math.cos(a) + P.sigma * math.sin(a)
    q_arm = P.sigma * math.cos(a) - P.arm_length * math.sin(a)
    authority = np.array([2 * math.sqrt(3) * p_arm * t_h, 3 * p_arm * t_h, 6 * abs(q_arm) * t_h])
    # 1.30, 1.126, 0.703 N m; derivation: tests/test_dynamics.py::test_authority_matches_closed_form
    assert_allclose(torque, 0.5 * authority, rtol=1e-6)
    assert g.kp[:3] == (2.0, 2.0, 20.0) and g.switching == "sat"
    assert SMCGains.paper().kp[3:] == (800.0, 800.0, 2500.0)
    assert g.z_offset() == pytest.approx(9.81 / 200.0)


def test_policies_use_the_dynamics_b2_and_delta1() -> None:
    """The laws' ``B2^-1 a`` and ``B2 u`` (one env in floats, a batch in arrays) and PD's ``delta_1`` equal the
    matrix forms of :mod:`hexa_gym.model.dynamics` with the nominal params; PD with zero errors asks for ``-delta_1``."""
    rng = np.random.default_rng(0)
    policy = PDPolicy()
    n = 5
    obs = np.zeros((n, 30))
    obs[:, 3:6] = rng.uniform(-1, 1, (n, 3))
    obs[:, 9:12] = rng.uniform(-2, 2, (n, 3))
    obs[:, 12:24] = obs[:, 0:12]  # the reference equals the state: no errors, no feedforward
    a = rng.normal(0, 3, (n, 6))
    att_b = policy._attitude(obs.T)
    u_b = np.stack(policy._wrench(a.T, att_b), axis=1)
    bu_b = np.stack(policy._accel(u_b.T, att_b), axis=1)
    for i in range(n):
        eta, eta_dot = obs[i, 3:6], obs[i, 9:12]
        att = policy._attitude(obs[i].tolist())
        u = policy._wrench(a[i].tolist(), att)
        assert_allclose(u, input_matrix_inverse(eta, P.mass, P.inertia) @ a[i], atol=1e-12)
        assert_allclose(policy._accel(u, att), a[i], atol=1e-12)
        assert_allclose(input_matrix(eta, P.mass, P.inertia) @ u, a[i], atol=1e-12)
        assert_allclose(u_b[i], u, atol=1e-12)
        assert_allclose(bu_b[i], a[i], atol=1e-12)
        assert_allclose(policy.desired_acceleration(obs[i]), -delta_1(eta, eta_dot, P.mass, P.inertia, P.g), atol=1e-12)


def test_pd_warns_for_sampled_unstable_gains_like_adrc() -> None:
    """Issue 11 #18: Table 1's attitude gains are unstable at 250 Hz with the motor lag (docs/paper-notes.md#e9)."""
    with pytest.warns(RuntimeWarning, match="PDPolicy: at 250 Hz .* unstable in channel"):
        PDPolicy(gains="paper")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        PDPolicy()


# ----------------------------------------------------------------------------- closed loop
def test_adrc_takes_off_and_holds_hover_to_a_millimetre() -> None:
    policy, err, _ = fly(ADRCPolicy, Hover((0.0, 0.0, 2.0)), duration=6.0, initial_state="ground")
    assert np.max(np.abs(settled(err)[:, :3])) < 1e-3  # m
    assert np.max(np.abs(settled(err)[:, 3:])) < 1e-3  # rad
    assert_allclose(policy.disturbance_force_world, [0.0, 0.0, -P.weight], atol=0.05)  # docs/paper-notes.md#e6: -20.6 N
    assert_allclose(policy.disturbance_estimate[2], -9.81, atol=0.02)


def test_lateral_force_rejected_by_adrc_but_not_by_pd() -> None:
    """0.5 N along x: ADRC < 1 mm steady state, PD settles at F / (m kp) = 26.5 mm."""
    force = (0.5, 0.0, 0.0)
    adrc, err_adrc, _ = fly(ADRCPolicy, Hover((0.0, 0.0, 2.0)), duration=5.0, force=force)
    assert np.max(np.abs(settled(err_adrc)[:, :3])) < 1e-3
    assert_allclose(adrc.disturbance_force_world[0], 0.5, atol=0.01)
    pd, err_pd, _ = fly(PDPolicy, Hover((0.0, 0.0, 2.0)), duration=5.0, force=force)
    predicted = pd.steady_state_offset(force)[0]
    assert predicted == pytest.approx(0.5 / (P.mass * 9.0))
    assert_allclose(-settled(err_pd)[-1, 0], predicted, rtol=0.05)  # the body is pushed to +x


def test_smc_boundary_layer_z_offset_e10() -> None:
    policy, err, _ = fly(SMCPolicy, Hover((0.0, 0.0, 2.0)), duration=5.0)
    expected = policy.gains.z_offset(P.g)  # g phi / (K_z Lambda_z) = 4.9 cm
    assert expected == pytest.approx(0.049, abs=1e-3)
    assert_allclose(np.mean(settled(err)[:, 2]), expected, rtol=0.2)


@pytest.mark.slow
def test_adrc_beats_smc_on_set_point_with_yaw() -> None:
    """Section 5.3: (0, 0, 2) m with 10 deg yaw, from the ground (minimum-jerk reference over 3 s)."""
    task = YawSetPoint((0.0, 0.0, 2.0), math.radians(10.0), start=(0.0, 0.0, 0.1, 0.0, 0.0, 0.0), duration=3.0)
    _, err_adrc, _ = fly(ADRCPolicy, task, duration=8.0, initial_state="ground")
    _, err_smc, _ = fly(SMCPolicy, task, duration=8.0, initial_state="ground")
    ss_adrc = np.max(np.linalg.norm(settled(err_adrc), axis=1))
    ss_smc = np.max(np.linalg.norm(settled(err_smc), axis=1))
    assert ss_adrc < 1e-3 and ss_smc > 0.04
    assert ss_adrc < 0.05 * ss_smc


def test_observer_on_after_s_keeps_estimate_out_of_the_loop() -> None:
    policy, err, _ = fly(ADRCPolicy, Hover((0.0, 0.0, 2.0)), duration=1.0, observer_on_after_s=0.5)
    assert policy.observer_active
    assert np.max(err[:120, 2]) > 0.05  # sags without gravity compensation for the first 0.5 s
    assert_allclose(policy.disturbance_estimate[2], -9.81, atol=0.1)  # the observer ran all along
    policy.predict(hover_obs(), episode_start=True)
    assert not policy.observer_active


def test_adrc_in_wrench_mode_env() -> None:
    env = gym.make("TiltedHexarotor-v0", task=Hover((0.3, -0.2, 1.5)), duration=3.0, action_mode="wrench")
    policy = ADRCPolicy.from_env(env)
    assert policy.action_mode == "wrench"
    obs, _ = env.reset(seed=0, options={"initial_state": {"position": [0.0, 0.0, 1.4]}})
    for i in range(750):
        action, _ = policy.predict(obs, episode_start=i == 0)
        assert action.shape == (6,)
        obs, *_ = env.step(action)
    assert np.max(np.abs(obs[12:15] - obs[0:3])) < 2e-3
    env.close()


def test_same_seed_gives_identical_actions() -> None:
    runs = [fly(ADRCPolicy, Hover((0.1, 0.0, 1.5)), duration=1.0, initial_state="ground", seed=3)[2] for _ in range(2)]
    np.testing.assert_array_equal(runs[0], runs[1])


def test_sb3_evaluate_policy_runs_adrc() -> None:
    evaluation = pytest.importorskip("stable_baselines3.common.evaluation")
    from stable_baselines3.common.monitor import Monitor

    env = Monitor(gym.make("TiltedHexarotor-v0", task=Hover((0.0, 0.0, 1.0)), duration=1.0))
    policy = ADRCPolicy.from_env(env)
    mean_reward, std_reward = evaluation.evaluate_policy(policy, env, n_eval_episodes=2, deterministic=True)
    assert np.isfinite(mean_reward) and std_reward == pytest.approx(0.0, abs=1e-6)
    env.close()


def test_paper_smc_loses_control_e11() -> None:
    """Table 1 + sign as printed: the attitude gains ask far more torque than the rotors have (docs/paper-notes.md#e11).

    The rotors sit at a limit nearly all the time and SMC does not hold the hover: with the
    prioritised allocation thrust and roll/pitch are kept, so it no longer falls, but yaw (the
    first to give way) runs off and the position drifts by tens of centimetres.
    """
    env = gym.make("TiltedHexarotor-v0", task=Hover((0.0, 0.0, 2.0)), duration=5.0)
    policy = SMCPolicy.from_env(env, gains="paper")
    obs, _ = env.reset(seed=0)
    terminated = truncated = False
    errors, saturated = [], []
    while not (terminated or truncated):
        obs, _, terminated, truncated, _ = env.step(policy.predict(obs)[0])
        errors.append(np.linalg.norm(obs[12:15] - obs[0:3]))
        saturated.append(policy.saturated)
    assert terminated or max(errors) > 0.2
    assert np.mean(saturated) > 0.9
    env.close()


def test_yaw_step_keeps_position_with_prioritised_allocation() -> None:
    """Issue 9: a 90 deg yaw step at (0, 0, 2) m asks more yaw torque than the rotors have.

    Clipping rotor by rotor turned that into a 13.7 cm altitude dip; the prioritised allocation
    lets yaw give way and keeps the thrust, so the position error stays below 3 cm throughout.
    """
    task = YawSetPoint((0.0, 0.0, 2.0), math.radians(90.0), start=(0.0, 0.0, 2.0, 0.0, 0.0, 0.0), t0=1.0)
    env = gym.make("TiltedHexarotor-v0", task=task, duration=6.0, initial_state="air")
    policy = ADRCPolicy.from_env(env)
    obs, _ = env.reset(seed=0)
    errors, saturated, start, done = [], [], True, False
    while not done:
        action, _ = policy.predict(obs, episode_start=start)
        start = False
        obs, _, terminated, truncated, info = env.step(action)
        assert not terminated
        done = truncated
        errors.append(np.linalg.norm(obs[12:15] - obs[0:3]))
        saturated.append(bool(info["saturated"].any()))
    env.close()
    assert any(saturated)  # the step does saturate the rotors ...
    assert max(errors) < 0.03  # ... and the position holds
    assert abs(obs[5] - math.radians(90.0)) < math.radians(1.0)
