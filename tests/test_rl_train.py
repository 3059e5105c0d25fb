"""Training at the engine's speed: the command line's bad input, the timing record, the validation curve, the
end-to-end policy's action zero and the checkpoint interface checks at load."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
from numpy.testing import assert_allclose

pytest.importorskip("stable_baselines3")

from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv  # noqa: E402
from hexa_gym.model.allocation import Allocator  # noqa: E402
from hexa_gym.model.params import HexarotorParams  # noqa: E402
from hexa_gym.rl import (  # noqa: E402
    EndToEndPolicy,
    GravityFeedforward,
    ResidualPolicy,
    training,  # noqa: E402
)
from hexa_gym.rl.policy import SHIPPED_CHECKPOINT  # noqa: E402
from hexa_gym.rl.train import main  # noqa: E402
from hexa_gym.rl.vector_residual import UnitActions  # noqa: E402
from hexa_gym.task.observation import OBS_SIZE, POSITION, REF_POSE  # noqa: E402


@pytest.mark.parametrize(
    "argv, flag",
    [
        (["--timesteps", "100"], "--timesteps"),  # below one rollout (16 x 512)
        (["--timesteps", "200", "--n-envs", "16"], "--timesteps"),  # below 16 x 16 = 256
        (["--n-envs", "0"], "--n-envs"),
        (["--policy", "end_to_end", "--engine", "pybullet"], "--policy"),
        (["--batch-size", "0"], "--batch-size"),
        (["--n-epochs", "0"], "--n-epochs"),
        (["--n-steps", "0"], "--n-steps"),
        (["--timesteps", "1000", "--n-envs", "16", "--n-steps", "64"], "--timesteps"),  # below 64 x 16 = 1024
    ],
    ids=[
        "timesteps-below-rollout",
        "timesteps-below-rollout-of-16-envs",
        "n-envs-zero",
        "end-to-end-on-pybullet",
        "batch-size-zero",
        "epochs-zero",
        "n-steps-zero",
        "timesteps-below-rollout-of-64-steps",
    ],
)
def test_bad_flags_exit_2_naming_the_flag(argv, flag, capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--out", str(tmp_path)])
    assert exc.value.code == 2
    assert flag in capsys.readouterr().err


def test_train_rejects_timesteps_below_one_rollout(tmp_path):
    with pytest.raises(ValueError, match=r"timesteps must be at least one rollout \(16 steps x 4 envs = 64\)"):
        training.train(timesteps=63, n_envs=4, out=tmp_path, progress_bar=False)


def test_train_rollout_length_sets_the_rollout(tmp_path):
    with pytest.raises(ValueError, match=r"timesteps must be at least one rollout \(8 steps x 4 envs = 32\)"):
        training.train(timesteps=31, n_envs=4, n_steps=8, out=tmp_path, progress_bar=False)
    with pytest.raises(ValueError, match="n_steps must be an integer >= 1"):
        training.train(timesteps=1000, n_envs=4, n_steps=0, out=tmp_path, progress_bar=False)
    assert training.rollout_size("vector", 4, n_steps=8) == 32


def test_unit_actions_map_the_box_in_array_form():
    from hexa_gym.rl.training import make_vector_training_env

    venv = make_vector_training_env(3, seed=0)
    inner = venv.env  # UnitActions
    assert isinstance(inner, UnitActions)
    low, high = inner.env.single_action_space.low, inner.env.single_action_space.high
    a = np.array([[-1.0] * 6, [1.0] * 6, [0.5] * 6])
    assert_allclose(inner.actions(a), [low, high, low + 0.75 * (high - low)], rtol=1e-6)
    assert_allclose(inner.actions(np.full((3, 6), 7.0)), np.tile(high, (3, 1)), rtol=1e-6)  # clipped to the box
    venv.close()


def test_gravity_feedforward_is_the_hover_wrench_at_any_attitude():
    params = HexarotorParams()
    ff = GravityFeedforward(params)
    obs = np.zeros((2, OBS_SIZE))
    obs[1, 3:6] = (0.05, -0.02, 1.0)  # rolled, pitched and yawed: the force stays m g up in the world
    speeds, _ = ff.predict(obs)
    wrench = Allocator(params).speeds_to_wrench(speeds)
    assert_allclose(wrench[0], [0, 0, params.mass * params.g, 0, 0, 0], atol=1e-9)
    from hexa_gym.model.kinematics import matrix_from_euler

    r = np.array(matrix_from_euler(0.05, -0.02, 1.0)).reshape(3, 3)  # (within the rotors' lateral authority)
    assert_allclose(r @ wrench[1, :3], [0, 0, params.mass * params.g], atol=1e-9)
    assert_allclose(wrench[1, 3:], 0.0, atol=1e-9)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """An end-to-end training of 2 rollouts of 4 vehicles with 1 s episodes, validated after each rollout."""
    out = tmp_path_factory.mktemp("e2e")
    mp = pytest.MonkeyPatch()
    mp.setattr(training, "EPISODE_S", 1.0)  # 50 RL steps per episode: the validation flies whole episodes
    try:
        _, record = training.train(
            timesteps=256, n_envs=4, out=out, progress_bar=False, kind="end_to_end", eval_episodes=2, eval_every=128
        )
    finally:
        mp.undo()
    return out, record


@pytest.mark.slow  # one tiny training shared by the module: ~6 s quiet, 35 s at load 13
def test_training_record_has_the_timings_and_the_validation_curve(tiny_run):
    out, record = tiny_run
    assert record["kind"] == "end_to_end" and record["action"] == "wrench" and record["base"] == "feedforward"
    assert record["timesteps"] == 256 and record["ppo"]["rollout"] == 128
    assert record["rollout_s"] > 0 and record["learner_s"] > 0 and record["eval_s"] > 0
    # the parts add up to the wall time (less PPO's set-up and the callbacks' own few ms)
    parts = record["rollout_s"] + record["learner_s"] + record["eval_s"]
    assert parts <= record["train_wall_s"] + 0.3 and parts >= 0.5 * record["train_wall_s"]
    assert_allclose(record["rl_steps_per_s"], 256 / record["train_wall_s"], rtol=0.02)
    val = record["validation"]
    assert [v["timesteps"] for v in val] == [128, 256]
    for v in val:
        assert v["wall_s"] > 0 and v["rms_position_error_m"] >= 0 and 0 <= v["crashed_episodes"] <= 2
        assert v["score_m"] >= v["rms_position_error_m"]
    assert record["selected_step"] == min(val, key=lambda v: v["score_m"])["timesteps"]
    assert (out / "policy_ppo.zip").is_file() and json.loads((out / "policy_ppo.json").read_text())["kind"]


@pytest.mark.slow  # one tiny training shared by the module: ~6 s quiet, 35 s at load 13
def test_end_to_end_policy_holds_hover_at_zero_error(tiny_run):
    out, _ = tiny_run
    policy = EndToEndPolicy.load(out / "policy_ppo.zip")
    obs = np.zeros(OBS_SIZE)
    obs[POSITION] = obs[REF_POSE][:3] = 0.0
    obs[2] = obs[REF_POSE.start + 2] = 1.5  # on the reference, level, at rest
    speeds, _ = policy.predict(obs, deterministic=True)
    wrench = Allocator(policy.base.params).speeds_to_wrench(speeds)
    p = policy.base.params
    assert_allclose(wrench, [0, 0, p.mass * p.g, 0, 0, 0], atol=1e-6)  # the zero-error actor's mean is the hover


@pytest.mark.slow  # one tiny training shared by the module: ~6 s quiet, 35 s at load 13
def test_checkpoint_of_the_other_kind_or_layout_is_refused_at_load(tiny_run, tmp_path):
    out, _ = tiny_run
    with pytest.raises(
        ValueError, match=r"action 'wrench' \(end_to_end policy\).*ResidualPolicy applies 'residual_wrench'"
    ):
        ResidualPolicy.load(out / "policy_ppo.zip")
    with pytest.raises(ValueError, match=r"action 'residual_wrench' \(residual policy\).*applies 'wrench'"):
        EndToEndPolicy.load(SHIPPED_CHECKPOINT)
    shutil.copy(out / "policy_ppo.zip", tmp_path / "p.zip")
    meta = json.loads((out / "policy_ppo.json").read_text())
    meta["observation_layout"] = meta["observation_layout"][:-3]  # an older feature set without the integral
    (tmp_path / "p.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=r"observation layout \[.*'sin_e_psi'.*\], but EndToEndPolicy feeds .*int_e_z"):
        EndToEndPolicy.load(tmp_path / "p.zip")
    env = TiltedHexarotorEnv(action_mode="wrench")
    with pytest.raises(ValueError, match=r"action_mode='speeds', but the env's action mode is 'wrench'"):
        EndToEndPolicy.load(out / "policy_ppo.zip", env=env)
    env.close()
