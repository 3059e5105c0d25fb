"""RL residual: the wrapper's arithmetic, training end to end, and checkpoint loading."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from gymnasium.wrappers import RescaleAction  # noqa: E402

from hexa_gym.controllers import PDPolicy  # noqa: E402
from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv  # noqa: E402
from hexa_gym.model.allocation import Allocator  # noqa: E402
from hexa_gym.model.kinematics import rotation_matrix  # noqa: E402
from hexa_gym.rl import SHIPPED_CHECKPOINT, ResidualActionWrapper, ResidualConfig, ResidualPolicy  # noqa: E402
from hexa_gym.rl.training import make_training_env, train  # noqa: E402
from hexa_gym.task.trajectories import Hover  # noqa: E402


class Recorder(gym.Wrapper):
    """Keeps the last action that reached the inner env."""

    def step(self, action):
        self.last_action = np.array(action, dtype=float)
        return self.env.step(action)


def test_applied_action_is_base_plus_scaled_residual():
    inner = TiltedHexarotorEnv(task=Hover((0.2, -0.1, 1.5, 0.0, 0.0, 0.3)), initial_state={"euler": [0.05, -0.04, 0.2]})
    rec = Recorder(inner)
    config = ResidualConfig(repeat=1)
    env = RescaleAction(ResidualActionWrapper(rec, base=PDPolicy.from_env(inner), config=config), -1.0, 1.0)
    env.reset(seed=0)
    raw_obs = inner._obs.copy()
    a = np.array([0.5, -0.25, 0.1, 0.2, -0.4, 0.3])
    env.step(a)

    alloc = Allocator(inner.params)
    base_speeds, _ = PDPolicy.from_env(inner).predict(raw_obs)
    residual = a * np.array(config.scale)
    expected = alloc.speeds_to_wrench(base_speeds)
    expected[:3] += rotation_matrix(raw_obs[3:6]).T @ residual[:3]
    expected[3:] += residual[3:]
    np.testing.assert_allclose(
        alloc.speeds_to_wrench(rec.last_action), expected, rtol=1e-5, atol=1e-6
    )  # float32 action
    env.close()


def test_zero_residual_reproduces_the_base():
    inner = TiltedHexarotorEnv()
    rec = Recorder(inner)
    env = ResidualActionWrapper(rec, config=ResidualConfig(repeat=1))
    env.reset(seed=0)
    raw_obs = inner._obs.copy()
    env.step(np.zeros(6))
    base_speeds, _ = PDPolicy.from_env(inner).predict(raw_obs)
    np.testing.assert_allclose(rec.last_action, base_speeds, rtol=1e-9)
    env.close()


def test_residual_observation_is_normalised_and_includes_tracking_error():
    env = ResidualActionWrapper(TiltedHexarotorEnv(task=Hover((0.1, 0.0, 1.0)), initial_state={"position": [0, 0, 1]}))
    feats, _ = env.reset(seed=0)
    assert feats.shape == (21,) and feats.dtype == np.float32 and env.observation_space.contains(feats)
    np.testing.assert_allclose(feats[0], 0.1 / env.config.position_scale_m, rtol=1e-6)  # x error 10 cm / 0.2 m
    env.close()


def test_wrapper_rejects_bad_inputs():
    with pytest.raises(ValueError, match="action_mode='speeds'"):
        ResidualActionWrapper(TiltedHexarotorEnv(action_mode="wrench"))
    with pytest.raises(TypeError, match="predict"):
        ResidualActionWrapper(TiltedHexarotorEnv(), base=object())
    with pytest.raises(ValueError, match="scale must be 6"):
        ResidualConfig(scale=(1.0, 2.0))


@pytest.mark.slow
def test_short_training_run_end_to_end(tmp_path):
    model, record = train(
        timesteps=2048, seed=1, n_envs=2, out=tmp_path, progress_bar=False, vec="dummy", engine="pybullet"
    )
    zip_path = tmp_path / "residual_ppo_pd.zip"
    assert zip_path.is_file() and (tmp_path / "residual_ppo_pd.json").is_file()
    assert (tmp_path / "tb").is_dir()
    assert record["versions"]["stable_baselines3"] and record["timesteps"] == 2048
    policy = ResidualPolicy.load(zip_path)
    env = TiltedHexarotorEnv()
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs)
    assert env.action_space.contains(action.astype(np.float32)) and np.all(np.isfinite(action))
    env.close()


def test_training_env_is_seeded():
    def run(seed):
        env = make_training_env(seed=seed)
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for _ in range(20):
            obs, *_ = env.step(np.full(6, 0.1, dtype=np.float32))
            out.append(obs)
        env.close()
        return np.array(out)

    np.testing.assert_array_equal(run(3), run(3))
    assert not np.array_equal(run(3), run(4))


def test_shipped_checkpoint_loads_and_predicts_deterministically():
    if not SHIPPED_CHECKPOINT.is_file():
        pytest.fail(f"the shipped checkpoint is missing: {SHIPPED_CHECKPOINT}")
    meta = json.loads(SHIPPED_CHECKPOINT.with_suffix(".json").read_text())
    assert {"command", "seed", "versions", "evaluation"} <= set(meta)
    env = TiltedHexarotorEnv(task=Hover((0.3, -0.2, 1.2)), initial_state={"position": [0, 0, 1]})
    actions = []
    for _ in range(2):
        policy = ResidualPolicy.load()
        obs, _ = env.reset(seed=0)
        run = []
        for _ in range(50):
            a, _ = policy.predict(obs, deterministic=True)
            assert env.action_space.contains(a.astype(np.float32)) and np.all(np.isfinite(a))
            run.append(a)
            obs, *_ = env.step(a)
        actions.append(np.array(run))
    np.testing.assert_array_equal(actions[0], actions[1])
    env.close()


def test_missing_checkpoint_names_the_path(tmp_path):
    missing = tmp_path / "nope.zip"
    with pytest.raises(FileNotFoundError, match="nope.zip"):
        ResidualPolicy.load(missing)


def test_corrupt_checkpoint_names_the_path(tmp_path):
    bad = tmp_path / "bad.zip"
    bad.write_bytes(b"not a zip file")
    bad.with_suffix(".json").write_text(json.dumps({"config": {}, "base": "pd"}))
    with pytest.raises(ValueError, match="bad.zip"):
        ResidualPolicy.load(bad)
    bad.with_suffix(".json").write_text("{broken")
    with pytest.raises(ValueError, match="bad.json"):
        ResidualPolicy.load(bad)


def test_checkpoint_with_a_mismatched_observation_space_is_rejected_at_load(tmp_path):
    from stable_baselines3 import PPO

    from hexa_gym.rl.features import N_FEATURES

    class WrongObs(gym.Env):
        observation_space = gym.spaces.Box(-1.0, 1.0, (N_FEATURES + 3,), np.float32)
        action_space = gym.spaces.Box(-1.0, 1.0, (6,), np.float32)

    path = tmp_path / "wrong_obs.zip"
    PPO("MlpPolicy", WrongObs(), n_steps=8, batch_size=8, device="cpu").save(path)
    path.with_suffix(".json").write_text(json.dumps({"config": {}, "base": "pd"}))
    with pytest.raises(
        ValueError, match=rf"wrong_obs.zip has observation shape \({N_FEATURES + 3},\), expected \({N_FEATURES},\)"
    ):
        ResidualPolicy.load(path)


@pytest.mark.parametrize(
    ("path", "error", "match"),
    [(42, TypeError, "path must be a str or os.PathLike"), ("", ValueError, "not a checkpoint file name")],
    ids=["int", "empty"],
)
def test_load_rejects_paths_that_are_not_file_names(path, error, match):
    with pytest.raises(error, match=match):
        ResidualPolicy.load(path)


def test_metadata_that_is_not_an_object_names_the_file(tmp_path):
    bad = tmp_path / "list.zip"
    bad.write_bytes(b"")
    bad.with_suffix(".json").write_text("[1, 2]")
    with pytest.raises(ValueError, match="list.json"):
        ResidualPolicy.load(bad)


def test_residual_predict_names_a_huge_finite_observation():
    """A sum of two 1e308 entries overflows; the check must still call them finite but too large."""
    policy = ResidualPolicy.load()
    obs = np.zeros(30)
    obs[2] = obs[14] = 1.0
    obs[6] = obs[7] = 1e308
    with pytest.raises(ValueError, match="exceed") as err:
        policy.predict(obs)
    assert "non-finite" not in str(err.value)
    with pytest.raises(ValueError, match="episode_start"):
        policy.predict(np.zeros(30), episode_start=[True, False, True])


def test_rl_evaluation_scores_the_true_state_not_the_noisy_observation():
    """An open-loop policy flies the same with and without sensor noise, so a score of the truth is equal."""
    from hexa_gym.evaluation import Scenario
    from hexa_gym.evaluation.scenarios import WrapperSpec
    from hexa_gym.model.params import HexarotorParams
    from hexa_gym.rl.evaluate import rollout
    from hexa_gym.wrappers import SensorNoise

    class Hovering:  # hover speed on every rotor, whatever it sees
        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            return np.full(6, HexarotorParams().hover_speed), state

    clean = Scenario("clean", "", Hover((0.2, 0.0, 1.0)), 1.0, initial_state="air")
    noisy = Scenario(
        "noisy", "", clean.task, 1.0, initial_state="air", wrappers=(WrapperSpec(SensorNoise, {"bias_x1": [0.3] * 6}),)
    )
    a, b = rollout(clean, Hovering()), rollout(noisy, Hovering())
    assert a == b
    assert a["max_position_error_m"] < 0.1  # the 0.3 m bias is not in it


def test_rl_heldout_scenario_is_the_training_distribution():
    from hexa_gym.rl.evaluate import randomized_scenario
    from hexa_gym.rl.training import make_randomized_env

    env, chain = make_randomized_env(), []
    while isinstance(env, gym.Wrapper):
        chain.append(type(env))
        env = env.env
    assert chain[::-1] == [spec.factory for spec in randomized_scenario().wrappers]
