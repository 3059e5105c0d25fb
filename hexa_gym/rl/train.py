"""The training command line: ``main(argv)`` of ``experiments/train_residual.py``, ``experiments/train_policy.py``
and ``hexa-gym train``.

Training runs on the vector engine by default (``--engine vector``: a thousand vehicles in arrays, validation on the
same engine); every evaluation (``--evaluate``, the one after training) runs on PyBullet.

Usage::

    python experiments/train_residual.py                      # the residual: 3M RL steps on the vector engine
    python experiments/train_residual.py --timesteps 40000 --out runs/smoke --no-eval
    python experiments/train_residual.py --ship               # also copy the result into hexa_gym/rl/checkpoints/
    python experiments/train_residual.py --evaluate --readme README.md   # evaluate the shipped one, table in README
    python experiments/train_policy.py                        # the end-to-end policy (--policy end_to_end)

Writes under ``--out``: TensorBoard logs (``tb/``), periodic checkpoints (``checkpoints/``), the SB3 monitor file,
the selected model (``residual_ppo_<base>.zip`` or ``policy_ppo.zip``) with its ``.json`` record (command, seed,
versions, timings, validation curve, final evaluation) and the curves ``training_curve.png``.

Bad input exits with status 2 and names the flag: ``--timesteps`` below one rollout, ``--n-envs`` below 1.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

DEFAULT_TIMESTEPS = {"residual": 3_000_000, "end_to_end": 2_000_000}
"""RL steps of a training run by default, per policy kind."""

CHECKPOINTS = Path(__file__).resolve().parent / "checkpoints"
"""Where ``--ship`` copies the result (the package's shipped checkpoints)."""


def parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The argument parser of :func:`main`."""
    p = argparse.ArgumentParser(
        prog=prog, description="Train a PPO policy: a residual on a base controller, or end-to-end."
    )
    p.add_argument(
        "--policy", default="residual", choices=["residual", "end_to_end"],
        help="residual (default: a residual wrench on --base) or end_to_end (the whole wrench, no base controller)",
    )  # fmt: skip
    p.add_argument("--timesteps", type=int, default=None, help="RL steps (default 3M); at least one rollout")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--engine", default="vector", choices=["vector", "pybullet"], help="training engine (default vector)"
    )
    p.add_argument(
        "--n-envs",
        type=int,
        default=None,
        help="vehicles (vector, default 512; end-to-end 256) or processes (pybullet, 2)",
    )
    p.add_argument(
        "--base", default="pd", choices=["pd", "smc", "adrc"], help="residual's base controller (default pd)"
    )
    p.add_argument(
        "--actor", default=None, choices=["zero_error", "structured", "structured_zero_error", "mlp"],
        help="PPO actor (hexa_gym.rl.network): zero_error (the residual's default: zero action at zero tracking "
        "error), structured (the end-to-end default: linear plus zero_error), structured_zero_error (its linear "
        "part on the errors only) or SB3's mlp",
    )  # fmt: skip
    p.add_argument("--lr", type=float, default=None, help="initial learning rate (default: PPO_SETTINGS)")
    p.add_argument("--batch-size", type=int, default=None, help="PPO minibatch (default: PPO_SETTINGS)")
    p.add_argument("--n-epochs", type=int, default=None, help="PPO epochs per rollout (default: PPO_SETTINGS)")
    p.add_argument("--n-steps", type=int, default=None, help="PPO rollout length per env (default: PPO_SETTINGS)")
    p.add_argument("--ent-coef", type=float, default=0.0, help="PPO entropy coefficient (default 0)")
    p.add_argument(
        "--eval-episodes", type=int, default=None,
        help="validation episodes (default 64 on the vector engine, 10 on PyBullet; 0: no validation, keep the last)",
    )  # fmt: skip
    p.add_argument(
        "--eval-every", type=int, default=None, help="RL steps between validations (default 600k on the vector engine)"
    )
    p.add_argument("--out", default=None, help="output folder (default runs/residual or runs/policy)")
    p.add_argument("--no-eval", action="store_true", help="skip the final evaluation")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--ship", action="store_true", help="copy the model and record into hexa_gym/rl/checkpoints/")
    p.add_argument(
        "--evaluate", metavar="ZIP", nargs="?", const="shipped",
        help="only evaluate a checkpoint (default: the shipped one) against its base and ADRC",
    )  # fmt: skip
    p.add_argument("--readme", metavar="FILE", help="with --evaluate: put the table into FILE's residual block")
    p.add_argument(
        "--heldout", type=int, default=30, help="held-out randomized episodes in the evaluation (default 30)"
    )
    p.add_argument(
        "--tune", type=int, nargs="?", const=16, metavar="TRIALS",
        help="Ray Tune search on the vector engine (ASHA) with TRIALS trials (default 16) into --out: end-to-end the "
        "learning rate and entropy coefficient, residual the learning rate, scale and action penalty; --timesteps "
        "and --n-envs set each trial's (default 1M steps)",
    )  # fmt: skip
    return p


def tune_summary(tune: dict[str, Any]) -> str:
    """The search's result in a few lines: every trial by score, the best against the defaults."""
    metric = "best_" + tune["metric"]
    lines = [f"{len(tune['trials'])} trials of {tune['budget']['timesteps']} RL steps ({tune['kind']}), by {metric}:"]
    for t in sorted(tune["trials"], key=lambda t: math.inf if t[metric] is None else t[metric]):
        hp = ", ".join(f"{k} {t[k]:.3g}" for k in t if k not in TRIAL_KEYS)
        score = "no validation" if t[metric] is None else f"{t[metric]:.4f} m"
        lines.append(f"  {score:>14}  {hp}  ({t['validations']} validations{', finished' if t['finished'] else ''})")
    best, defaults = tune["best"], tune["defaults"]
    lines.append(f"best: {best[metric]:.4f} m; the defaults: " + (
        "not run" if defaults is None or defaults[metric] is None else f"{defaults[metric]:.4f} m"
        + (" (the defaults win)" if defaults[metric] <= best[metric] else "")
    ))  # fmt: skip
    return "\n".join(lines)


TRIAL_KEYS = ("best_val_score_m", "validations", "timesteps", "finished", "error", "path")
"""The keys of a trial's record in ``tune["trials"]`` that are not hyper-parameters."""


def main(
    argv: list[str] | None = None,
    write_readme: Callable[[str, dict[str, Any], dict[str, Any]], None] | None = None,
    command: str = "python experiments/train_residual.py",
) -> None:
    """Train, evaluate or tune from the command line ``argv`` (default ``sys.argv[1:]``).

    ``write_readme(path, results, record)`` writes the README block of ``--readme`` (the experiments script passes
    its own; without it ``--readme`` is refused). ``command`` is the command line recorded in the training record.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    p = parser()
    args = p.parse_args(argv)
    from hexa_gym.rl.training import ppo_settings, rollout_size

    kind = args.policy
    timesteps = DEFAULT_TIMESTEPS[kind] if args.timesteps is None else args.timesteps
    if args.n_envs is not None and args.n_envs < 1:
        p.error(f"--n-envs must be at least 1, got {args.n_envs}")
    if args.eval_episodes is not None and args.eval_episodes < 0:
        p.error(f"--eval-episodes must be at least 0, got {args.eval_episodes}")
    for flag, value in (("--batch-size", args.batch_size), ("--n-epochs", args.n_epochs), ("--n-steps", args.n_steps)):
        if value is not None and value < 1:
            p.error(f"{flag} must be at least 1, got {value}")
    if args.eval_every is not None and args.eval_every < 1:
        p.error(f"--eval-every must be at least 1, got {args.eval_every}")
    if kind == "end_to_end" and args.engine != "vector":
        p.error("--policy end_to_end trains on --engine vector only")
    one_rollout = rollout_size(args.engine, args.n_envs, kind, args.n_steps)
    if timesteps < one_rollout and not args.evaluate:
        p.error(
            f"--timesteps must be at least one rollout ({args.n_steps or ppo_settings(args.engine, kind)['n_steps']} steps x "
            f"{args.n_envs or 'the default'} envs = {one_rollout}), got {timesteps}"
        )
    if args.tune is not None:
        if args.tune < 1:
            p.error(f"--tune must be at least 1 trial, got {args.tune}")
        from hexa_gym.rl.tune import tune_policy  # needs the ray extra

        path, record = tune_policy(
            kind, out=args.out or "runs/tune", num_samples=args.tune, timesteps=args.timesteps, n_envs=args.n_envs,
            base_name=args.base, seed=args.seed,
        )  # fmt: skip
        print(tune_summary(record["tune"]))
        print(f"the best trial's model ({'EndToEndPolicy' if kind == 'end_to_end' else 'ResidualPolicy'}.load): {path}")
        return
    if args.readme and not args.evaluate:
        p.error("--readme needs --evaluate")
    if args.readme and write_readme is None:
        p.error("--readme is written by experiments/train_residual.py")

    from hexa_gym.rl.curves import plot_training_curves
    from hexa_gym.rl.end_to_end import EndToEndPolicy
    from hexa_gym.rl.evaluate import compare_residual, format_table
    from hexa_gym.rl.policy import ResidualPolicy
    from hexa_gym.rl.training import checkpoint_stem, default_base, train

    cls = EndToEndPolicy if kind == "end_to_end" else ResidualPolicy
    if args.evaluate:
        policy = cls.load(None if args.evaluate == "shipped" else args.evaluate)
        results = compare_residual(policy, seeds=args.heldout)
        print(format_table(results))
        if args.readme and write_readme is not None:
            try:
                write_readme(args.readme, results, policy.metadata)
            except ValueError as exc:
                raise SystemExit(str(exc)) from None
            print(f"updated the residual block of {args.readme}")
        return

    base = default_base(kind) if kind == "end_to_end" else args.base
    out = Path(args.out or ("runs/policy" if kind == "end_to_end" else "runs/residual"))
    print(
        f"training the PPO {kind.replace('_', '-')} policy (base {base}) on the {args.engine} engine: {timesteps} "
        f"steps, seed {args.seed}, {args.n_envs or 'default'} envs -> {out}"
    )
    _, record = train(
        timesteps=timesteps,
        seed=args.seed,
        n_envs=args.n_envs,
        out=out,
        base_name=base,
        progress_bar=not args.no_progress,
        engine=args.engine,
        actor=args.actor,
        kind=kind,
        learning_rate=args.lr,
        ent_coef=args.ent_coef,
        batch_size=args.batch_size,
        n_epochs=args.n_epochs,
        n_steps=args.n_steps,
        eval_episodes=args.eval_episodes,
        eval_every=args.eval_every,
    )
    record["command"] = f"{command} {' '.join(argv)}".strip()
    stem = out / checkpoint_stem(kind, base)
    png = plot_training_curves(out / "monitor.monitor.csv", out / "training_curve.png", record)
    print(
        f"trained in {record['train_wall_s']:.0f} s (rollouts {record['rollout_s']:.1f} s, learner {record['learner_s']:.1f} s, "
        f"validation {record['eval_s']:.1f} s; {record['rl_steps_per_s']:.0f} RL steps/s); shipping the model of step "
        f"{record['selected_step']} ({record['selection']})"
    )
    if png:
        print(f"training curves: {png}")
    if not args.no_eval:
        policy = cls.load(stem.with_suffix(".zip"))
        results = compare_residual(policy, seeds=args.heldout)
        record["evaluation"] = results
        print(format_table(results))
    stem.with_suffix(".json").write_text(json.dumps(record, indent=2))
    if args.ship:
        CHECKPOINTS.mkdir(parents=True, exist_ok=True)
        for suffix in (".zip", ".json"):
            shutil.copy(stem.with_suffix(suffix), CHECKPOINTS / stem.with_suffix(suffix).name)
        figures = CHECKPOINTS.parents[2] / "docs" / "figures" / "rl"  # a source checkout's docs
        if png and figures.parent.is_dir():
            figures.mkdir(exist_ok=True)
            shutil.copy(png, figures / f"{stem.name}.png")
        print(f"shipped to {CHECKPOINTS}" + (f" (curves: {figures / f'{stem.name}.png'})" if png else ""))


if __name__ == "__main__":
    main()
