"""Many hexarotors at once: the vector engine and its batched params.

``gym.make_vec("TiltedHexarotor-v0", num_envs=N)`` returns a :class:`TiltedHexarotorVectorEnv`.
"""

from hexa_gym.vector.env import TiltedHexarotorVectorEnv
from hexa_gym.vector.params import BatchParams

__all__ = ["BatchParams", "TiltedHexarotorVectorEnv"]
