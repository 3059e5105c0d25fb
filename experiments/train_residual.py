"""Train the RL residual (PPO on a PD base) under domain randomization: ``hexa_gym.rl.train.main`` plus the README
block of ``--evaluate --readme``.

Training runs on the vector engine by default (``--engine vector``: a thousand vehicles in arrays, validation on
the same engine); every evaluation (``--evaluate``, the one after training) runs on PyBullet.

Usage::

    python experiments/train_residual.py                      # default budget (3M RL steps on the vector engine)
    python experiments/train_residual.py --timesteps 40000 --out runs/smoke --no-eval
    python experiments/train_residual.py --ship               # also copy the result into hexa_gym/rl/checkpoints/
    python experiments/train_residual.py --evaluate --readme docs/rl.md   # evaluate the shipped one, table in the RL page

Writes under ``--out``: TensorBoard logs (``tb/``), periodic checkpoints (``checkpoints/``), the SB3
monitor file, the final model ``residual_ppo_<base>.zip`` with its ``.json`` record (command, seed,
versions, timings, validation, final evaluation), and the curves ``training_curve.png``. All flags:
``python experiments/train_residual.py --help`` (:mod:`hexa_gym.rl.train`).
"""

from __future__ import annotations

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


def write_readme(path: str, results: dict, record: dict) -> None:
    """Put the held-out table into ``path``'s residual block (``--evaluate --readme``)."""
    from blocks import replace_block  # experiments/blocks.py, beside this script

    replace_block(path, BLOCK, readme_table(results, record), BLOCK_COMMAND)


def main(argv: list[str] | None = None) -> None:
    """``hexa_gym.rl.train.main`` with this script's README writer."""
    from hexa_gym.rl.train import main as train_main

    train_main(argv, write_readme=write_readme, command="python experiments/train_residual.py")


if __name__ == "__main__":
    main()
