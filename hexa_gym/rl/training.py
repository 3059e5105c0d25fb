"""Training of the residual and of the end-to-end policy with stable-baselines3 PPO.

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

Two kinds (``train(kind=...)``): ``"residual"`` (a residual wrench on a base controller, PD by default) and
``"end_to_end"`` (:mod:`hexa_gym.rl.end_to_end`: the whole wrench about the hover wrench, no base controller).

The record beside a checkpoint carries the time spent collecting rollouts (``rollout_s``: the env and the policy's
forward passes), in PPO's updates (``learner_s``) and in validation (``eval_s``), and ``rl_steps_per_s`` over the
whole run, measured by :class:`TrainingClock`.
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
from hexa_gym.rl.callbacks import (
    VALIDATION_SEED,
    SeededEvalCallback,
    TqdmProgress,
    TrainingClock,
    VectorValidation,
)
from hexa_gym.rl.config import ResidualConfig
from hexa_gym.rl.curves import training_curve
from hexa_gym.rl.domain import RandomHoverTask, draw_training_task
from hexa_gym.rl.end_to_end import END_TO_END_CONFIG
from hexa_gym.rl.features import FEATURE_NAMES
from hexa_gym.rl.network import StructuredPolicy, StructuredZeroErrorPolicy, ZeroErrorPolicy
from hexa_gym.rl.policy import ACTIONS, ENV_ACTION_MODE
from hexa_gym.rl.residual import ResidualActionWrapper

EPISODE_S = 8.0
"""Length of a training episode in s."""

ENGINES = ("vector", "pybullet")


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
    ``SB3VecEnv(UnitActions(VectorResidualWrapper(...)))`` (actions in [-1, 1]^6); the next ``reset`` uses seeds
    ``seed + i``."""
    from hexa_gym.rl.policy import make_base
    from hexa_gym.rl.sb3_vec import SB3VecEnv
    from hexa_gym.rl.vector_residual import UnitActions, VectorResidualWrapper

    env = make_vector_randomized_env(num_envs, randomize)
    env = VectorResidualWrapper(env, base=make_base(base_name, env), config=config)
    venv = SB3VecEnv(UnitActions(env))
    venv.seed(seed)
    return venv


def env_factory(seed: int, config: ResidualConfig | None, base_name: str) -> Callable[[], gym.Env]:
    def _make() -> gym.Env:
        return make_training_env(seed, config, base_name)

    return _make


PPO_SETTINGS: dict[str, dict[str, Any]] = {
    "vector": {"n_steps": 16, "batch_size": 2048, "n_epochs": 3, "learning_rate": 1e-3},
    "pybullet": {"n_steps": 1024, "batch_size": 256, "n_epochs": 10, "learning_rate": 3e-4},
}
"""Rollout length per env, minibatch, epochs and initial learning rate (decaying linearly to 0) per engine.

The vector engine's are chosen by measurement (docs/rl.md, "Training at the engine's speed"): what sets the
residual's quality at 3M steps is the number of PPO iterations (rollouts), not the gradient steps, and what sets
its time is the number of array steps (fewer vehicles cost more per vehicle) and the epochs. So the residual trains
on 512 vehicles x 16 steps = 8192 samples per rollout (366 iterations in 3M), 4 minibatches of 2048, 3 epochs: 12
gradient steps per rollout."""

DEFAULT_N_ENVS = {"vector": 512, "pybullet": 2}

END_TO_END_PPO: dict[str, Any] = {
    "n_envs": 256, "n_steps": 32, "batch_size": 2048, "n_epochs": 5, "learning_rate": 1e-3, "log_std_init": -1.5,
}  # fmt: skip
"""The end-to-end policy's settings (vector engine): 256 vehicles x 32 steps = 8192 samples per rollout, 4 minibatches
of 2048, 5 epochs (20 gradient steps per rollout), an initial learning rate of 1e-3 decaying linearly to 0, and an
initial Gaussian of 0.22 of the scale. Chosen by 600k-step runs (docs/rl.md, "End-to-end policy")."""


KINDS = ("residual", "end_to_end")
"""What :func:`train` trains: a residual on a base controller, or the end-to-end policy (no base)."""

VALIDATION_EVERY = {"vector": 600_000, "pybullet": 250_000}
"""RL steps between validations, per engine (a vector validation flies ``eval_episodes`` full episodes)."""


TRAINING_CONFIG = ResidualConfig()
"""The residual trained by default: no dead band. The previous checkpoint needed one (5 % of the scale) to hide the
bias of a plain MLP actor in undisturbed flight; with the zero-error actor (:data:`ACTORS`) there is no bias to
hide, and a dead band only stops the residual from correcting the mm-level errors of the clean cases (400k-step
comparison: with a 2 % or 5 % dead band the residual never acted in ``paper_tracking`` and
``paper_smc_comparison`` and tied PD to the 0.1 mm; without one it beat PD in both)."""

ACTORS: dict[str, Any] = {
    "zero_error": ZeroErrorPolicy,
    "structured": StructuredPolicy,
    "structured_zero_error": StructuredZeroErrorPolicy,
    "mlp": "MlpPolicy",
}
"""The PPO actor-critic by name: ``"zero_error"`` (the residual's default, :class:`~hexa_gym.rl.network.ZeroErrorPolicy`:
the mean residual is zero when the tracking errors and their integral are), ``"structured"`` (the end-to-end
policy's default, :class:`~hexa_gym.rl.network.StructuredPolicy`: a linear map of the features plus the zero-error
MLP), ``"structured_zero_error"`` (:class:`~hexa_gym.rl.network.StructuredZeroErrorPolicy`: its linear part reads
the errors only, so it is zero at zero error) or ``"mlp"`` (SB3's ``MlpPolicy``)."""

LOG_STD_INIT = -1.5
"""Initial log standard deviation of PPO's Gaussian, in units of the scale (about 0.22 of it)."""


def ppo_settings(engine: str, kind: str = "residual") -> dict[str, Any]:
    """The PPO settings of a run: ``n_envs``, ``n_steps``, ``batch_size``, ``n_epochs``, ``learning_rate`` and
    ``log_std_init`` (:data:`PPO_SETTINGS`, :data:`DEFAULT_N_ENVS`, :data:`END_TO_END_PPO`)."""
    if kind == "end_to_end" and engine == "vector":
        return dict(END_TO_END_PPO)
    return dict(PPO_SETTINGS[engine], n_envs=DEFAULT_N_ENVS[engine], log_std_init=LOG_STD_INIT)


def rollout_size(engine: str, n_envs: int | None = None, kind: str = "residual", n_steps: int | None = None) -> int:
    """RL steps in one PPO rollout: ``n_steps`` (default that of :func:`ppo_settings`) times the number of envs."""
    ppo = ppo_settings(engine, kind)
    steps = ppo["n_steps"] if n_steps is None else n_steps
    return int(steps) * int(ppo["n_envs"] if n_envs is None else n_envs)


def default_base(kind: str) -> str:
    """The base of each kind: PD under the residual, the hover feed-forward (no controller) under the end-to-end
    policy."""
    return "feedforward" if kind == "end_to_end" else "pd"


def default_actor(kind: str) -> str:
    """The actor of each kind (:data:`ACTORS`): the zero-error MLP for the residual, the structured actor (linear
    plus zero-error MLP) for the end-to-end policy."""
    return "structured" if kind == "end_to_end" else "zero_error"


def checkpoint_stem(kind: str, base_name: str) -> str:
    """File stem of a trained model: ``residual_ppo_<base>`` or ``policy_ppo``."""
    return "policy_ppo" if kind == "end_to_end" else f"residual_ppo_{base_name}"


def train(
    timesteps: int = 300_000,
    seed: int = 0,
    n_envs: int | None = None,
    out: str | Path = "runs/residual",
    base_name: str | None = None,
    config: ResidualConfig | None = None,
    progress_bar: bool = True,
    checkpoint_every: int = 1_000_000,
    vec: str = "subproc",
    eval_every: int | None = None,
    eval_episodes: int | None = None,
    engine: str = "vector",
    actor: str | None = None,
    kind: str = "residual",
    learning_rate: float | None = None,
    ent_coef: float = 0.0,
    batch_size: int | None = None,
    n_epochs: int | None = None,
    n_steps: int | None = None,
    on_validation: Callable[[dict[str, float]], None] | None = None,
) -> tuple[Any, dict[str, Any]]:
    """Train a residual (``kind="residual"``) or the end-to-end policy (``"end_to_end"``) with PPO; write
    TensorBoard logs, checkpoints, the selected model and its record.

    ``engine``: ``"vector"`` (default: ``n_envs`` vehicles, default 512, 256 end-to-end, in this process) or ``"pybullet"``
    (``n_envs`` processes, default 2, ``vec="subproc"``). Every ``eval_every`` steps (:data:`VALIDATION_EVERY`) the
    policy is validated on ``eval_episodes`` episodes of the same engine (seeds from :data:`VALIDATION_SEED`, the
    same episodes every time; default 64 on the vector engine, 10 on PyBullet) and the best one is kept: on the
    vector engine by the validation score of :class:`VectorValidation` (RMS position error, crashes penalised),
    on PyBullet by mean return (SB3's ``EvalCallback``). The learning rate (default that of :func:`ppo_settings`)
    decays linearly to zero; ``batch_size``, ``n_epochs`` and ``n_steps`` (default those of :func:`ppo_settings`) set
    PPO's minibatch, epochs and rollout length per env. ``on_validation(result)`` is called after each vector-engine validation with its record (the Ray Tune
    search reports it). ``timesteps`` must hold at least one rollout (:func:`rollout_size`). Returns
    ``(model, record)``; the selected model is saved as ``out/<stem>.zip`` (:func:`checkpoint_stem`) with its
    ``.json`` record beside it (loadable by :meth:`ResidualPolicy.load` or :meth:`EndToEndPolicy.load`); the last
    model is ``out/last_model.zip``.
    """
    import stable_baselines3
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.utils import LinearSchedule
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor, VecNormalize

    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    actor = default_actor(kind) if actor is None else actor
    if actor not in ACTORS:
        raise ValueError(f"actor must be one of {', '.join(ACTORS)}, got {actor!r}")
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
    if kind == "end_to_end" and engine != "vector":
        raise ValueError("the end-to-end policy trains on the vector engine only (engine='vector')")
    ppo = ppo_settings(engine, kind)
    default_envs = ppo.pop("n_envs")
    n_envs = default_envs if n_envs is None else n_envs
    if not (isinstance(n_envs, int) and not isinstance(n_envs, bool) and n_envs >= 1):
        raise ValueError(f"n_envs must be an integer >= 1, got {n_envs!r}")
    for name, value in (("batch_size", batch_size), ("n_epochs", n_epochs), ("n_steps", n_steps)):
        if value is not None:
            if not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
            ppo[name] = value
    one_rollout = rollout_size(engine, n_envs, kind, ppo["n_steps"])
    if not (isinstance(timesteps, int) and timesteps >= one_rollout):
        raise ValueError(
            f"timesteps must be at least one rollout ({ppo['n_steps']} steps x {n_envs} envs = "
            f"{one_rollout}), got {timesteps!r}"
        )
    base_name = default_base(kind) if base_name is None else base_name
    eval_episodes = (64 if engine == "vector" else 10) if eval_episodes is None else eval_episodes
    eval_every = VALIDATION_EVERY[engine] if eval_every is None else eval_every
    config = config or (END_TO_END_CONFIG if kind == "end_to_end" else TRAINING_CONFIG)
    if learning_rate is not None:
        ppo["learning_rate"] = float(learning_rate)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)
    steps_per_episode = int(round(EPISODE_S * 250 / config.repeat))
    if not (isinstance(eval_episodes, int) and eval_episodes >= 0):
        raise ValueError(f"eval_episodes must be an integer >= 0 (0: no validation), got {eval_episodes!r}")
    validation: Any = None
    if engine == "vector":
        venv = make_vector_training_env(n_envs, seed, config, base_name)
    if engine == "vector" and eval_episodes:
        validation = VectorValidation(
            make_vector_training_env(eval_episodes, VALIDATION_SEED, config, base_name),
            eval_every,
            steps_per_episode,
            out / "best",
            on_result=on_validation,
        )
    if engine == "pybullet":
        factories = [env_factory(seed + 1000 * i, config, base_name) for i in range(n_envs)]
        venv = SubprocVecEnv(factories) if (vec == "subproc" and n_envs > 1) else DummyVecEnv(factories)
        venv.seed(seed)
    if engine == "pybullet" and eval_episodes:
        eval_env = VecNormalize(
            VecMonitor(DummyVecEnv([env_factory(VALIDATION_SEED, config, base_name)])),
            norm_obs=False,
            norm_reward=False,
            training=False,
        )
        validation = SeededEvalCallback(
            eval_env,
            validation_seed=VALIDATION_SEED,
            n_eval_episodes=eval_episodes,
            eval_freq=max(eval_every // n_envs, 1),
            best_model_save_path=str(out / "best"),
            log_path=str(out / "eval"),
            deterministic=True,
            verbose=0,
        )
    # the returns are large and nearly constant (the alive bonus: about 460 per state at gamma 0.99) next to what
    # the policy changes; scaling the rewards by the running return's spread lets the critic fit them in
    # far fewer updates (SB3's VecNormalize, rewards only: the policy's observation stays as it is)
    venv = VecNormalize(VecMonitor(venv, filename=str(out / "monitor")), norm_obs=False, norm_reward=True, gamma=0.99)
    model = PPO(
        ACTORS[actor],
        venv,
        n_steps=ppo["n_steps"],
        batch_size=min(ppo["batch_size"], one_rollout),
        n_epochs=ppo["n_epochs"],
        gamma=0.99,
        gae_lambda=0.95,
        learning_rate=LinearSchedule(ppo["learning_rate"], 0.0, 1.0),  # linear decay to 0 over the run
        clip_range=0.2,
        ent_coef=float(ent_coef),
        policy_kwargs={"net_arch": [64, 64], "log_std_init": ppo["log_std_init"]},
        tensorboard_log=str(out / "tb"),
        seed=seed,
        device="cpu",
        verbose=0,
    )
    prefix = "policy" if kind == "end_to_end" else "residual"
    checkpoints = CheckpointCallback(max(checkpoint_every // n_envs, 1), str(out / "checkpoints"), name_prefix=prefix)
    clock = TrainingClock(validation)
    callbacks = [
        clock,
        checkpoints,
        *([validation] if validation else []),
        *([TqdmProgress(timesteps)] if progress_bar else []),
    ]
    load_before = _load_average()
    t0 = time.perf_counter()
    model.learn(total_timesteps=timesteps, callback=CallbackList(callbacks), tb_log_name="ppo")
    wall = time.perf_counter() - t0
    venv.close()
    if validation is not None:
        validation.eval_env.close()
    stem = out / checkpoint_stem(kind, base_name)
    model.save(str(out / "last_model"))
    best = out / "best" / "best_model.zip"
    if best.is_file():
        shutil.copy(best, stem.with_suffix(".zip"))
    else:  # no evaluation happened (very short run): keep the last model
        model.save(str(stem))
    if validation is None:
        evaluations, best_i = [], -1
    elif engine == "vector":
        evaluations = validation.results
        best_i = int(np.argmin([e["score_m"] for e in evaluations]))
    else:
        evaluations = _evaluations(out / "eval" / "evaluations.npz", steps_per_episode)
        best_i = int(np.argmax([e["mean_return"] for e in evaluations])) if evaluations else -1
    record: dict[str, Any] = {
        "kind": kind,
        "action": ACTIONS[kind],
        "env_action_mode": ENV_ACTION_MODE,
        "observation_layout": list(FEATURE_NAMES),
        "config": config.to_dict(),
        "base": base_name,
        "algorithm": "PPO",
        "actor": actor,
        "engine": engine,
        "timesteps": int(model.num_timesteps),
        "requested_timesteps": int(timesteps),
        "seed": int(seed),
        "n_envs": int(n_envs),
        "ppo": dict(ppo, rollout=one_rollout, ent_coef=float(ent_coef)),
        "episode_s": EPISODE_S,
        "rl_steps_per_episode": steps_per_episode,
        "validation_episodes": int(eval_episodes),
        "train_wall_s": round(wall, 3),
        **clock.record(),
        "rl_steps_per_s": round(model.num_timesteps / wall, 1),
        "versions": {
            "stable_baselines3": stable_baselines3.__version__,
            "torch": torch.__version__,
            "gymnasium": gym.__version__,
            "numpy": np.__version__,
            "python": platform.python_version(),
        },
    }
    record["load_average"] = {"start": load_before, "end": _load_average()}  # 1, 5, 15 min
    curve = training_curve(out / "monitor.monitor.csv")
    record["final_mean_episode_return"] = curve[-1][1] if curve else math.nan
    record["validation"] = evaluations
    record["selected_step"] = evaluations[best_i]["timesteps"] if evaluations else int(model.num_timesteps)
    if validation is None:
        record["selection"] = "the last model (no validation)"
    elif engine == "vector":
        record["selection"] = "lowest validation score_m (mean RMS position error + 1 m per crashed episode)"
    else:
        record["selection"] = "highest validation mean return"
    stem.with_suffix(".json").write_text(json.dumps(record, indent=2))
    return model, record


def _load_average() -> list[float] | None:
    """The machine's 1, 5 and 15 min load averages (``os.getloadavg``), None where the system has none."""
    import os

    try:
        return [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        return None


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
