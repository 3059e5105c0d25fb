"""Disturbances for :class:`~hexa_gym.vector.TiltedHexarotorVectorEnv`, as Gymnasium vector wrappers.

Each wrapper is the batched twin of one in :mod:`hexa_gym.wrappers`, takes its arguments and calls the same
pure functions for its physics (eqs. 41/42 and the payload force, ``randomize_params``, ``DrydenGust`` and
``drag_force``, the sensing model and measurement schedule); schedules of time are evaluated once per distinct
vehicle time. Random draws follow the single-env rules (:mod:`hexa_gym.wrappers.vector.base`): one stream per
vehicle and wrapper, derived from the seed and the wrapper's ``source`` name, so vehicle ``i`` of
``reset(seed=s)`` draws what the single-env twin draws on a single env reset with ``seed=s + i``, and adding or
removing a wrapper leaves the others' draws bit-identical. The env's own generators are never drawn from.

They talk to the env only through the batched protocol (:data:`hexa_gym.protocol.BATCHED_PROTOCOL_MEMBERS`),
found on any layer of the wrapper chain, so they run on any batched env that provides the members they use.
Wrappers act on the vehicles that ``just_reset`` names after each ``reset``/``step`` (the Gymnasium 1.x
next-step autoreset resets vehicles inside ``step``).
"""

from hexa_gym.wrappers.vector.airframe import (
    VectorModelMismatch,
    VectorMotorFault,
    VectorParameterRandomization,
    VectorPayloadMass,
)
from hexa_gym.wrappers.vector.base import VectorDisturbance, VectorModelWrapper
from hexa_gym.wrappers.vector.dryden import VectorDrydenWind
from hexa_gym.wrappers.vector.random_wind import VectorRandomWindAndPayload
from hexa_gym.wrappers.vector.schedules import VectorPayload, VectorWindBlow, VectorWindShear, VectorWrenchSchedule
from hexa_gym.wrappers.vector.sensing import VectorSensorNoise
from hexa_gym.wrappers.vector.subset import VectorSubset

__all__ = [
    "VectorDisturbance",
    "VectorDrydenWind",
    "VectorModelMismatch",
    "VectorModelWrapper",
    "VectorMotorFault",
    "VectorParameterRandomization",
    "VectorPayload",
    "VectorPayloadMass",
    "VectorRandomWindAndPayload",
    "VectorSensorNoise",
    "VectorSubset",
    "VectorWindBlow",
    "VectorWindShear",
    "VectorWrenchSchedule",
]
