"""RL residual baseline on stable-baselines3 (needs the ``rl`` extra: stable-baselines3 and torch).

- :class:`ResidualActionWrapper`: the applied action is ``base(obs) + residual`` in wrench space.
- :class:`ResidualPolicy`: a trained residual plus its base, with the SB3 ``predict`` signature;
  ``ResidualPolicy.load()`` loads the shipped checkpoint.
- :func:`make_training_env`, :func:`train`: the domain-randomized PPO training
  (``experiments/train_residual.py`` is the command line).
"""

from hexa_gym.rl.config import ResidualConfig
from hexa_gym.rl.policy import SHIPPED_CHECKPOINT, ResidualPolicy, make_base
from hexa_gym.rl.residual import ResidualActionWrapper, ResidualFeatures

__all__ = [
    "SHIPPED_CHECKPOINT",
    "ResidualActionWrapper",
    "ResidualConfig",
    "ResidualFeatures",
    "ResidualPolicy",
    "make_base",
]
