"""A Ray Tune search over the residual's learning rate, size and action penalty, with ASHA early stopping.

Each trial trains a PPO residual (the hyper-parameters of :func:`hexa_gym.rl.training.train`, one
env, one CPU) in ``iterations`` rounds of ``steps_per_iteration`` steps. After each round it flies
the residual on ``val_episodes`` validation episodes of the training distribution (seeds from 5000,
as the training's own validation) and reports

    ``val_score_m`` = mean RMS position error (m) + ``CRASH_PENALTY_M`` per crashed episode

with a checkpoint that :meth:`ResidualPolicy.load` reads. The score is the env's tracking error, not
the RL return, because the return includes the action penalty that the search varies. ASHA stops the
worse half of the trials at each rung (``reduction_factor=2``), from the first round on.

From the command line: ``python experiments/train_residual.py --tune`` (see :func:`tune_residual`).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from hexa_gym.rl.config import DEFAULT_RESIDUAL_SCALE, ResidualConfig

CRASH_PENALTY_M = 1.0
"""Added to the validation score (m) for each validation episode that crashed."""

VAL_SEED = 5000
"""First validation seed (training uses 0-1999, :mod:`hexa_gym.rl.evaluate` 10000 on)."""

METRIC = "val_score_m"


def search_space() -> dict[str, Any]:
    """Learning rate (log-uniform), residual size (x the default scale, per channel) and action penalty."""
    from ray import tune

    return {
        "learning_rate": tune.loguniform(1e-4, 1e-3),
        "residual_scale": tune.uniform(0.5, 1.5),
        "action_penalty": tune.uniform(0.0, 1.0),
    }


def residual_config(residual_scale: float, action_penalty: float) -> ResidualConfig:
    """The :class:`ResidualConfig` of one trial: the default scale times ``residual_scale``."""
    return ResidualConfig(
        scale=tuple(residual_scale * s for s in DEFAULT_RESIDUAL_SCALE), action_penalty=float(action_penalty)
    )


def validation_score(policy: Any, episodes: int, base_name: str) -> dict[str, float]:
    """Fly ``policy`` (a :class:`ResidualPolicy`) on ``episodes`` validation episodes; the trial's metrics."""
    from hexa_gym.rl.evaluate import randomized_scenario, rollout

    scenario = randomized_scenario()  # the training distribution, scored on the true state
    runs = [rollout(scenario, policy, seed=VAL_SEED + k) for k in range(episodes)]
    rms = float(np.mean([r["rms_position_error_m"] for r in runs]))
    crashed = int(sum(r["crashed"] for r in runs))
    return {METRIC: rms + CRASH_PENALTY_M * crashed, "val_rms_position_error_m": rms, "val_crashed": crashed}


def save_checkpoint(model: Any, config: ResidualConfig, base_name: str, folder: Path, record: dict[str, Any]) -> Path:
    """``folder/residual_ppo_<base>.zip`` and its ``.json`` (what :meth:`ResidualPolicy.load` reads)."""
    folder.mkdir(parents=True, exist_ok=True)
    stem = folder / f"residual_ppo_{base_name}"
    model.save(str(stem))
    meta = {"config": config.to_dict(), "base": base_name, "algorithm": "PPO", **record}
    stem.with_suffix(".json").write_text(json.dumps(meta, indent=2))
    return stem.with_suffix(".zip")


def trainable(cfg: dict[str, Any]) -> None:
    """One Tune trial (function API): train, validate and report a checkpoint after each round."""
    import tempfile

    import torch
    from ray import tune
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    from hexa_gym.rl.policy import ResidualPolicy, make_base
    from hexa_gym.rl.training import env_factory

    torch.set_num_threads(1)
    base_name, seed, steps = cfg["base"], int(cfg["seed"]), int(cfg["steps_per_iteration"])
    config = residual_config(cfg["residual_scale"], cfg["action_penalty"])
    venv = DummyVecEnv([env_factory(seed, config, base_name)])
    n_steps = min(1024, steps)
    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=n_steps,
        batch_size=min(256, n_steps),
        n_epochs=10,
        gamma=0.99,
        gae_lambda=0.95,
        learning_rate=float(cfg["learning_rate"]),
        clip_range=0.2,
        ent_coef=0.0,
        policy_kwargs={"net_arch": [64, 64], "log_std_init": -1.0},
        seed=seed,
        device="cpu",
        verbose=0,
    )
    base = make_base(base_name)
    for it in range(int(cfg["iterations"])):
        model.learn(total_timesteps=steps, reset_num_timesteps=False)
        metrics = validation_score(ResidualPolicy(model, base, config), int(cfg["val_episodes"]), base_name)
        metrics["timesteps"] = int(model.num_timesteps)
        with tempfile.TemporaryDirectory() as tmp:
            record = {"timesteps": int(model.num_timesteps), "seed": seed, "tune": {**metrics, "iteration": it + 1}}
            save_checkpoint(model, config, base_name, Path(tmp), record)
            tune.report(metrics, checkpoint=tune.Checkpoint.from_directory(tmp))
    venv.close()


def tune_residual(
    out: str | Path = "runs/tune",
    num_samples: int = 8,
    iterations: int = 4,
    steps_per_iteration: int = 25_000,
    val_episodes: int = 5,
    base_name: str = "pd",
    seed: int = 0,
    address: str | None = None,
    cpus: int = 2,
) -> tuple[Path, dict[str, Any]]:
    """Run the search; copy the best trial's best checkpoint to ``out/best/`` and return its zip and record.

    ``num_samples`` trials drawn from :func:`search_space` run at once on the local Ray (``cpus``
    CPUs) or on the cluster at ``address``; each trial's ``iterations`` rounds of
    ``steps_per_iteration`` PPO steps are cut short by ASHA. The record (``out/best/*.json``) holds
    the trial's hyper-parameters and its validation metrics. Checkpoints of every trial stay under
    ``out/residual_tune/``.
    """
    from ray import tune
    from ray.tune.schedulers import ASHAScheduler

    from hexa_gym.evaluation.ray_backend import ray_session

    for name, v in (("num_samples", num_samples), ("iterations", iterations), ("steps_per_iteration", steps_per_iteration),
                    ("val_episodes", val_episodes), ("cpus", cpus)):  # fmt: skip
        if not (isinstance(v, int) and v >= 1):
            raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
    out = Path(out).absolute()
    space = {
        **search_space(),
        "base": base_name,
        "seed": seed,
        "iterations": iterations,
        "steps_per_iteration": steps_per_iteration,
        "val_episodes": val_episodes,
    }
    scheduler = ASHAScheduler(max_t=iterations, grace_period=1, reduction_factor=2)
    with ray_session(address, cpus):
        tuner = tune.Tuner(
            tune.with_resources(trainable, {"cpu": 1}),
            param_space=space,
            tune_config=tune.TuneConfig(
                metric=METRIC, mode="min", scheduler=scheduler, num_samples=num_samples, search_alg=None
            ),
            run_config=tune.RunConfig(
                name="residual_tune", storage_path=str(out), verbose=1, checkpoint_config=tune.CheckpointConfig()
            ),
        )
        results = tuner.fit()
        best = results.get_best_result(metric=METRIC, mode="min", scope="all")
        checkpoint = best.get_best_checkpoint(metric=METRIC, mode="min")
        if checkpoint is None:
            raise RuntimeError(f"no trial reported a checkpoint (errors: {[str(e) for e in results.errors]})")
        dest = out / "best"
        shutil.rmtree(dest, ignore_errors=True)
        shutil.copytree(checkpoint.path, dest)
    zip_path = dest / f"residual_ppo_{base_name}.zip"
    record = json.loads(zip_path.with_suffix(".json").read_text())
    record["tune"] = {**record["tune"], **{k: best.config[k] for k in ("learning_rate", "residual_scale", "action_penalty")},
                      "trials": len(results), "trial_path": best.path}  # fmt: skip
    zip_path.with_suffix(".json").write_text(json.dumps(record, indent=2))
    return zip_path, record
