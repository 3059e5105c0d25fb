"""Environments (PyBullet glue only)."""

from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv
from hexa_gym.model.params import GROUND_CLEARANCE  # re-exported: its home is hexa_gym.model.params
from hexa_gym.task.reward import RewardWeights, tracking_reward

__all__ = ["GROUND_CLEARANCE", "RewardWeights", "TiltedHexarotorEnv", "tracking_reward"]
