"""What each vehicle of the vector engine flies: its task, its reference at every step, its start at each reset.

Either one ``task`` and one ``initial_state`` for every vehicle (sampled once per distinct step), or a
``task_sampler`` (:data:`TaskSampler`): called at every reset of vehicle ``i`` (``reset`` or next-step autoreset)
with that vehicle's generator ``np_randoms[i]``, it returns the task and start spec of its new episode
(randomized training, the batched twin of :class:`~hexa_gym.rl.domain.RandomHoverTask`). A per-vehicle
:class:`~hexa_gym.task.trajectories.Hover` (and any task past its ``end_time``, if it has one) is sampled once; other
tasks are sampled at every control step of their vehicle.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hexa_gym.model.kinematics import body_rates_from_euler_rates, quaternion_from_euler
from hexa_gym.task import initial_state as start
from hexa_gym.task.trajectories import Hover, Trajectory, reference_vector

Array = NDArray[np.float64]

TaskSampler = Callable[[np.random.Generator], tuple[Trajectory, "str | dict[str, Any]"]]
"""``sampler(rng) -> (task, initial_state)``: any :class:`~hexa_gym.task.trajectories.Trajectory` and an
``initial_state`` spec of the single env (``"air"``, ``"ground"`` or a dict)."""


def _check_task(task: Any, who: str) -> None:
    if not callable(getattr(task, "sample", None)):
        raise TypeError(f"{who} must have a sample(t) -> Reference method, got {type(task).__name__}")


class VehicleTasks:
    """Mixin of :class:`~hexa_gym.vector.TiltedHexarotorVectorEnv`: tasks, references and starts (module doc).

    ``tasks`` lists each vehicle's current task; ``task_sampler`` is the sampler or None.
    """

    task_sampler: TaskSampler | None

    def _init_tasks(self, task: Trajectory | None, duration: float, initial_state: Any, sampler: Any) -> None:
        if sampler is not None:
            if not callable(sampler):
                raise TypeError(f"task_sampler must be callable as task_sampler(rng), got {type(sampler).__name__}")
            if task is not None:
                raise ValueError("give task or task_sampler, not both (the sampler draws each vehicle's task)")
            if initial_state != "air":
                raise ValueError("with task_sampler, each vehicle's initial_state comes from the sampler; omit it")
        self.task_sampler = sampler
        self._set_task(task, duration, initial_state)
        self.tasks: list[Trajectory] = [self.task] * self.num_envs
        self._refs = np.zeros((self.num_envs, 18))  # per-vehicle tasks: each vehicle's latest reference
        self._const_after_s = np.zeros(self.num_envs)  # per-vehicle tasks: the reference is constant from then on

    def _set_task(self, task: Trajectory | None, duration: float, initial_state: Any) -> None:
        task = Hover((0.0, 0.0, 1.0)) if task is None else task
        _check_task(task, "task")
        if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
            raise ValueError(f"duration must be a finite number of seconds > 0, got {duration!r}")
        start.check_spec(initial_state)
        self.task, self.duration, self.initial_state = task, float(duration), initial_state
        if self.task_sampler is None:
            self.tasks = [task] * self.num_envs
        self._max_steps = int(round(self.duration * self.control_hz))
        self._ref_cache: dict[int, Array] = {}

    def _draw_task(self, i: int) -> start.InitialState:
        """Vehicle ``i``'s new task from the sampler (and its reference at t = 0); return its start."""
        task, spec = self.task_sampler(self.np_randoms[i])
        _check_task(task, "task_sampler's task")
        start.check_spec(spec)
        ref = task.sample(0.0)
        self.tasks[i] = task
        self._refs[i] = reference_vector(ref, 0.0)
        end = 0.0 if isinstance(task, Hover) else getattr(task, "end_time", None)
        self._const_after_s[i] = math.inf if end is None else float(end)
        return start.resolve(spec, ref, float(self._hover_speed[i]), self.params.n_rotors, self.params.omega_max)

    def _place_at_start(self, ids: NDArray[np.intp]) -> None:
        """Put the vehicles ``ids`` at the start of a new episode (drawing their tasks first, with a sampler)."""
        ref = self.task.sample(0.0)
        n, s = self.params.n_rotors, self._state
        starts: dict[float, start.InitialState] = {}
        pos, eul, vel, rates = (np.empty((3, len(ids))) for _ in range(4))
        speeds = np.empty((n, len(ids)))
        for j, i in enumerate(ids.tolist()):
            if self.task_sampler is not None:
                init = self._draw_task(i)
            else:
                hover = float(self._hover_speed[i])
                init = starts.get(hover)
                if init is None:
                    init = starts[hover] = start.resolve(self.initial_state, ref, hover, n, self.params.omega_max)
            p, e = init.position, init.euler
            if self.init_noise[0] > 0:
                p = p + self.np_randoms[i].uniform(-1, 1, 3) * self.init_noise[0]
            if self.init_noise[1] > 0:
                e = e + self.np_randoms[i].uniform(-1, 1, 3) * self.init_noise[1]
            pos[:, j], eul[:, j], vel[:, j], rates[:, j], speeds[:, j] = (
                p, e, init.velocity, init.euler_rates, init.rotor_speeds,
            )  # fmt: skip
        s.position[:, ids], s.velocity[:, ids] = pos, vel
        s.quaternion[:, ids] = quaternion_from_euler(*eul)
        s.rotation = None
        s.omega_body[:, ids] = body_rates_from_euler_rates(eul[0], eul[1], *rates)
        s.rotor_speeds[:, ids] = speeds
        s.thrusts[:, ids] = self._model.gain[:, ids] * speeds * speeds
        self._command[:, ids] = speeds
        self._took_off[ids] = pos[2] > start.GROUND_CLEARANCE + 0.1

    def _reference(self) -> Array:
        """The reference (18,) shared by every vehicle, or (N, 18) where vehicles differ, at each one's time."""
        if self.task_sampler is not None:
            t = self._steps * self.control_dt
            for i in np.flatnonzero(t <= self._const_after_s + self.control_dt).tolist():
                self._refs[i] = reference_vector(self.tasks[i].sample(float(t[i])), float(t[i]))
            return self._refs
        steps = self._steps
        k0 = int(steps[0])
        uniq = [k0] if (steps == k0).all() else np.unique(steps).tolist()
        cache = self._ref_cache
        if len(cache) > 100_000:
            cache.clear()
        for k in uniq:
            if k not in cache:
                ref = self.task.sample(k * self.control_dt)
                r18 = np.concatenate([ref.pose, ref.velocity, ref.acceleration]).astype(np.float64)
                if r18.shape != (18,):
                    raise ValueError(f"the task's Reference must hold three (6,) arrays, got {ref!r}")
                cache[k] = r18
        if len(uniq) == 1:
            return cache[k0]
        return np.stack([cache[k] for k in steps.tolist()])
