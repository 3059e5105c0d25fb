"""RL residual baseline on stable-baselines3 (needs the ``rl`` extra: stable-baselines3 and torch).

- :class:`ResidualActionWrapper`: the applied action is ``base(obs) + residual`` in wrench space.
- :class:`ResidualPolicy`: a trained residual plus its base, with the SB3 ``predict`` signature;
  ``ResidualPolicy.load()`` loads the shipped checkpoint.
- :class:`EndToEndPolicy`: the end-to-end PPO policy (observation -> wrench, no base controller);
  ``EndToEndPolicy.load()`` loads the shipped one.
- :func:`make_training_env`, :func:`train`: the domain-randomized PPO training
  (``hexa_gym.rl.train.main``: ``experiments/train_residual.py``, ``experiments/train_policy.py``).
"""

from hexa_gym.rl.config import ResidualConfig
from hexa_gym.rl.end_to_end import SHIPPED_POLICY, EndToEndPolicy, GravityFeedforward
from hexa_gym.rl.policy import SHIPPED_CHECKPOINT, ResidualPolicy, make_base
from hexa_gym.rl.residual import ResidualActionWrapper, ResidualFeatures

__all__ = [
    "SHIPPED_CHECKPOINT",
    "SHIPPED_POLICY",
    "EndToEndPolicy",
    "GravityFeedforward",
    "ResidualActionWrapper",
    "ResidualConfig",
    "ResidualFeatures",
    "ResidualPolicy",
    "make_base",
]
