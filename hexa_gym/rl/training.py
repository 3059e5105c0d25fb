"""Training of the residual with stable-baselines3 PPO.

Why PPO: the residual sits on a base controller that already flies, so the learning problem is a
small, well-shaped correction; PPO is stable on it with default hyper-parameters, and its on-policy
batches are collected by vectorised envs in parallel processes (one per core), whereas SAC does one
gradient step per environment step on one core. Deterministic ``predict`` uses the Gaussian's mean.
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

from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv
from hexa_gym.rl.domain import RandomHoverTask, RandomWindAndPayload
from hexa_gym.rl.residual import ResidualActionWrapper, ResidualConfig

EPISODE_S = 8.0
"""Length of a training episode in s."""


def make_randomized_env(randomize: bool = True) -> gym.Env:
    """The domain-randomized hover env (raw observation, rotor-speed actions), outermost first::

        SensorNoise(RandomWindAndPayload(DrydenWind(ParameterRandomization(RandomHoverTask(TiltedHexarotorEnv)))))

    Each episode draws a hover set point, the true params (mass +-15 %, inertia +-20 %, k_f +-5 %,
    sigma +-20 %, motor lags +-20 %), wind shear/blow with random amplitude (up to 1 N) and phase,
    a payload (up to 6 N) in a random window, and Dryden turbulence (W20 = 3 m/s) with sensor noise.
    With ``randomize=False`` only the random set point remains.
    """
    from hexa_gym.wrappers import DrydenWind, ParameterRandomization, SensorNoise

    env: gym.Env = RandomHoverTask(TiltedHexarotorEnv(duration=EPISODE_S))
    if randomize:
        env = ParameterRandomization(env, mass=0.15, inertia=0.2, k_f=0.05, sigma=0.2, motor_tau=0.2)
        env = DrydenWind(env, w20=3.0)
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


def env_factory(seed: int, config: ResidualConfig | None, base_name: str) -> Callable[[], gym.Env]:
    def _make() -> gym.Env:
        return make_training_env(seed, config, base_name)

    return _make


def train(
    timesteps: int = 300_000,
    seed: int = 0,
    n_envs: int = 2,
    out: str | Path = "runs/residual",
    base_name: str = "pd",
    config: ResidualConfig | None = None,
    progress_bar: bool = True,
    checkpoint_every: int = 50_000,
    vec: str = "subproc",
    eval_every: int = 50_000,
    eval_episodes: int = 10,
) -> tuple[Any, dict[str, Any]]:
    """Train a residual with PPO; write TensorBoard logs, checkpoints, the final model and curves.

    Every ``eval_every`` steps the policy is evaluated on ``eval_episodes`` validation episodes
    (seeds from 5000, distinct from training and from :mod:`hexa_gym.rl.evaluate`'s test seeds) and
    the best one by mean return is kept (SB3's ``EvalCallback``); the learning rate decays linearly
    to zero. Returns ``(model, record)``; the selected model is saved as
    ``out/residual_ppo_<base>.zip`` with its ``.json`` metadata beside it (loadable by
    :meth:`ResidualPolicy.load`); the last model is ``out/last_model.zip``.
    """
    import stable_baselines3
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback, EvalCallback
    from stable_baselines3.common.utils import LinearSchedule
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

    config = config or ResidualConfig()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)
    factories = [env_factory(seed + 1000 * i, config, base_name) for i in range(n_envs)]
    venv = SubprocVecEnv(factories) if (vec == "subproc" and n_envs > 1) else DummyVecEnv(factories)
    venv = VecMonitor(venv, filename=str(out / "monitor"))
    venv.seed(seed)
    steps_per_episode = int(round(EPISODE_S * 250 / config.repeat))
    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=1024,
        batch_size=256,
        n_epochs=10,
        gamma=0.99,
        gae_lambda=0.95,
        learning_rate=LinearSchedule(3e-4, 0.0, 1.0),  # linear decay to 0 over the run
        clip_range=0.2,
        ent_coef=0.0,
        policy_kwargs={"net_arch": [64, 64], "log_std_init": -1.0},
        tensorboard_log=str(out / "tb"),
        seed=seed,
        device="cpu",
        verbose=0,
    )
    eval_env = VecMonitor(DummyVecEnv([env_factory(5000, config, base_name)]))
    eval_env.seed(5000)
    evaluator = EvalCallback(
        eval_env,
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
        callback=CallbackList([checkpoints, evaluator]),
        progress_bar=progress_bar,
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
        "timesteps": int(timesteps),
        "seed": int(seed),
        "n_envs": int(n_envs),
        "episode_s": EPISODE_S,
        "rl_steps_per_episode": steps_per_episode,
        "train_wall_s": round(wall, 1),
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
        record["selected_step"] = int(timesteps)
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


def training_curve(monitor_csv: Path, window: int = 20) -> list[tuple[int, float]]:
    """(cumulative RL steps, moving-average episode return) pairs from an SB3 monitor file."""
    if not Path(monitor_csv).is_file():
        return []
    data = np.genfromtxt(monitor_csv, delimiter=",", skip_header=2, ndmin=2)
    if data.size == 0:
        return []
    returns, lengths = data[:, 0], data[:, 1]
    steps = np.cumsum(lengths)
    k = min(window, len(returns))
    smooth = np.convolve(returns, np.ones(k) / k, mode="valid")
    return [(int(s), float(r)) for s, r in zip(steps[k - 1 :], smooth)]


def plot_training_curve(
    monitor_csv: Path, png: Path, validation: list[dict[str, float]] | None = None, selected_step: int | None = None
) -> Path | None:
    """Save the moving-average training return (and the validation returns) against RL steps as a PNG."""
    curve = training_curve(monitor_csv)
    if not curve:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps, ret = zip(*curve)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(steps, ret, label="training episodes (moving average of 20)")
    if validation:
        vx = [v["timesteps"] for v in validation]
        vy = [v["mean_return"] for v in validation]
        ax.plot(vx, vy, "o-", ms=4, label="validation (10 held-out episodes)")
        if selected_step is not None and selected_step in vx:
            i = vx.index(selected_step)
            ax.plot([vx[i]], [vy[i]], "r*", ms=12, label="shipped (best validation)")
    ax.legend(fontsize=7, loc="lower right")
    ax.set_xlabel("RL steps (50 Hz decisions)")
    ax.set_ylabel("episode return")
    ax.set_title("Residual PPO on a PD base, domain-randomized hover")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    plt.close(fig)
    return png
