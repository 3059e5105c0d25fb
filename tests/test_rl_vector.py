"""The residual on the vector engine: one feature/action formula for one env and a batch, the SB3 adapter, and
a tiny training run through ``experiments/train_residual.py``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from gymnasium.vector import AutoresetMode  # noqa: E402

from hexa_gym.controllers import PDPolicy  # noqa: E402
from hexa_gym.disturbances.random_wind import WindPayloadEpisode, wind_payload_force  # noqa: E402
from hexa_gym.model.allocation import Allocator  # noqa: E402
from hexa_gym.model.kinematics import rotation_matrix  # noqa: E402
from hexa_gym.model.params import HexarotorParams  # noqa: E402
from hexa_gym.rl.config import ResidualConfig  # noqa: E402
from hexa_gym.rl.domain import draw_training_task  # noqa: E402
from hexa_gym.rl.features import N_FEATURES, residual_features, residual_speeds, world_to_body  # noqa: E402
from hexa_gym.rl.residual import ResidualFeatures  # noqa: E402
from hexa_gym.rl.sb3_vec import SB3VecEnv  # noqa: E402
from hexa_gym.rl.training import make_vector_training_env  # noqa: E402
from hexa_gym.rl.vector_residual import VectorResidualWrapper  # noqa: E402
from hexa_gym.task.observation import EULER  # noqa: E402
from hexa_gym.task.trajectories import Hover  # noqa: E402
from hexa_gym.vector import TiltedHexarotorVectorEnv  # noqa: E402
from hexa_gym.vector.tasks import PerVehicleTaskVectorEnv  # noqa: E402
from hexa_gym.wrappers.vector.random_wind import VectorRandomWindAndPayload  # noqa: E402


def _random_observations(rng: np.random.Generator, n: int) -> np.ndarray:
    obs = rng.normal(size=(n, 30))
    obs[:, 3:6] = rng.uniform(-3.0, 3.0, (n, 3))  # angles beyond +-pi: the yaw error must wrap
    obs[:, 12:15] = obs[:, 0:3] + rng.normal(scale=0.3, size=(n, 3))
    return obs


def test_features_and_action_identical_single_and_batch():
    rng = np.random.default_rng(3)
    config = ResidualConfig()
    obs = _random_observations(rng, 7)
    integral = rng.normal(scale=0.05, size=(7, 3))
    batch = residual_features(obs, integral, config)
    assert batch.shape == (7, N_FEATURES) and batch.dtype == np.float32
    for i in range(7):
        single = ResidualFeatures(config, integral=integral[i].copy())
        f = single.update(obs[i], 0.02)
        # the single wrapper advanced its integral: exp(-dt/tau) I + dt e_p, written out here
        expected_int = math.exp(-0.02 / config.integral_tau_s) * integral[i] + 0.02 * (obs[i, 12:15] - obs[i, 0:3])
        np.testing.assert_allclose(single.integral, expected_int, rtol=1e-12)
        np.testing.assert_array_equal(f, residual_features(obs[i], expected_int, config))
        np.testing.assert_array_equal(residual_features(obs[i], integral[i], config), batch[i])
        e_psi = (obs[i, 17] - obs[i, 5] + math.pi) % (2 * math.pi) - math.pi
        np.testing.assert_allclose(batch[i, 14], math.sin(e_psi), rtol=1e-6, atol=1e-7)
        np.testing.assert_allclose(batch[i, 5], np.clip(e_psi / config.attitude_scale_rad, -10, 10), rtol=1e-6)

    alloc = Allocator(HexarotorParams())
    base = rng.uniform(300.0, 500.0, (7, 6))
    residual = rng.uniform(-1.0, 1.0, (7, 6)) * np.array(config.scale)
    speeds, wrench = residual_speeds(alloc, base, residual, obs[:, 3:6])
    for i in range(7):
        s1, w1 = residual_speeds(alloc, base[i], residual[i], obs[i, EULER])
        # the box solve of a saturated row iterates to a tolerance: 1e-4 rad/s is a thrust change of ~1e-14 N
        np.testing.assert_allclose(speeds[i], s1, rtol=1e-9, atol=1e-4)
        np.testing.assert_allclose(w1, wrench[i], rtol=1e-12, atol=1e-12)
        # the world force in body axes is R_b(eta)^T f (eq. 16)
        body_force = rotation_matrix(obs[i, 3:6]).T @ residual[i, :3]
        np.testing.assert_allclose(world_to_body(residual[i, :3], obs[i, 3:6]), body_force, atol=1e-12)
        np.testing.assert_allclose(w1, alloc.speeds_to_wrench(base[i]) + [*body_force, *residual[i, 3:]], atol=1e-9)


def test_a_batchs_world_to_body_rotation_is_the_same_in_the_compiled_loop(monkeypatch):
    """Where numba is installed, world_to_body of a batch (N, 3) is one compiled loop over the same kernels: the
    numpy path's numbers to the bit (and R_b^T of eq. 16 as a matrix, to rounding)."""
    pytest.importorskip("numba")
    from hexa_gym.rl import features

    rng = np.random.default_rng(7)
    force = rng.normal(size=(40, 3))
    obs = rng.normal(size=(40, 30))  # the angles as a strided view of observation rows, as the policies pass them
    compiled = world_to_body(force, obs[:, EULER])
    monkeypatch.setattr(features, "_compiled", None)
    assert np.array_equal(compiled, world_to_body(force, obs[:, EULER]))
    for i in range(40):
        np.testing.assert_allclose(compiled[i], rotation_matrix(obs[i, EULER]).T @ force[i], rtol=1e-12, atol=1e-14)


def test_wind_payload_force_one_formula_single_and_batch():
    rng = np.random.default_rng(0)
    episodes = [WindPayloadEpisode.draw(rng, 1.0, 6.0, 1.0, 8.0) for _ in range(4)]
    batch = WindPayloadEpisode.stack(episodes)
    t = np.array([0.5, 2.0, 4.0, 7.5])
    forces = wind_payload_force(t, batch)
    for i, ep in enumerate(episodes):
        np.testing.assert_array_equal(forces[i], wind_payload_force(t[i], ep))
        # eq. 41 shape written out: amp * sign(cos, sin) of t/2 + phase inside its window, and the payload
        s = t[i] / 2 + float(ep.shear_phase)
        inside = ep.shear_start <= t[i] <= ep.shear_start + ep.shear_duration
        shear = ep.shear_amp * np.sign([math.cos(s), math.sin(s)]) * inside
        b = t[i] / 2 + float(ep.blow_phase)
        blow = (
            ep.blow_amp
            * np.array([math.cos(b), math.sin(b)])
            * (ep.blow_start <= t[i] <= ep.blow_start + ep.blow_duration)
        )
        payload = float(ep.payload_n) * (ep.payload_start <= t[i] <= ep.payload_start + ep.payload_duration)
        np.testing.assert_allclose(forces[i], [*(shear + blow), payload], atol=1e-12)
    env = TiltedHexarotorVectorEnv(2)
    with pytest.raises(ValueError, match="p must be"):
        VectorRandomWindAndPayload(env, p=1.5)
    with pytest.raises(ValueError, match="max_wind_n"):
        VectorRandomWindAndPayload(env, max_wind_n=-1.0)


def _hover_sampler(rng: np.random.Generator):
    z = float(rng.uniform(1.0, 2.0))
    return Hover((0.0, 0.0, z)), {"position": [0.0, 0.0, z + 0.05]}


def _residual_vec(n: int, duration: float, bounds=None, sampler=_hover_sampler) -> SB3VecEnv:
    from gymnasium.wrappers.vector import RescaleAction

    kwargs = {} if bounds is None else {"bounds": bounds}
    env = PerVehicleTaskVectorEnv(n, sampler, duration=duration, **kwargs)
    env = VectorResidualWrapper(env, base=PDPolicy.from_env(env))
    return SB3VecEnv(RescaleAction(env, -1.0, 1.0))


def test_sb3_adapter_shapes_and_terminal_observation():
    venv = _residual_vec(3, duration=0.1)  # 25 control steps: 5 RL steps of 5
    assert venv.num_envs == 3 and venv.observation_space.shape == (N_FEATURES,) and venv.action_space.shape == (6,)
    venv.seed(7)
    first = venv.reset()
    assert first.shape == (3, N_FEATURES) and first.dtype == np.float32
    venv.seed(7)
    np.testing.assert_array_equal(venv.reset(), first)  # the seed fixes the episode
    for k in range(5):
        obs, reward, dones, infos = venv.step(np.zeros((3, 6), np.float32))
        assert obs.shape == (3, N_FEATURES) and reward.shape == (3,) and reward.dtype == np.float32
        assert dones.shape == (3,) and dones.dtype == bool and len(infos) == 3
        if k < 4:
            assert not dones.any()
            last = obs
    assert dones.all()
    for i in range(3):
        term = infos[i]["terminal_observation"]
        assert term.shape == (N_FEATURES,) and infos[i]["TimeLimit.truncated"] is True
        assert np.all(np.abs(term - last[i]) < 1.0)  # continues the episode, not the new start
    # the new episode is returned at once (same step): its integral restarted from zero
    assert np.all(np.abs(obs[:, 18:]) < np.abs(np.stack([i["terminal_observation"] for i in infos])[:, 18:]) + 1e-6)
    assert venv.get_attr("num_envs") == [3, 3, 3]
    (result,) = venv.env_method("reset", seed=7, indices=[0])  # one batched env: one call, one result per index
    np.testing.assert_array_equal(result[0], first)
    assert venv.env_is_wrapped(VectorResidualWrapper) == [True] * 3
    venv.close()


def test_sb3_adapter_crash_is_terminal_not_truncated():
    def sampler(rng):
        return Hover((0.0, 0.0, 1.0)), {"position": [0.0, 0.0, 1.0]}

    venv = _residual_vec(2, duration=5.0, bounds=((-10, 10), (-10, 10), (-1.0, 0.99)), sampler=sampler)
    venv.reset()
    _, _, dones, infos = venv.step(np.zeros((2, 6), np.float32))  # starts above z_max: out of bounds at once
    assert dones.all() and all(i["TimeLimit.truncated"] is False for i in infos)
    assert all(i["terminal_observation"].shape == (N_FEATURES,) for i in infos)


def test_sb3_adapter_needs_same_step_autoreset():
    with pytest.raises(ValueError, match="same-step"):
        SB3VecEnv(TiltedHexarotorVectorEnv(2))
    env = VectorResidualWrapper(TiltedHexarotorVectorEnv(2))
    assert env.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    with pytest.raises(ValueError, match="actions must be"):
        env.reset(seed=0)
        env.step(np.full((2, 6), np.nan))


def test_per_vehicle_tasks_start_where_drawn():
    env = PerVehicleTaskVectorEnv(64, draw_training_task, duration=8.0)
    obs, _ = env.reset(seed=0)
    kinds = {type(t).__name__ for t in env.tasks}
    assert kinds == {"Hover", "SetPoint", "Lemniscate"}
    for i, task in enumerate(env.tasks):
        ref = task.sample(0.0)
        np.testing.assert_allclose(obs[i, 12:18], ref.pose, atol=1e-12)
        if type(task).__name__ == "SetPoint":  # take-off: on the ground below the set point
            np.testing.assert_allclose(obs[i, 2], 0.1, atol=1e-9)
    # same seed, same draws; one vehicle is seeded with seed + i
    env2 = PerVehicleTaskVectorEnv(64, draw_training_task, duration=8.0)
    np.testing.assert_array_equal(env2.reset(seed=0)[0], obs)
    for _ in range(3):
        obs, *_ = env.step(np.tile(env.unwrapped._hover_speed[:, None], (1, 6)))
    lem = [i for i, t in enumerate(env.tasks) if type(t).__name__ == "Lemniscate"][0]
    np.testing.assert_allclose(
        obs[lem, 12:30], np.concatenate(list(env.tasks[lem].sample(3 * 0.004).__dict__.values()))
    )


def test_vector_training_env_rewards_tracking():
    venv = make_vector_training_env(8, seed=0)
    venv.reset()
    rewards = [venv.step(np.zeros((8, 6), np.float32))[1] for _ in range(10)]
    # zero residual = the PD base: it flies, each RL step earns close to ``repeat`` (5) reward units
    assert np.all(np.asarray(rewards) > 3.0) and np.all(np.asarray(rewards) <= 5.0 + 1e-6)
    venv.close()


@pytest.mark.slow
def test_tiny_training_run_through_the_script(tmp_path):
    import importlib.util
    from pathlib import Path

    from hexa_gym.rl import ResidualPolicy

    path = Path(__file__).resolve().parents[1] / "experiments" / "train_residual.py"
    spec = importlib.util.spec_from_file_location("train_residual", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out = tmp_path / "run"
    module.main(
        [
            "--timesteps",
            "2048",
            "--n-envs",
            "16",
            "--out",
            str(out),
            "--no-eval",
            "--no-progress",
            "--eval-episodes",
            "0",
        ]
    )
    record = json.loads((out / "residual_ppo_pd.json").read_text())
    assert record["engine"] == "vector" and record["timesteps"] >= 2048 and record["train_wall_s"] > 0
    assert record["rollout_s"] > 0 and record["learner_s"] > 0 and record["rl_steps_per_s"] > 0
    assert record["command"].startswith("python experiments/train_residual.py --timesteps 2048")
    policy = ResidualPolicy.load(out / "residual_ppo_pd.zip")
    from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv

    env = TiltedHexarotorEnv()
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs)
    assert env.action_space.contains(action.astype(np.float32))
    env.close()
