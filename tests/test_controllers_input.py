"""Classical policies and their parts reject bad input with an error naming the argument (issues 3 and 11)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from numpy.testing import assert_allclose

from hexa_gym.controllers import SMESO, ADRCPolicy, FeedbackGains, ObserverGains, PDPolicy, SMCGains, SMCPolicy
from hexa_gym.task.observation import build_observation


def hover_obs(pose=(0.0, 0.0, 2.0, 0.0, 0.0, 0.0), ref=(0.0, 0.0, 2.0, 0.0, 0.0, 0.0)) -> np.ndarray:
    return build_observation(pose, np.zeros(6), ref, np.zeros(6), np.zeros(6))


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
