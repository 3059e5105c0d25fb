"""Train the end-to-end PPO policy (``rl_policy``: observation -> wrench, no base controller) on the vector engine.

``python experiments/train_policy.py [flags]`` is ``python experiments/train_residual.py --policy end_to_end
[flags]`` (:mod:`hexa_gym.rl.train`; the choices are in docs/rl.md)::

    python experiments/train_policy.py                        # 3M RL steps, validation, held-out evaluation
    python experiments/train_policy.py --timesteps 1000000 --out runs/policy --ship
"""

from __future__ import annotations


def main(argv: list[str] | None = None) -> None:
    import sys

    from hexa_gym.rl.train import main as train_main

    args = list(sys.argv[1:] if argv is None else argv)
    train_main(["--policy", "end_to_end", *args], command="python experiments/train_policy.py")


if __name__ == "__main__":
    main()
