"""Environments (PyBullet glue only)."""

from hexa_gym.envs.tilted_hexarotor import GROUND_CLEARANCE, RewardWeights, TiltedHexarotorEnv

__all__ = ["GROUND_CLEARANCE", "RewardWeights", "TiltedHexarotorEnv"]
