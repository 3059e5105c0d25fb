"""Per-vehicle tasks for the vector engine: every vehicle flies its own reference, drawn at its reset.

:class:`~hexa_gym.vector.TiltedHexarotorVectorEnv` flies one ``task`` for all vehicles. Randomized training
(the batched twin of :class:`~hexa_gym.rl.domain.RandomHoverTask`) needs one task per vehicle, so this subclass
adds the minimal hook: a ``sampler`` called at each vehicle's reset (``reset`` or next-step autoreset) with that
vehicle's own generator, returning its task and its start.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hexa_gym.envs import initial_state as start
from hexa_gym.kinematics import body_rates_from_euler_rates, quaternion_from_euler
from hexa_gym.trajectories import Hover, Trajectory, reference_vector
from hexa_gym.vector.env import TiltedHexarotorVectorEnv

Array = NDArray[np.float64]

TaskSampler = Callable[[np.random.Generator], tuple[Trajectory, "str | dict[str, Any]"]]
"""``sampler(rng) -> (task, initial_state)``: any :class:`~hexa_gym.trajectories.Trajectory` and an
``initial_state`` spec of the single env (``"air"``, ``"ground"`` or a dict)."""


class PerVehicleTaskVectorEnv(TiltedHexarotorVectorEnv):
    """N vehicles, each flying its own task from its own start, both drawn at each of its resets.

    Parameters
    ----------
    num_envs:
        Number of vehicles.
    sampler:
        :data:`TaskSampler`, called with ``np_randoms[i]`` at every reset of vehicle ``i``.
    **kwargs:
        Those of :class:`TiltedHexarotorVectorEnv` except ``task`` and ``initial_state``.

    A :class:`~hexa_gym.trajectories.Hover` (and any task past its ``end_time``, if it has one) is sampled once;
    other tasks are sampled at every control step of their vehicle. :attr:`tasks` holds each vehicle's task.
    """

    def __init__(self, num_envs: int, sampler: TaskSampler, **kwargs: Any) -> None:
        for key in ("task", "initial_state"):
            if key in kwargs:
                raise ValueError(f"PerVehicleTaskVectorEnv draws each vehicle's task and start; do not pass {key}")
        if not callable(sampler):
            raise TypeError(f"sampler must be callable as sampler(rng), got {type(sampler).__name__}")
        self.sampler = sampler
        super().__init__(num_envs, **kwargs)
        self.tasks: list[Trajectory] = [Hover((0.0, 0.0, 1.0))] * self.num_envs
        self._refs = np.zeros((self.num_envs, 18))
        self._const_after_s = np.zeros(self.num_envs)  # the task's reference is constant from this time on

    def _reset_envs(self, ids: NDArray[np.intp]) -> None:
        super()._reset_envs(ids)  # params, wrenches, step counters (at the shared default task's start)
        if len(ids) == 0:
            return
        s, n = self._state, self.params.n_rotors
        for i in ids.tolist():
            task, spec = self.sampler(self.np_randoms[i])
            if not callable(getattr(task, "sample", None)):
                raise TypeError(f"sampler must return a task with sample(t), got {type(task).__name__}")
            start.check_spec(spec)
            ref = task.sample(0.0)
            init = start.resolve(spec, ref, float(self._hover_speed[i]), n, self.params.omega_max)
            self.tasks[i] = task
            self._refs[i] = reference_vector(ref, 0.0)
            end = 0.0 if isinstance(task, Hover) else getattr(task, "end_time", None)
            self._const_after_s[i] = math.inf if end is None else float(end)
            s.position[:, i], s.velocity[:, i] = init.position, init.velocity
            s.quaternion[:, i] = quaternion_from_euler(*init.euler)
            s.rotation = None
            s.omega_body[:, i] = body_rates_from_euler_rates(init.euler[0], init.euler[1], *init.euler_rates)
            s.rotor_speeds[:, i] = init.rotor_speeds
            s.thrusts[:, i] = self._model.gain[:, i] * init.rotor_speeds**2
            self._command[:, i] = init.rotor_speeds
            self._took_off[i] = init.position[2] > start.GROUND_CLEARANCE + 0.1

    def _reference(self) -> Array:
        t = self._steps * self.control_dt
        for i in np.flatnonzero(t <= self._const_after_s + self.control_dt).tolist():
            self._refs[i] = reference_vector(self.tasks[i].sample(float(t[i])), float(t[i]))
        return self._refs.copy()
