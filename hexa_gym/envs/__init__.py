"""Environments (PyBullet glue only)."""

from hexa_gym.envs.initial_state import GROUND_CLEARANCE
from hexa_gym.envs.reward import RewardWeights, tracking_reward
from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv

__all__ = ["GROUND_CLEARANCE", "RewardWeights", "TiltedHexarotorEnv", "tracking_reward"]
