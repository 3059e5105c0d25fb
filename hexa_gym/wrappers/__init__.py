"""Composable disturbance wrappers: thin shells over :mod:`hexa_gym.disturbances` (each disturbance's
arguments, checks and physics live there, shared with the vector twins of :mod:`hexa_gym.wrappers.vector`) that work on any env providing the few members of
:mod:`hexa_gym.protocol` that each one needs (``requires``); :mod:`hexa_gym.envs.host` helps
an env of one's own provide them.

Stack them like any Gymnasium wrapper; external forces of stacked wrappers add up, and each
wrapper adds what it applied to ``info["disturbance"]`` (see :mod:`hexa_gym.wrappers.base`)::

    import gymnasium as gym
    import hexa_gym
    from hexa_gym.wrappers import DrydenWind, MotorFault, SensorNoise, WindShear

    env = gym.make("TiltedHexarotor-v0")
    env = WindShear(env)                       # eq. 41, 31-45 s
    env = DrydenWind(env, w20=7.7)             # light turbulence
    env = MotorFault(env, rotor=0, fraction=0.2, start=10.0)
    env = SensorNoise(env)                     # outermost: noise on what the policy sees
"""

from hexa_gym.wrappers.base import DisturbanceWrapper, ModelWrapper, WrenchWrapper, add_disturbance_info
from hexa_gym.wrappers.dryden import DrydenWind
from hexa_gym.wrappers.faults import MotorFault
from hexa_gym.wrappers.payload import PayloadMass
from hexa_gym.wrappers.random_wind import RandomWindAndPayload
from hexa_gym.wrappers.randomization import ModelMismatch, ParameterRandomization
from hexa_gym.wrappers.schedules import Payload, WindBlow, WindShear
from hexa_gym.wrappers.sensing import SensorNoise
from hexa_gym.wrappers.wrench_schedule import WrenchSchedule

__all__ = [
    "DisturbanceWrapper",
    "DrydenWind",
    "ModelMismatch",
    "ModelWrapper",
    "MotorFault",
    "ParameterRandomization",
    "Payload",
    "PayloadMass",
    "RandomWindAndPayload",
    "SensorNoise",
    "WindBlow",
    "WindShear",
    "WrenchSchedule",
    "WrenchWrapper",
    "add_disturbance_info",
]
