"""Environments (PyBullet glue only)."""

from hexa_gym.envs.reward import RewardWeights, tracking_reward
from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv
from hexa_gym.params import GROUND_CLEARANCE  # re-exported: its home is hexa_gym.params

__all__ = ["GROUND_CLEARANCE", "RewardWeights", "TiltedHexarotorEnv", "tracking_reward"]
