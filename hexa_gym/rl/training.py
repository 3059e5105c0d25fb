"""Training of the residual with stable-baselines3 PPO.

Why PPO: the residual sits on a base controller that already flies, so the learning problem is a
small, well-shaped correction; PPO is stable on it with default hyper-parameters, and its large on-policy
batches are what a batched engine delivers, whereas SAC does one gradient step per environment step.
Deterministic ``predict`` uses the Gaussian's mean.

Two engines (``train(engine=...)``):

- ``"vector"`` (default): :class:`~hexa_gym.vector.tasks.PerVehicleTaskVectorEnv`, N vehicles in arrays in this
  process, each with its own task (:func:`~hexa_gym.rl.domain.draw_training_task`: hover, take-off from the
  ground, lemniscate) and the batched domain randomization (:func:`make_vector_randomized_env`), under
  :class:`~hexa_gym.rl.vector_residual.VectorResidualWrapper`, seen by SB3 through
  :class:`~hexa_gym.rl.sb3_vec.SB3VecEnv`. Validation on the same vector engine (held-out seeds).
- ``"pybullet"``: the reference env (:func:`make_randomized_env`, hover set points only), one per process.
"""

from __future__ import annotations

import json
import math
import platform
import shutil
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import RecordEpisodeStatistics, RescaleAction
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv
from hexa_gym.rl.config import ResidualConfig
from hexa_gym.rl.curves import training_curve
from hexa_gym.rl.domain import RandomHoverTask, draw_training_task
from hexa_gym.rl.network import ZeroErrorPolicy
from hexa_gym.rl.residual import ResidualActionWrapper

EPISODE_S = 8.0
"""Length of a training episode in s."""

ENGINES = ("vector", "pybullet")

VALIDATION_SEED = 5000
"""First seed of the validation episodes (training uses 0-1999 and below 1000 * n_envs, the held-out test 10000+)."""

PARAMETER_RANGES = {"mass": 0.15, "inertia": 0.2, "k_f": 0.05, "sigma": 0.2, "motor_tau": 0.2}
"""Relative half-widths of the randomized true params (both engines)."""

DRYDEN_W20_MS = 3.0
"""Wind speed at 20 ft of the Dryden turbulence, m/s (both engines)."""


def make_randomized_env(randomize: bool = True) -> gym.Env:
    """The domain-randomized hover env (raw observation, rotor-speed actions), outermost first::

        SensorNoise(RandomWindAndPayload(DrydenWind(ParameterRandomization(RandomHoverTask(TiltedHexarotorEnv)))))

    Each episode draws a hover set point, the true params (mass +-15 %, inertia +-20 %, k_f +-5 %,
    sigma +-20 %, motor lags +-20 %), wind shear/blow with random amplitude (up to 1 N) and phase,
    a payload (up to 6 N) in a random window, and Dryden turbulence (W20 = 3 m/s) with sensor noise.
    With ``randomize=False`` only the random set point remains.
    """
    from hexa_gym.wrappers import DrydenWind, ParameterRandomization, RandomWindAndPayload, SensorNoise

    env: gym.Env = RandomHoverTask(TiltedHexarotorEnv(duration=EPISODE_S))
    if randomize:
        env = ParameterRandomization(env, **PARAMETER_RANGES)
        env = DrydenWind(env, w20=DRYDEN_W20_MS)
        env = RandomWindAndPayload(env, horizon_s=EPISODE_S)
        env = SensorNoise(env)
    return env


def make_training_env(
    seed: int = 0, config: ResidualConfig | None = None, base_name: str = "pd", randomize: bool = True
) -> gym.Env:
    """:func:`make_randomized_env` under the residual: ``RecordEpisodeStatistics(RescaleAction(
    ResidualActionWrapper(...), -1, 1))``, so the agent's action is in [-1, 1]^6 and its
    observation is the 21 normalised residual features."""
    from hexa_gym.rl.policy import make_base

    env = make_randomized_env(randomize)
    base = make_base(base_name, env)
    env = ResidualActionWrapper(env, base=base, config=config)
    env = RescaleAction(env, -1.0, 1.0)
    env = RecordEpisodeStatistics(env)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    return env


def make_vector_randomized_env(num_envs: int, randomize: bool = True) -> Any:
    """The batched twin of :func:`make_randomized_env` (raw observations, rotor-speed actions), outermost first::

        VectorSensorNoise(VectorRandomWindAndPayload(VectorDrydenWind(VectorParameterRandomization(
            PerVehicleTaskVectorEnv(draw_training_task)))))

    with the same ranges; each vehicle also draws its own task (hover, take-off or lemniscate).
    """
    from hexa_gym.vector.tasks import PerVehicleTaskVectorEnv
    from hexa_gym.wrappers.vector import (
        VectorDrydenWind,
        VectorParameterRandomization,
        VectorRandomWindAndPayload,
        VectorSensorNoise,
    )

    env: Any = PerVehicleTaskVectorEnv(num_envs, draw_training_task, duration=EPISODE_S)
    if randomize:
        env = VectorParameterRandomization(env, **PARAMETER_RANGES)
        env = VectorDrydenWind(env, w20=DRYDEN_W20_MS)
        env = VectorRandomWindAndPayload(env, horizon_s=EPISODE_S)
        env = VectorSensorNoise(env)
    return env


def make_vector_training_env(
    num_envs: int, seed: int = 0, config: ResidualConfig | None = None, base_name: str = "pd", randomize: bool = True
) -> Any:
    """:func:`make_vector_randomized_env` under the batched residual, as an SB3 ``VecEnv``:
    ``SB3VecEnv(RescaleAction(VectorResidualWrapper(...), -1, 1))``; the next ``reset`` uses seeds
    ``seed + i``."""
    from gymnasium.wrappers.vector import RescaleAction as VectorRescaleAction

    from hexa_gym.rl.policy import make_base
    from hexa_gym.rl.sb3_vec import SB3VecEnv
    from hexa_gym.rl.vector_residual import VectorResidualWrapper

    env = make_vector_randomized_env(num_envs, randomize)
    env = VectorResidualWrapper(env, base=make_base(base_name, env), config=config)
    venv = SB3VecEnv(VectorRescaleAction(env, -1.0, 1.0))
    venv.seed(seed)
    return venv


def env_factory(seed: int, config: ResidualConfig | None, base_name: str) -> Callable[[], gym.Env]:
    def _make() -> gym.Env:
        return make_training_env(seed, config, base_name)

    return _make


PPO_SETTINGS: dict[str, dict[str, Any]] = {
    "vector": {"n_steps": 64, "batch_size": 512, "n_epochs": 10},
    "pybullet": {"n_steps": 1024, "batch_size": 256, "n_epochs": 10},
}
"""Rollout length per env, minibatch and epochs per engine (the vector engine runs hundreds of envs at once)."""

DEFAULT_N_ENVS = {"vector": 256, "pybullet": 2}

TRAINING_CONFIG = ResidualConfig()
"""The residual trained by default: no dead band. The previous checkpoint needed one (5 % of the scale) to hide the
bias of a plain MLP actor in undisturbed flight; with the zero-error actor (:data:`ACTORS`) there is no bias to
hide, and a dead band only stops the residual from correcting the mm-level errors of the clean cases (400k-step
comparison: with a 2 % or 5 % dead band the residual never acted in ``paper_tracking`` and
``paper_smc_comparison`` and tied PD to the 0.1 mm; without one it beat PD in both)."""

ACTORS: dict[str, Any] = {"zero_error": ZeroErrorPolicy, "mlp": "MlpPolicy"}
"""The PPO actor-critic by name: ``"zero_error"`` (default, :class:`~hexa_gym.rl.network.ZeroErrorPolicy`: the mean
residual is zero when the tracking errors and their integral are) or ``"mlp"`` (SB3's ``MlpPolicy``)."""

LOG_STD_INIT = -1.5
"""Initial log standard deviation of PPO's Gaussian, in units of the scale (about 0.22 of it)."""


class TqdmProgress(BaseCallback):  # type: ignore[misc]
    """A tqdm bar over the RL steps (SB3's own ``progress_bar=True`` needs ``rich``, which hexa_gym does not
    depend on; tqdm it does)."""

    def __init__(self, total: int) -> None:
        super().__init__()
        self.total = int(total)
        self._bar: Any = None

    def _on_training_start(self) -> None:
        from tqdm.auto import tqdm

        self._bar = tqdm(total=self.total, unit="step", desc="PPO", smoothing=0.1)

    def _on_step(self) -> bool:
        self._bar.update(self.training_env.num_envs)
        return True

    def _on_training_end(self) -> None:
        self._bar.close()


class _SeededEvalCallback(EvalCallback):  # type: ignore[misc]
    """SB3's ``EvalCallback`` on the same validation episodes every time: the eval env is re-seeded before
    each evaluation (SB3 seeds only the first reset)."""

    def __init__(self, *args: Any, validation_seed: int, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.validation_seed = validation_seed

    def _on_step(self) -> bool:
        if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
            self.eval_env.seed(self.validation_seed)
        return super()._on_step()


def train(
    timesteps: int = 300_000,
    seed: int = 0,
    n_envs: int | None = None,
    out: str | Path = "runs/residual",
    base_name: str = "pd",
    config: ResidualConfig | None = None,
    progress_bar: bool = True,
    checkpoint_every: int = 250_000,
    vec: str = "subproc",
    eval_every: int = 250_000,
    eval_episodes: int | None = None,
    engine: str = "vector",
    actor: str = "zero_error",
) -> tuple[Any, dict[str, Any]]:
    """Train a residual with PPO; write TensorBoard logs, checkpoints, the final model and curves.

    ``engine``: ``"vector"`` (default: ``n_envs`` vehicles, default 256, in this process) or ``"pybullet"``
    (``n_envs`` processes, default 2, ``vec="subproc"``). Every ``eval_every`` steps the policy is evaluated on
    ``eval_episodes`` validation episodes of the same engine (seeds from :data:`VALIDATION_SEED`, the same
    episodes every time; default 64 on the vector engine, 10 on PyBullet) and the best one by mean return is
    kept (SB3's ``EvalCallback``); the learning rate decays linearly to zero. Returns ``(model, record)``; the
    selected model is saved as ``out/residual_ppo_<base>.zip`` with its ``.json`` metadata beside it (loadable
    by :meth:`ResidualPolicy.load`); the last model is ``out/last_model.zip``.
    """
    import stable_baselines3
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.utils import LinearSchedule
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor, VecNormalize

    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if actor not in ACTORS:
        raise ValueError(f"actor must be one of {', '.join(ACTORS)}, got {actor!r}")
    n_envs = DEFAULT_N_ENVS[engine] if n_envs is None else n_envs
    if not (isinstance(n_envs, int) and n_envs >= 1):
        raise ValueError(f"n_envs must be an integer >= 1, got {n_envs!r}")
    eval_episodes = (64 if engine == "vector" else 10) if eval_episodes is None else eval_episodes
    config = config or TRAINING_CONFIG
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)
    if engine == "vector":
        venv = make_vector_training_env(n_envs, seed, config, base_name)
        eval_env = VecMonitor(make_vector_training_env(eval_episodes, VALIDATION_SEED, config, base_name))
    else:
        factories = [env_factory(seed + 1000 * i, config, base_name) for i in range(n_envs)]
        venv = SubprocVecEnv(factories) if (vec == "subproc" and n_envs > 1) else DummyVecEnv(factories)
        venv.seed(seed)
        eval_env = VecMonitor(DummyVecEnv([env_factory(VALIDATION_SEED, config, base_name)]))
    # the returns are large and nearly constant (the alive bonus: about 460 per state at gamma 0.99) next to what
    # the residual changes; scaling the rewards by the running return's spread lets the critic fit them in
    # far fewer updates (SB3's VecNormalize, rewards only: the policy's observation stays as it is)
    venv = VecNormalize(VecMonitor(venv, filename=str(out / "monitor")), norm_obs=False, norm_reward=True, gamma=0.99)
    eval_env = VecNormalize(eval_env, norm_obs=False, norm_reward=False, training=False)
    steps_per_episode = int(round(EPISODE_S * 250 / config.repeat))
    ppo = PPO_SETTINGS[engine]
    model = PPO(
        ACTORS[actor],
        venv,
        n_steps=ppo["n_steps"],
        batch_size=min(ppo["batch_size"], ppo["n_steps"] * n_envs),
        n_epochs=ppo["n_epochs"],
        gamma=0.99,
        gae_lambda=0.95,
        learning_rate=LinearSchedule(3e-4, 0.0, 1.0),  # linear decay to 0 over the run
        clip_range=0.2,
        ent_coef=0.0,
        policy_kwargs={"net_arch": [64, 64], "log_std_init": LOG_STD_INIT},
        tensorboard_log=str(out / "tb"),
        seed=seed,
        device="cpu",
        verbose=0,
    )
    evaluator = _SeededEvalCallback(
        eval_env,
        validation_seed=VALIDATION_SEED,
        n_eval_episodes=eval_episodes,
        eval_freq=max(eval_every // n_envs, 1),
        best_model_save_path=str(out / "best"),
        log_path=str(out / "eval"),
        deterministic=True,
        verbose=0,
    )
    checkpoints = CheckpointCallback(
        max(checkpoint_every // n_envs, 1), str(out / "checkpoints"), name_prefix="residual"
    )
    t0 = time.perf_counter()
    model.learn(
        total_timesteps=timesteps,
        callback=CallbackList([checkpoints, evaluator, *([TqdmProgress(timesteps)] if progress_bar else [])]),
        tb_log_name="ppo",
    )
    wall = time.perf_counter() - t0
    venv.close()
    eval_env.close()
    stem = out / f"residual_ppo_{base_name}"
    model.save(str(out / "last_model"))
    best = out / "best" / "best_model.zip"
    if best.is_file():
        shutil.copy(best, stem.with_suffix(".zip"))
    else:  # no evaluation happened (very short run): keep the last model
        model.save(str(stem))
    evaluations = _evaluations(out / "eval" / "evaluations.npz", steps_per_episode)
    record: dict[str, Any] = {
        "config": config.to_dict(),
        "base": base_name,
        "algorithm": "PPO",
        "actor": actor,
        "engine": engine,
        "timesteps": int(model.num_timesteps),
        "requested_timesteps": int(timesteps),
        "seed": int(seed),
        "n_envs": int(n_envs),
        "ppo": dict(ppo, log_std_init=LOG_STD_INIT),
        "episode_s": EPISODE_S,
        "rl_steps_per_episode": steps_per_episode,
        "validation_episodes": int(eval_episodes),
        "train_wall_s": round(wall, 1),
        "rl_steps_per_s": round(model.num_timesteps / wall, 1),
        "versions": {
            "stable_baselines3": stable_baselines3.__version__,
            "torch": torch.__version__,
            "gymnasium": gym.__version__,
            "numpy": np.__version__,
            "python": platform.python_version(),
        },
    }
    curve = training_curve(out / "monitor.monitor.csv")
    record["final_mean_episode_return"] = curve[-1][1] if curve else math.nan
    record["validation"] = evaluations
    if evaluations:
        best_i = int(np.argmax([e["mean_return"] for e in evaluations]))
        record["selected_step"] = evaluations[best_i]["timesteps"]
    else:
        record["selected_step"] = int(model.num_timesteps)
    stem.with_suffix(".json").write_text(json.dumps(record, indent=2))
    return model, record


def _evaluations(npz: Path, full_length: int) -> list[dict[str, float]]:
    """The EvalCallback's validation results: steps, mean return, episodes that ended early."""
    if not Path(npz).is_file():
        return []
    data = np.load(npz)
    out = []
    for t, r, lengths in zip(data["timesteps"], data["results"], data["ep_lengths"]):
        out.append(
            {
                "timesteps": int(t),
                "mean_return": float(np.mean(r)),
                "crashed_episodes": int(np.sum(np.asarray(lengths) < full_length)),
            }
        )
    return out
