"""Per-vehicle tasks for the vector engine: every vehicle flies its own reference, drawn at its reset or fixed.

:class:`PerVehicleTaskVectorEnv` is :class:`~hexa_gym.vector.TiltedHexarotorVectorEnv` with its public
``task_sampler`` hook made the required second argument (``PerVehicleTaskVectorEnv(N, sampler)`` is
``TiltedHexarotorVectorEnv(N, task_sampler=sampler)``); see :mod:`hexa_gym.task.episodes` for the rules.

:class:`FixedTaskVectorEnv` gives vehicle ``i`` the ``i``-th of a list of tasks and starts at each of its resets
(a sweep of different cases in one batch: :mod:`hexa_gym.evaluation.vector_sweep`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hexa_gym.task import initial_state as start
from hexa_gym.task.episodes import TaskSampler
from hexa_gym.task.trajectories import Trajectory, sample_times
from hexa_gym.validation import reference_vector
from hexa_gym.vector.env import Array, TiltedHexarotorVectorEnv

__all__ = ["FixedTaskVectorEnv", "PerVehicleTaskVectorEnv", "TaskSampler"]

REFERENCE_BLOCK = 256
"""Control steps of a task's reference sampled at once by :class:`FixedTaskVectorEnv`."""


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


class _HeldBlocks:
    """The block of sampled references each distinct task holds (:meth:`FixedTaskVectorEnv._task_block`), side by
    side, so that a step whose vehicles all read rows of them is one gather for every task (the per-task reads cost
    more than the rest of the step's reference). ``rows[k, j]`` is task ``k``'s reference at step ``k0[k] + j``
    for ``j < length[k]`` (0: none held); ``usable[k]`` is the index of its first non-finite row, or ``length[k]``."""

    def __init__(self, n_tasks: int) -> None:
        self.rows = np.zeros((n_tasks, REFERENCE_BLOCK, 18))
        self.k0 = np.zeros(n_tasks, dtype=np.int64)
        self.length = np.zeros(n_tasks, dtype=np.int64)
        self.usable = np.zeros(n_tasks, dtype=np.int64)

    def hold(self, k: int, k0: int, block: Array) -> None:
        """Task ``k`` now holds ``block`` (at most :data:`REFERENCE_BLOCK` rows), its references from step ``k0``."""
        finite = np.isfinite(block).all(axis=1)
        self.rows[k, : len(block)] = block
        self.k0[k], self.length[k] = k0, len(block)
        self.usable[k] = len(block) if finite.all() else int(np.argmin(finite))


class FixedTaskVectorEnv(TiltedHexarotorVectorEnv):
    """N vehicles, vehicle ``i`` flying ``tasks[i]`` from ``initial_states[i]`` at every one of its resets.

    Parameters
    ----------
    tasks:
        One :class:`~hexa_gym.task.trajectories.Trajectory` per vehicle (the same object may serve several).
    initial_states:
        One ``initial_state`` spec of the single env per vehicle (``"air"``, ``"ground"`` or a dict), or one
        spec for all (default ``"ground"``).
    duration:
        Episode length in s, the same for every vehicle (a vehicle whose case is shorter is simply not
        read past its own end).
    **kwargs:
        Those of :class:`TiltedHexarotorVectorEnv` except ``num_envs``, ``task``, ``initial_state`` and
        ``task_sampler``.

    Each task and start gets the single env's checks (:func:`hexa_gym.task.initial_state.check_episode`: a
    finite reference at t = 0, a start above the ground and inside ``bounds``), so a case that the single
    env rejects is rejected here, naming the vehicle. Vehicles that share a task object (and their time)
    share one ``sample`` per step.

    Attributes
    ----------
    idle:
        (N,) bool, False at first: set vehicle ``i``'s entry True when nobody reads it any more (a sweep whose
        run on it has ended); its reference is then no longer sampled (its observation keeps the last one) and
        it still flies. It stays as set, resets included.
    """

    def __init__(
        self,
        tasks: Sequence[Trajectory],
        initial_states: str | dict[str, Any] | Sequence[str | dict[str, Any]] = "ground",
        duration: float = 10.0,
        **kwargs: Any,
    ) -> None:
        for key in ("num_envs", "task", "initial_state", "task_sampler"):
            if key in kwargs:
                raise ValueError(f"FixedTaskVectorEnv takes each vehicle's task from tasks; do not pass {key}")
        if isinstance(tasks, str) or not isinstance(tasks, Sequence) or len(tasks) == 0:
            raise TypeError(f"tasks must be a non-empty sequence of trajectories, got {type(tasks).__name__}")
        n = len(tasks)
        if isinstance(initial_states, str | dict):
            initial_states = [initial_states] * n
        if isinstance(initial_states, str) or not isinstance(initial_states, Sequence) or len(initial_states) != n:
            raise ValueError(
                f"initial_states must be one spec or a sequence of {n} (one per task), got {initial_states!r:.200}"
            )
        self._fixed = list(zip(tasks, initial_states))
        self._task_groups: Any = None  # (the tasks' ids, the distinct tasks, each vehicle's index, their held blocks)
        self.idle = np.zeros(n, dtype=bool)
        super().__init__(n, duration=duration, task_sampler=self._vehicle_task, **kwargs)
        for i, (task, spec) in enumerate(self._fixed):
            try:
                start.check_episode(task, duration, spec, self.params, self._bounds_l)
            except (TypeError, ValueError) as exc:
                raise type(exc)(f"vehicle {i}: {exc}") from None

    def _by_task(self) -> tuple[list[Trajectory], NDArray[np.intp], _HeldBlocks]:
        """The distinct tasks, each vehicle's index among them (N,), and their held blocks (rebuilt, with no block
        held, when a vehicle's task changes)."""
        key = tuple(map(id, self.tasks))
        if self._task_groups is None or self._task_groups[0] != key:
            index: dict[int, int] = {}  # id(task) -> its index among the distinct tasks, in order of first use
            distinct: list[Trajectory] = []
            for task in self.tasks:
                if id(task) not in index:
                    index[id(task)] = len(distinct)
                    distinct.append(task)
            task_of = np.array([index[id(task)] for task in self.tasks], dtype=np.intp)
            self._task_groups = key, distinct, task_of, _HeldBlocks(len(distinct))
        return self._task_groups[1], self._task_groups[2], self._task_groups[3]

    def _vehicle_task(self, rng: np.random.Generator) -> tuple[Trajectory, str | dict[str, Any]]:
        """The task sampler: the env calls it with vehicle ``i``'s own generator ``np_randoms[i]``."""
        i = next(i for i, g in enumerate(self.np_randoms) if g is rng)
        return self._fixed[i]

    def _reference(self) -> Array:
        """Each vehicle's reference (N, 18) at its own time, read from its task's block of sampled steps."""
        steps = self._state.steps
        t = steps * self.control_dt
        live = (t <= self._const_after_s + self.control_dt) & ~self.idle  # the others keep their last reference
        tasks, task_of, held = self._by_task()
        rows = np.flatnonzero(live)
        if len(rows) == 0:
            return self._refs
        of_rows = task_of[rows]
        at = steps[rows] - held.k0[of_rows]  # each vehicle's row in the block its task holds
        if at.min() >= 0 and (at < held.usable[of_rows]).all():  # the usual step: every row is held and finite
            self._refs[rows] = held.rows[of_rows, at]
            return self._refs
        for k in np.unique(of_rows).tolist():  # only the tasks with a vehicle to sample (most hold a set point)
            mine = rows[of_rows == k]
            self._refs[mine] = self._task_block(tasks[k], steps[mine], held, k)
        return self._refs

    def _task_block(self, task: Trajectory, steps: NDArray[np.int64], held: _HeldBlocks, k: int) -> Array:
        """``task``'s references (len(steps), 18) at the control steps ``steps`` (``task`` is distinct task ``k``,
        whose block ``held`` keeps).

        A task with ``sample_many`` (the built-in kinds: one array call) is read from a block of up to
        :data:`REFERENCE_BLOCK` steps sampled at once, sampled again from the earliest step once a vehicle leaves
        it; any other task is sampled at each distinct step when a vehicle gets there (as the single env does,
        so its errors come at that step)."""
        if not callable(getattr(task, "sample_many", None)):
            uniq, inverse = np.unique(steps, return_inverse=True)
            return sample_times(task, uniq * self.control_dt)[inverse.reshape(-1)]
        lo, hi = int(steps.min()), int(steps.max())
        if lo < held.k0[k] or hi >= held.k0[k] + held.length[k]:
            if hi - lo >= REFERENCE_BLOCK:  # vehicles far apart on one task (autoresets): each at its own time
                return self._checked(task, sample_times(task, steps * self.control_dt), steps)
            end = min(lo + REFERENCE_BLOCK, self._max_steps + 1)  # hi - lo < REFERENCE_BLOCK: the block fits
            held.hold(k, lo, sample_times(task, np.arange(lo, max(end, hi + 1)) * self.control_dt))
        k0 = int(held.k0[k])
        refs = held.rows[k, steps - k0]
        return refs if hi < k0 + held.usable[k] else self._checked(task, refs, steps)

    def _checked(self, task: Trajectory, refs: Array, steps: NDArray[np.int64]) -> Array:
        """``refs`` if finite, else the single env's error for the first vehicle whose reference is not."""
        if not np.isfinite(refs.sum()):
            j = int(np.flatnonzero(~np.isfinite(refs).all(axis=1))[0])
            tj = float(steps[j] * self.control_dt)
            reference_vector(task.sample(tj), tj)  # raises, naming the entry
            raise ValueError(f"task.sample_many gave NaN or inf at t = {tj!r} s where task.sample did not")
        return refs
