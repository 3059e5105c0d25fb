"""The zero-error actor and the batched ResidualPolicy: a residual with nothing to correct adds nothing."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
torch = pytest.importorskip("torch")

from gymnasium import spaces  # noqa: E402

from hexa_gym.controllers import PDPolicy  # noqa: E402
from hexa_gym.rl import ResidualPolicy  # noqa: E402
from hexa_gym.rl.features import ERROR_FEATURES, FEATURE_NAMES, N_FEATURES  # noqa: E402
from hexa_gym.rl.network import ZeroErrorMlpExtractor, ZeroErrorPolicy  # noqa: E402
from hexa_gym.task.observation import EULER, POSITION, REF_POSE, build_observation  # noqa: E402


def _random_actor(seed: int = 0) -> ZeroErrorPolicy:
    """A ZeroErrorPolicy with every weight (biases included) drawn far from SB3's small initial ones."""
    obs = spaces.Box(-10.0, 10.0, (N_FEATURES,), np.float32)
    act = spaces.Box(-1.0, 1.0, (6,), np.float32)
    policy = ZeroErrorPolicy(obs, act, lambda _: 3e-4, net_arch=[64, 64])
    gen = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for p in policy.parameters():
            p.copy_(torch.randn(p.shape, generator=gen))
    return policy


def _mean(policy: ZeroErrorPolicy, features: np.ndarray) -> np.ndarray:
    with torch.no_grad():
        return policy.get_distribution(torch.as_tensor(features, dtype=torch.float32)).mode().numpy()


def test_error_features_are_the_tracking_errors_and_their_integral():
    context = [n for n, e in zip(FEATURE_NAMES, ERROR_FEATURES) if not e]
    assert context == ["phi", "theta", "ref_ddx", "ref_ddy", "ref_ddz"]
    assert sum(ERROR_FEATURES) == 16


def test_zero_error_actor_is_exactly_zero_at_zero_error_whatever_the_context():
    policy = _random_actor()
    assert policy.action_net.bias is None
    rng = np.random.default_rng(1)
    f = rng.uniform(-3.0, 3.0, (200, N_FEATURES)).astype(np.float32)
    f0 = f * ~np.array(ERROR_FEATURES)  # errors zero, roll, pitch and reference acceleration as drawn
    np.testing.assert_array_equal(_mean(policy, f0), np.zeros((200, 6), np.float32))
    # and it is a real function of the errors: random weights of size 1 give outputs of order 1
    assert np.median(np.abs(_mean(policy, f))) > 0.1


def test_zero_error_extractor_needs_the_residual_features():
    with pytest.raises(ValueError, match="feature_dim must be 21"):
        ZeroErrorMlpExtractor(20, net_arch=[8], activation_fn=torch.nn.Tanh)


def _hover_observations(n: int) -> np.ndarray:
    """n observations on a perfect track: the state equals a hover reference (1, 1, 2) m with 10 deg yaw."""
    ref = np.array([1.0, 1.0, 2.0, 0.0, 0.0, np.radians(10.0)])
    return np.stack([build_observation(ref, np.zeros(6), ref, np.zeros(6), np.zeros(6)) for _ in range(n)])


def test_shipped_residual_adds_nothing_on_a_perfect_track():
    policy = ResidualPolicy.load()
    obs = _hover_observations(3)
    assert np.all(obs[:, REF_POSE][:, :3] == obs[:, POSITION]) and np.all(obs[:, REF_POSE][:, 3:] == obs[:, EULER])
    speeds, _ = policy.predict(obs, episode_start=np.ones(3, bool))
    base, _ = PDPolicy().predict(obs)
    np.testing.assert_array_equal(policy.residual, np.zeros(6))
    np.testing.assert_allclose(speeds, base, rtol=1e-9)


def test_batched_residual_policy_is_one_vehicle_at_a_time():
    rng = np.random.default_rng(2)
    obs = _hover_observations(3)
    batch = ResidualPolicy.load()
    singles = [ResidualPolicy.load() for _ in range(3)]
    starts = np.ones(3, bool)
    for k in range(12):  # residual recomputed every 5 calls; vehicle 1 restarts at call 7
        o = obs + rng.normal(0.0, 0.01, obs.shape) * (np.arange(30) < 12)
        if k == 7:
            starts[1] = True
        out, _ = batch.predict(o, episode_start=starts)
        expected = np.stack([p.predict(o[i], episode_start=bool(starts[i]))[0] for i, p in enumerate(singles)])
        np.testing.assert_allclose(out, expected, rtol=1e-6, atol=1e-4)  # rad/s; float32 actor, batch vs row sums
        starts[:] = False
