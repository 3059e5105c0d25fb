"""Shared machinery of the vector disturbance wrappers: source names, per-vehicle random streams, reset hooks.

Random streams follow the single-env wrappers (:mod:`hexa_gym.wrappers.base`): nothing draws from the env's
generators. A vector wrapper named ``source`` holds one generator per vehicle; ``reset(seed=s)`` re-derives
vehicle ``i``'s from ``stream_seed(s + i, source)`` (a list of seeds: ``stream_seed(seeds[i], source)``, None
keeps that vehicle's stream), and a reset without a seed, or an autoreset inside ``step``, continues it (a
vehicle never seeded draws fresh entropy). Vehicle ``i`` therefore draws exactly what the single-env twin
draws on a single env reset with ``seed=s + i`` and then reset without a seed after each episode, and adding
or removing another wrapper leaves these draws bit-identical. A wrapper's default ``source`` is its twin's
(``DrydenWind``, ``SensorNoise``...); two of one kind are numbered inside out (``DrydenWind#2``) as there.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from gymnasium.vector import VectorEnv, VectorWrapper
from numpy.typing import ArrayLike, NDArray

from hexa_gym.wrappers.base import stream_seed, unique_source
from hexa_gym.wrappers.schedules import as_wrench

Array = NDArray[np.float64]


def per_vehicle_time(fn: Callable[[float], Any], times: Array) -> tuple[Array, Array]:
    """``fn(t)`` (a force (3,), a wrench (6,) or ``(force, torque)``) at every vehicle's time, as (N, 3) arrays.

    ``fn`` is called once per distinct time (all vehicles share it unless autoreset desynchronised them).
    """
    uniq, inverse = np.unique(times, return_inverse=True)
    forces = np.empty((len(uniq), 3))
    torques = np.empty((len(uniq), 3))
    for j, t in enumerate(uniq.tolist()):
        forces[j], torques[j] = as_wrench(fn(t))
    return forces[inverse], torques[inverse]


class VectorDisturbance(VectorWrapper):
    """Base of the vector disturbance wrappers (see the module doc for names and streams).

    Subclasses set ``twin`` (the single-env wrapper's name, the default ``source``) and override
    :meth:`on_reset` (called with the ids of the vehicles that the last ``reset`` or ``step`` reset, read from
    ``env.unwrapped.just_reset``; Gymnasium 1.x's next-step autoreset resets vehicles inside ``step``) and
    :meth:`apply` (called before every inner ``step``). :meth:`rng` is vehicle ``i``'s generator;
    :attr:`pending` marks the vehicles whose next step is an autoreset (their episode just ended).
    """

    twin: str = "VectorDisturbance"

    def __init__(self, env: VectorEnv, source: str | None = None) -> None:
        if not isinstance(env, VectorEnv):
            raise TypeError(
                f"{type(self).__name__}: env must be a gymnasium.vector.VectorEnv, got {type(env).__name__}"
            )
        super().__init__(env)
        if source is not None and not (isinstance(source, str) and source):
            raise ValueError(f"source must be a non-empty string, got {source!r}")
        self.source = unique_source(env, source or self.twin)
        n = self.env.unwrapped.num_envs
        self._rngs: list[np.random.Generator | None] = [None] * n
        self.pending = np.zeros(n, dtype=bool)

    def rng(self, i: int) -> np.random.Generator:
        """Vehicle ``i``'s own generator for this wrapper."""
        g = self._rngs[i]
        if g is None:
            g = self._rngs[i] = np.random.default_rng(stream_seed(None, self.source))
        return g

    def _seed_streams(self, seed: int | list[int | None] | None, ids: NDArray[np.intp]) -> NDArray[np.intp]:
        """Re-derive the streams of the vehicles ``ids`` that ``seed`` seeds; return those vehicles."""
        if seed is None:
            return ids[:0]
        n = len(self._rngs)
        seeds = [seed + i for i in range(n)] if isinstance(seed, int | np.integer) else list(seed)
        reseeded = [i for i in ids.tolist() if seeds[i] is not None]
        for i in reseeded:
            self._rngs[i] = np.random.default_rng(stream_seed(int(seeds[i]), self.source))
        return np.array(reseeded, dtype=np.intp)

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        """Hook: the vehicles ``ids`` were just reset (their params, effectiveness and wrenches restored)."""

    def apply(self) -> None:
        """Hook: change the world before the inner ``step``."""

    def _just_reset(self) -> NDArray[np.intp]:
        return np.flatnonzero(self.env.unwrapped.just_reset)

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        ids = self._just_reset()
        self._seed_streams(seed, ids)
        self.pending[:] = False  # a reset clears every pending autoreset of the engine
        self.on_reset(ids)
        return obs, info

    def step(self, actions: ArrayLike):
        self.apply()
        obs, reward, terminated, truncated, info = self.env.step(actions)
        ids = self._just_reset()
        if len(ids):
            self.on_reset(ids)
        self.pending = np.asarray(terminated | truncated, dtype=bool)
        return obs, reward, terminated, truncated, info
