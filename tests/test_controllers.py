"""Classical policies: interface, bad input, and closed loop in TiltedHexarotor-v0 (issue 3)."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from numpy.testing import assert_allclose

from hexa_gym.controllers import SMESO, ADRCPolicy, FeedbackGains, ObserverGains, PDPolicy, SMCGains, SMCPolicy
from hexa_gym.controllers.gains import CHANNELS
from hexa_gym.controllers.stability import worst_spectral_radius
from hexa_gym.dynamics import delta_1, input_matrix, input_matrix_inverse
from hexa_gym.observation import build_observation
from hexa_gym.params import HexarotorParams
from hexa_gym.trajectories import Hover, YawSetPoint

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


def test_closed_form_b2_and_delta1_match_dynamics() -> None:
    rng = np.random.default_rng(0)
    policy = PDPolicy()
    for _ in range(5):
        eta, eta_dot, a = rng.uniform(-1, 1, 3), rng.uniform(-2, 2, 3), rng.normal(0, 3, 6)
        u, cache = policy._wrench_from_accel(list(a), list(eta))
        assert_allclose(u, input_matrix_inverse(eta, P.mass, P.inertia) @ a, atol=1e-12)
        assert_allclose(policy._accel_from_wrench(u, cache), a, atol=1e-12)
        assert_allclose(input_matrix(eta, P.mass, P.inertia) @ u, a, atol=1e-12)
        assert_allclose(
            policy._delta_1(list(eta), list(eta_dot)), delta_1(eta, eta_dot, P.mass, P.inertia, P.g), atol=1e-12
        )


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    ("factory", "match"),
    [
        (lambda: FeedbackGains(kp=(9, 9, 16, 100, 100, -1)), "'yaw'.*Hurwitz"),
        (lambda: FeedbackGains(kd=(6, 0, 8, 20, 20, 12)), "'y'.*Hurwitz"),
        (lambda: FeedbackGains(kp=(1, 2, 3)), "6 values"),
        (lambda: SMCGains(kp=(2, 2, 0, 1, 1, 1)), r"kp\[z\]"),
        (lambda: SMCGains(phi=-1.0), r"phi\[x\]"),
        (lambda: SMCGains(switching="tanh"), "switching"),
        (lambda: ADRCPolicy(gains="fast"), "gains must be"),
        (lambda: ADRCPolicy(observer_gains=ObserverGains(eps=-1.0)), "eps must be"),
        (lambda: ADRCPolicy(observer_on_after_s=-1.0), "observer_on_after_s"),
        (lambda: SMCPolicy(control_hz=0.0), "control period"),
        (lambda: PDPolicy(action_mode="torques"), "action_mode"),
    ],
    ids=["kp-yaw", "kd-y", "kp-len", "smc-kp", "smc-phi", "smc-switch", "preset", "eps", "on-after", "rate", "mode"],
)
def test_bad_construction_raises(factory, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        factory()


@pytest.mark.parametrize("cls", [ADRCPolicy, SMCPolicy, PDPolicy], ids=lambda c: c.__name__)
def test_bad_observation_raises(cls) -> None:
    policy = cls()
    with pytest.raises(ValueError, match="shape"):
        policy.predict(np.zeros(29))
    with pytest.raises(ValueError, match="shape"):
        policy.predict(np.zeros((2, 3, 30)))
    obs = hover_obs()
    obs[4] = np.nan
    obs[20] = np.inf
    with pytest.raises(ValueError, match="non-finite.*theta, ref_dz"):
        policy.predict(obs)


# ----------------------------------------------------------------------------- batches, state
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


def test_batch_and_single_bad_episode_start() -> None:
    policy = PDPolicy()
    with pytest.raises(ValueError, match="episode_start must be a bool"):
        policy.predict(hover_obs(), episode_start=[True, False, True])
    with pytest.raises(ValueError, match="episode_start must be a bool or have shape \\(2,\\)"):
        policy.predict(np.stack([hover_obs()] * 2), episode_start=[True, False, True])


# ----------------------------------------------------------------------------- hardening (issue 11)
def test_smeso_with_three_channels_works_and_bad_angle_channels_are_named() -> None:
    """Issue 11 #11: SMESO(n_channels=3) raised IndexError (its default angle channels were 3-5)."""
    from hexa_gym.controllers import SMESO

    obs = SMESO(n_channels=3)
    obs.reset(x1=np.zeros(3))
    obs.update(np.full(3, 0.01), np.zeros(3))
    assert obs.x3_hat.shape == (3,) and np.all(np.isfinite(obs.x3_hat))
    with pytest.raises(ValueError, match="angle_channels"):
        SMESO(n_channels=3, angle_channels=(3,))
    with pytest.raises(ValueError, match="n_channels"):
        SMESO(n_channels=0)


@pytest.mark.parametrize("cls", [ADRCPolicy, SMCPolicy, PDPolicy], ids=lambda c: c.__name__)
@pytest.mark.parametrize("value", [1e308, 6e307, -1e7])
def test_huge_finite_observation_is_rejected_not_turned_into_nan(cls, value) -> None:
    """Issue 11 #12: PD at 1e308 and ADRC at 6e307 returned NaN actions silently."""
    policy = cls()
    policy.predict(hover_obs(), episode_start=True)
    obs = hover_obs()
    obs[0] = value
    with pytest.raises(ValueError, match="x exceed"):
        policy.predict(obs)
    with pytest.raises(ValueError, match="x exceed"):
        policy.predict(np.stack([hover_obs(), obs]))


@pytest.mark.parametrize("dtype", [np.int8, np.int64, bool, "U3"])
def test_non_float_action_dtype_is_rejected(dtype) -> None:
    """Issue 11 #13: ADRCPolicy(dtype=np.int8) returned speeds wrapped to -115."""
    with pytest.raises(TypeError, match="dtype must be a floating-point dtype"):
        ADRCPolicy(dtype=dtype)
    assert PDPolicy(dtype=np.float32).predict(hover_obs())[0].dtype == np.float32


def test_pd_warns_for_sampled_unstable_gains_like_adrc() -> None:
    """Issue 11 #18: Table 1's attitude gains are unstable at 250 Hz with the motor lag (docs/paper-notes.md#e9)."""
    with pytest.warns(RuntimeWarning, match="PDPolicy: at 250 Hz .* unstable in channel"):
        PDPolicy(gains="paper")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        PDPolicy()


@pytest.mark.parametrize(
    ("factory", "error", "match"),
    [
        (lambda: PDPolicy(control_hz=""), TypeError, "control_hz"),
        (lambda: PDPolicy(control_hz=[1.0, 2.0]), TypeError, "control_hz"),
        (lambda: PDPolicy(control_hz=None), TypeError, "control_hz"),
        (lambda: PDPolicy(control_dt=1e300), ValueError, "control_dt"),
        (lambda: SMCPolicy(params={"mass": 2.0}), TypeError, "params"),
        (lambda: SMCPolicy(feedforward="yes"), TypeError, "feedforward"),
        (lambda: ADRCPolicy(gravity_prior=None), TypeError, "gravity_prior"),
        (lambda: SMESO(angle_channels=(7,)), ValueError, "angle_channels"),
        (lambda: SMESO(angle_channels=True), TypeError, "angle_channels"),
        (lambda: SMESO(n_channels=1e308), TypeError, "n_channels"),
        (lambda: SMESO(n_channels=10**12), ValueError, "n_channels"),
        (lambda: ObserverGains(eps=1e-300), ValueError, "eps"),
        (lambda: SMCGains(kp="fast"), TypeError, "kp"),
    ],
    ids=lambda v: v.__name__ if isinstance(v, type) else None,
)
def test_bad_arguments_are_named(factory, error, match: str) -> None:
    """issue 11: every bad constructor argument gets a ValueError/TypeError naming it (tests/test_fuzz.py searches)."""
    with pytest.raises(error, match=match):
        factory()


@pytest.mark.parametrize("cls", [ADRCPolicy, SMCPolicy, PDPolicy], ids=lambda c: c.__name__)
def test_complex_observation_is_rejected(cls) -> None:
    with pytest.raises(TypeError, match="observation must hold real numbers"):
        cls().predict(hover_obs() + 1j)


def test_model_mismatch_moved_to_wrappers() -> None:
    from hexa_gym.evaluation.scenarios import ModelMismatch as OldHome
    from hexa_gym.wrappers import ModelMismatch

    assert OldHome is ModelMismatch
    env = ModelMismatch(gym.make("TiltedHexarotor-v0"), mass_factor=1.2, inertia_factor=1.3)
    env.reset(seed=0)
    base = env.unwrapped
    assert_allclose(base.true_params.mass, 1.2 * base.params.mass, rtol=1e-12)
    assert_allclose(base.true_params.inertia, 1.3 * np.asarray(base.params.inertia), rtol=1e-12)
    env.close()
    with pytest.raises(ValueError, match="mass_factor"):
        ModelMismatch(gym.make("TiltedHexarotor-v0"), mass_factor=0.0)


def test_observer_rejects_a_vanishing_step() -> None:
    # found by the fuzz suite's explore profile: dt = 4e-226 s failed later with a message not naming dt
    with pytest.raises(ValueError, match="dt must be in"):
        SMESO(dt=4.337977171065108e-226)
