"""Train the RL residual (PPO on a PD base) under domain randomization.

Training runs on the vector engine by default (``--engine vector``: hundreds of vehicles in arrays, validation on
the same engine); every evaluation (``--evaluate``, the one after training) runs on PyBullet.

Usage::

    python experiments/train_residual.py                      # default budget (3M RL steps on the vector engine)
    python experiments/train_residual.py --timesteps 4000 --out runs/smoke --no-eval
    python experiments/train_residual.py --ship               # also copy the result into hexa_gym/rl/checkpoints/
    python experiments/train_residual.py --evaluate --readme docs/rl.md   # evaluate the shipped one, table in the RL page

Writes under ``--out``: TensorBoard logs (``tb/``), periodic checkpoints (``checkpoints/``), the SB3
monitor file, the final model ``residual_ppo_<base>.zip`` with its ``.json`` record (command, seed,
versions, final evaluation), and the training curve ``training_curve.png``.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

from blocks import replace_block

DEFAULT_TIMESTEPS = 3_000_000

BLOCK = "rl-residual"
"""The block of the RL page (docs/rl.md) this script writes (:func:`blocks.replace_block`)."""
BLOCK_COMMAND = "python experiments/train_residual.py --evaluate --readme docs/rl.md"


def readme_table(results: dict, record: dict) -> str:
    """The README's table of the held-out evaluation (RMS / max position error in cm, crashes), and its source."""
    policies = [("rl_residual", "residual on " + record.get("base", "pd").upper()), ("base_alone", "base alone")]
    policies.append(("adrc", "ADRC"))
    lines = [
        "| case | " + " | ".join(label for _, label in policies) + " |",
        "|---|" + "---|" * len(policies),
    ]
    for scenario, rows in results.items():
        cells = []
        for key, _ in policies:
            m = rows[key]
            crashed = int(m["crashed"])
            note = f" ({crashed} crashed)" if crashed else ""
            cells.append(f"{100 * m['rms_position_error_m']:.2f} / {100 * m['max_position_error_m']:.2f}{note}")
        lines.append(f"| `{scenario}` | " + " | ".join(cells) + " |")
    train = (
        f"Position error RMS / max in cm (held-out sets: mean RMS, worst max). Checkpoint: {record.get('timesteps')} "
        f"RL steps on the {record.get('engine', 'pybullet')} engine in {record.get('train_wall_s')} s "
        f"(`{record.get('command', 'python experiments/train_residual.py')}`), model of step "
        f"{record.get('selected_step')} (best validation return). Crashed episodes over all cases: "
        + ", ".join(f"{label} {sum(int(rows[key]['crashed']) for rows in results.values())}" for key, label in policies)
        + "."
    )
    return "\n".join(lines) + "\n\n" + train


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Train the residual PPO policy on top of a base controller.")
    parser.add_argument(
        "--timesteps", type=int, default=DEFAULT_TIMESTEPS, help=f"RL steps (default {DEFAULT_TIMESTEPS})"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--engine", default="vector", choices=["vector", "pybullet"], help="training engine (default vector)"
    )
    parser.add_argument(
        "--n-envs", type=int, default=None, help="envs: vehicles (vector, default 256) or processes (pybullet, 2)"
    )
    parser.add_argument("--base", default="pd", choices=["pd", "smc", "adrc"], help="base controller (default pd)")
    parser.add_argument(
        "--actor", default="zero_error", choices=["zero_error", "mlp"],
        help="PPO actor: zero_error (default: no residual at zero tracking error, hexa_gym.rl.network) or SB3's mlp",
    )  # fmt: skip
    parser.add_argument("--out", default="runs/residual", help="output folder (default runs/residual)")
    parser.add_argument("--no-eval", action="store_true", help="skip the final evaluation")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--ship", action="store_true", help="copy the model and record into hexa_gym/rl/checkpoints/")
    parser.add_argument(
        "--evaluate",
        metavar="ZIP",
        nargs="?",
        const="shipped",
        help="only evaluate a checkpoint (default: the shipped one) against its base and ADRC",
    )
    parser.add_argument("--readme", metavar="FILE", help="with --evaluate: put the table into FILE's residual block")
    parser.add_argument(
        "--heldout", type=int, default=30, help="held-out randomized episodes in the evaluation (default 30)"
    )
    parser.add_argument(
        "--tune", type=int, nargs="?", const=8, metavar="TRIALS",
        help="Ray Tune search (lr, residual scale, action penalty; ASHA) with TRIALS trials (default 8) into --out",
    )  # fmt: skip
    args = parser.parse_args(argv)
    if args.timesteps <= 0 or (args.n_envs is not None and args.n_envs <= 0):
        parser.error("--timesteps and --n-envs must be positive")
    if args.tune is not None:
        from hexa_gym.rl.tune import tune_residual  # needs the ray extra

        path, record = tune_residual(out=args.out, num_samples=args.tune, base_name=args.base, seed=args.seed)
        print(f"best trial: {record['tune']}\nits checkpoint (ResidualPolicy.load): {path}")
        return

    from hexa_gym.rl import ResidualPolicy
    from hexa_gym.rl.curves import plot_training_curve
    from hexa_gym.rl.evaluate import compare_residual, format_table
    from hexa_gym.rl.training import train

    if args.readme and not args.evaluate:
        parser.error("--readme needs --evaluate")
    if args.evaluate:
        policy = ResidualPolicy.load(None if args.evaluate == "shipped" else args.evaluate)
        results = compare_residual(policy, seeds=args.heldout)
        print(format_table(results))
        if args.readme:
            try:
                replace_block(args.readme, BLOCK, readme_table(results, policy.metadata), BLOCK_COMMAND)
            except ValueError as exc:
                raise SystemExit(str(exc)) from None
            print(f"updated the residual block of {args.readme}")
        return

    out = Path(args.out)
    print(
        f"training PPO residual on a {args.base} base on the {args.engine} engine: {args.timesteps} steps, "
        f"seed {args.seed}, {args.n_envs or 'default'} envs -> {out}"
    )
    _, record = train(
        timesteps=args.timesteps,
        seed=args.seed,
        n_envs=args.n_envs,
        out=out,
        base_name=args.base,
        progress_bar=not args.no_progress,
        engine=args.engine,
        actor=args.actor,
    )
    record["command"] = "python experiments/train_residual.py " + " ".join(argv if argv is not None else sys.argv[1:])
    stem = out / f"residual_ppo_{args.base}"
    png = plot_training_curve(
        out / "monitor.monitor.csv",
        out / "training_curve.png",
        record.get("validation"),
        record.get("selected_step"),
        record.get("validation_episodes"),
    )
    print(
        f"trained in {record['train_wall_s']:.0f} s; final mean episode return {record['final_mean_episode_return']:.1f}; "
        f"shipping the model of step {record['selected_step']} (best validation return)"
    )
    if png:
        print(f"training curve: {png}")
    if not args.no_eval:
        policy = ResidualPolicy.load(stem.with_suffix(".zip"))
        results = compare_residual(policy, seeds=args.heldout)
        record["evaluation"] = results
        print(format_table(results))
    stem.with_suffix(".json").write_text(json.dumps(record, indent=2))
    if args.ship:
        dest = Path(__file__).resolve().parents[1] / "hexa_gym" / "rl" / "checkpoints"
        dest.mkdir(parents=True, exist_ok=True)
        for suffix in (".zip", ".json"):
            shutil.copy(stem.with_suffix(suffix), dest / stem.with_suffix(suffix).name)
        if png:
            shutil.copy(png, dest / "training_curve.png")
        print(f"shipped to {dest}")


if __name__ == "__main__":
    main()
