"""hexa_gym: a Gymnasium + PyBullet testbed for a passively tilted, fully actuated hexarotor.

Importing the package registers ``TiltedHexarotor-v0``::

    import gymnasium as gym
    import hexa_gym  # noqa: F401

    env = gym.make("TiltedHexarotor-v0")                      # one vehicle, PyBullet
    envs = gym.make_vec("TiltedHexarotor-v0", num_envs=1024)  # 1024 vehicles, the numpy vector engine
"""

from gymnasium.envs.registration import register, registry

from hexa_gym.model.params import GRAVITY, HexarotorParams

__version__ = "0.1.0"

ENV_ID = "TiltedHexarotor-v0"

if ENV_ID not in registry:
    register(
        id=ENV_ID,
        entry_point="hexa_gym.envs.tilted_hexarotor:TiltedHexarotorEnv",
        vector_entry_point="hexa_gym.vector.env:TiltedHexarotorVectorEnv",
    )

__all__ = ["ENV_ID", "GRAVITY", "HexarotorParams", "__version__"]
