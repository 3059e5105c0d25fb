"""A Ray Tune search over PPO's hyper-parameters on the vector engine, with ASHA early stopping.

Each trial is one :func:`hexa_gym.rl.training.train` run on the vector engine (one CPU), of either policy kind:

* ``"end_to_end"`` (``rl_policy``): the learning rate and the entropy coefficient;
* ``"residual"``: the learning rate, the residual's size and its action penalty.

The first trial flies the defaults (:func:`default_point`), so the search says how far its best trial is from them
at the same budget. Every ``eval_every`` RL steps the trial's validation (:class:`~hexa_gym.rl.callbacks.VectorValidation`:
the same ``val_episodes`` episodes each time) reports

    ``val_score_m`` = mean RMS position error (m) + :data:`~hexa_gym.rl.callbacks.CRASH_PENALTY_M` per crashed
    episode (the validation's own ``score_m``)

The score is the env's tracking error, not the RL return, because the return includes the action penalty that the
residual's search varies. ASHA stops the worse half of the trials at each rung (``reduction_factor=2``, rungs at
1, 2, 4, ... validations). A trial that runs to its end leaves its best model (``policy_ppo.zip`` or
``residual_ppo_<base>.zip`` with its record) in its own folder; the best of those is copied to ``out/best/``.

From the command line: ``python experiments/train_policy.py --tune 16`` or ``python experiments/train_residual.py
--tune`` (see :func:`tune_policy`).
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path
from typing import Any

from hexa_gym.rl.config import DEFAULT_RESIDUAL_SCALE, ResidualConfig

METRIC = "val_score_m"

DEFAULT_BUDGET: dict[str, dict[str, int]] = {
    "end_to_end": {"timesteps": 1_000_000, "eval_every": 250_000, "n_envs": 256, "val_episodes": 32},
    "residual": {"timesteps": 1_000_000, "eval_every": 250_000, "n_envs": 128, "val_episodes": 32},
}
"""RL steps per trial, steps between its validations, vehicles and validation episodes, per kind: a trial is half
the shipped end-to-end run (2M steps) and a third of the residual's (3M), with its learning rate decaying over the
trial's own steps."""


def search_space(kind: str) -> dict[str, Any]:
    """What a trial draws: the learning rate (log-uniform) and, end-to-end, the entropy coefficient (log-uniform);
    for the residual, its size (x the default scale, per channel) and action penalty."""
    from ray import tune

    if kind == "end_to_end":
        return {"learning_rate": tune.loguniform(2e-4, 3e-3), "ent_coef": tune.loguniform(1e-5, 1e-2)}
    return {
        "learning_rate": tune.loguniform(1e-4, 3e-3),
        "residual_scale": tune.uniform(0.5, 1.5),
        "action_penalty": tune.uniform(0.0, 1.0),
    }


def default_point(kind: str) -> dict[str, float]:
    """The shipped settings as a point of :func:`search_space` (the first trial of every search)."""
    from hexa_gym.rl.training import ppo_settings

    lr = float(ppo_settings("vector", kind)["learning_rate"])
    if kind == "end_to_end":
        return {"learning_rate": lr, "ent_coef": 0.0}
    return {"learning_rate": lr, "residual_scale": 1.0, "action_penalty": ResidualConfig().action_penalty}


def residual_config(residual_scale: float, action_penalty: float) -> ResidualConfig:
    """The :class:`ResidualConfig` of one residual trial: the default scale times ``residual_scale``."""
    return ResidualConfig(
        scale=tuple(residual_scale * s for s in DEFAULT_RESIDUAL_SCALE), action_penalty=float(action_penalty)
    )


def trainable(cfg: dict[str, Any]) -> None:
    """One Tune trial (function API): a vector-engine training run that reports each validation."""
    from ray import tune

    from hexa_gym.rl.training import train

    kind = cfg["kind"]
    config = residual_config(cfg["residual_scale"], cfg["action_penalty"]) if kind == "residual" else None

    def report(result: dict[str, float]) -> None:
        tune.report(
            {
                METRIC: result["score_m"],
                "val_rms_position_error_m": result["rms_position_error_m"],
                "val_crashed": result["crashed_episodes"],
                "timesteps": result["timesteps"],
            }
        )

    train(
        timesteps=int(cfg["timesteps"]),
        seed=int(cfg["seed"]),
        n_envs=int(cfg["n_envs"]),
        out=Path(tune.get_context().get_trial_dir()) / "run",
        base_name=cfg["base"] if kind == "residual" else None,
        config=config,
        progress_bar=False,
        checkpoint_every=10**12,  # no periodic checkpoints; the trial's best model is kept by its validation
        eval_every=int(cfg["eval_every"]),
        eval_episodes=int(cfg["val_episodes"]),
        kind=kind,
        learning_rate=float(cfg["learning_rate"]),
        ent_coef=float(cfg.get("ent_coef", 0.0)),
        on_validation=report,
    )


def tune_policy(
    kind: str = "end_to_end",
    out: str | Path = "runs/tune",
    num_samples: int = 16,
    timesteps: int | None = None,
    eval_every: int | None = None,
    n_envs: int | None = None,
    val_episodes: int | None = None,
    base_name: str = "pd",
    seed: int = 0,
    address: str | None = None,
    cpus: int = 2,
) -> tuple[Path, dict[str, Any]]:
    """Run the search; copy the best finished trial's model to ``out/best/`` and return its zip and record.

    ``num_samples`` trials (the first one :func:`default_point`, the others drawn from :func:`search_space`) run
    on the local Ray (``cpus`` CPUs, one trial per CPU) or on the cluster at ``address``; the budget of each
    (``timesteps``, ``eval_every``, ``n_envs``, ``val_episodes``) defaults to :data:`DEFAULT_BUDGET`. The record
    (``out/best/*.json``) gains ``tune``: the best trial's hyper-parameters and score, the defaults' trial and
    score, and every trial's (``trials``). Tune's own logs stay under ``out/<kind>_tune/``.
    """
    from ray import tune
    from ray.tune.schedulers import ASHAScheduler
    from ray.tune.search.basic_variant import BasicVariantGenerator

    from hexa_gym.evaluation.ray_backend import ray_session
    from hexa_gym.rl.training import KINDS, checkpoint_stem, default_base

    if kind not in KINDS:
        raise ValueError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
    budget = dict(DEFAULT_BUDGET[kind])
    for name, value in (("timesteps", timesteps), ("eval_every", eval_every), ("n_envs", n_envs),
                        ("val_episodes", val_episodes)):  # fmt: skip
        if value is not None:
            budget[name] = value
    for name, v in (("num_samples", num_samples), ("cpus", cpus), *budget.items()):
        if not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
            raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
    base = base_name if kind == "residual" else default_base(kind)
    out = Path(out).absolute()
    drawn = search_space(kind)
    space = {**drawn, "kind": kind, "base": base, "seed": seed, **budget}
    rungs = max(1, math.ceil(budget["timesteps"] / budget["eval_every"]))
    # max_t above the validations a trial reports (one more at the end of its run), so ASHA never stops a trial
    # that is about to finish; it stops the worse half at 1, 2, 4, ... validations
    scheduler = ASHAScheduler(max_t=2 * rungs + 2, grace_period=1, reduction_factor=2)
    searcher = BasicVariantGenerator(points_to_evaluate=[default_point(kind)])
    name = f"{kind}_tune"
    with ray_session(address, cpus):
        tuner = tune.Tuner(
            tune.with_resources(trainable, {"cpu": 1}),
            param_space=space,
            tune_config=tune.TuneConfig(
                metric=METRIC, mode="min", scheduler=scheduler, num_samples=num_samples, search_alg=searcher
            ),
            run_config=tune.RunConfig(name=name, storage_path=str(out), verbose=1),
        )
        results = tuner.fit()
    stem = checkpoint_stem(kind, base)
    trials = []
    for r in results:
        scores = [] if r.metrics_dataframe is None else list(r.metrics_dataframe[METRIC])
        run = Path(r.path) / "run" / f"{stem}.zip"
        trials.append(
            {
                **{k: r.config[k] for k in drawn},
                "best_" + METRIC: min(scores) if scores else None,
                "validations": len(scores),
                "timesteps": int(r.metrics["timesteps"]) if r.metrics and "timesteps" in r.metrics else 0,
                "finished": run.is_file(),
                "error": None if r.error is None else str(r.error).splitlines()[0],
                "path": str(run.parent),
            }
        )
    finished = [t for t in trials if t["finished"]]
    if not finished:
        raise RuntimeError(f"no trial ran to its end (errors: {[t['error'] for t in trials if t['error']]})")
    best = min(finished, key=lambda t: t["best_" + METRIC])
    defaults = next((t for t in trials if all(t[k] == v for k, v in default_point(kind).items())), None)
    dest = out / "best"
    shutil.rmtree(dest, ignore_errors=True)
    dest.mkdir(parents=True)
    for suffix in (".zip", ".json"):
        shutil.copy(Path(best["path"]) / f"{stem}{suffix}", dest / f"{stem}{suffix}")
    zip_path = dest / f"{stem}.zip"
    record = json.loads(zip_path.with_suffix(".json").read_text())
    record["tune"] = {
        "kind": kind,
        "metric": METRIC,
        "budget": budget,
        "best": best,
        "defaults": defaults,
        "trials": trials,
        "experiment_path": str(out / name),
    }
    zip_path.with_suffix(".json").write_text(json.dumps(record, indent=2))
    return zip_path, record
