"""Per-vehicle tasks for the vector engine: every vehicle flies its own reference, drawn at its reset.

:class:`PerVehicleTaskVectorEnv` is :class:`~hexa_gym.vector.TiltedHexarotorVectorEnv` with its public
``task_sampler`` hook made the required second argument (``PerVehicleTaskVectorEnv(N, sampler)`` is
``TiltedHexarotorVectorEnv(N, task_sampler=sampler)``); see :mod:`hexa_gym.task.episodes` for the rules.
"""

from __future__ import annotations

from typing import Any

from hexa_gym.task.episodes import TaskSampler
from hexa_gym.vector.env import TiltedHexarotorVectorEnv

__all__ = ["PerVehicleTaskVectorEnv", "TaskSampler"]


class PerVehicleTaskVectorEnv(TiltedHexarotorVectorEnv):
    """N vehicles, each flying its own task from its own start, both drawn at each of its resets.

    Parameters
    ----------
    num_envs:
        Number of vehicles.
    sampler:
        :data:`~hexa_gym.task.episodes.TaskSampler`, called with ``np_randoms[i]`` at every reset of vehicle
        ``i`` (the env's ``task_sampler``).
    **kwargs:
        Those of :class:`TiltedHexarotorVectorEnv` except ``task``, ``initial_state`` and ``task_sampler``.

    :attr:`tasks` holds each vehicle's task.
    """

    def __init__(self, num_envs: int, sampler: TaskSampler, **kwargs: Any) -> None:
        for key in ("task", "initial_state", "task_sampler"):
            if key in kwargs:
                raise ValueError(f"PerVehicleTaskVectorEnv draws each vehicle's task and start; do not pass {key}")
        if not callable(sampler):
            raise TypeError(f"sampler must be callable as sampler(rng), got {type(sampler).__name__}")
        super().__init__(num_envs, task_sampler=sampler, **kwargs)

    @property
    def sampler(self) -> TaskSampler:
        """The task sampler (the env's ``task_sampler``)."""
        assert self.task_sampler is not None
        return self.task_sampler
