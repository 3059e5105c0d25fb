"""Shared machinery of the vector disturbance wrappers: source names, per-vehicle random streams, reset hooks.

Random streams follow the single-env wrappers (:mod:`hexa_gym.wrappers.base`): nothing draws from the env's
generators. A vector wrapper named ``source`` holds one generator per vehicle; ``reset(seed=s)`` re-derives
vehicle ``i``'s from ``stream_seed(s + i, source)`` (a list of seeds: ``stream_seed(seeds[i], source)``, None
keeps that vehicle's stream), and a reset without a seed, or an autoreset inside ``step``, continues it (a
vehicle never seeded draws fresh entropy). Vehicle ``i`` therefore draws exactly what the single-env twin
draws on a single env reset with ``seed=s + i`` and then reset without a seed after each episode, and adding
or removing another wrapper leaves these draws bit-identical. A wrapper's default ``source`` is its twin's
(``DrydenWind``, ``SensorNoise``...); two of one kind are numbered inside out (``DrydenWind#2``) as there.

What a wrapper applied is reported in ``info["disturbance"]`` in Gymnasium's vector-info convention: exactly
what ``gymnasium.vector.SyncVectorEnv`` makes of the single-env twins' ``info["disturbance"]``
(:mod:`hexa_gym.wrappers.base`). Every entry holds one row per vehicle and comes with a ``_key`` bool mask of
shape (N,) that marks the vehicles reporting it (all of them after a step; after a ``reset`` with a
``reset_mask``, those reset), nested dicts included:

``info["disturbance"]["force_world"]`` (N, 3), N, and ``["torque_body"]`` (N, 3), N m
    the summed external force (world) and torque (body) the stacked disturbance wrappers set for the step;
``info["disturbance"]["sources"][source]``
    each wrapper's own ``force_world`` and ``torque_body`` (N, 3) plus its twin's detail, batched (Dryden:
    ``wind_world``, ``gust_uvw`` (N, 3); sensor noise: ``noise`` (N, 12), ``measurement_age_s`` (N,); ...).

A vehicle that a step autoresets reports what its twin reports on ``reset`` (zero wrench, the new draw), as
``SyncVectorEnv`` does; ``info["_disturbance"]`` masks the whole entry.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import VectorEnv, VectorWrapper
from numpy.typing import ArrayLike, NDArray

from hexa_gym.protocol import find_protocol, model_wrench_setter
from hexa_gym.wrappers.base import stream_seed, unique_source

Array = NDArray[np.float64]


def _with_masks(entries: dict[str, Any], mask: NDArray[np.bool_]) -> dict[str, Any]:
    """``entries`` with a ``_key`` mask beside every key, recursively (Gymnasium's vector-info convention)."""
    out: dict[str, Any] = {}
    for key, value in entries.items():
        out[key] = _with_masks(value, mask) if isinstance(value, dict) else value
        out[f"_{key}"] = mask
    return out


def add_vector_disturbance_info(
    info: dict[str, Any], source: str, mask: NDArray[np.bool_], force_world: Array, torque_body: Array, **detail: Any
) -> dict[str, Any]:
    """A copy of ``info`` with one vector wrapper's report added to ``info["disturbance"]`` (see the module doc).

    ``mask`` (N,) marks the vehicles reporting; ``force_world`` and ``torque_body`` (N, 3) are its wrench (zero
    rows where it set none); ``detail``: its per-vehicle entries, a leading axis of N (or dicts of them).
    """
    old = info.get("disturbance", {})
    sources = dict(old.get("sources", {}))
    sources.update(_with_masks({source: {"force_world": force_world, "torque_body": torque_body, **detail}}, mask))
    new = dict(old)
    new["force_world"] = old.get("force_world", 0.0) + force_world
    new["torque_body"] = old.get("torque_body", 0.0) + torque_body
    new["sources"] = sources
    reporting = old.get("_sources", False) | mask
    new["_force_world"] = new["_torque_body"] = new["_sources"] = reporting
    out = dict(info)
    out["disturbance"], out["_disturbance"] = new, reporting
    return out


class VectorDisturbance(VectorWrapper):
    """Base of the vector disturbance wrappers (see the module doc for names and streams).

    Subclasses set ``twin`` (the single-env wrapper's name, the default ``source``) and ``requires`` (the
    members of the batched protocol they use, :data:`~hexa_gym.protocol.BATCHED_PROTOCOL_MEMBERS`, found on
    the first layer of the wrapper chain that has them all: ``self.base``), and override :meth:`on_reset`
    (called with the ids of the vehicles that the last ``reset`` or ``step`` reset, read from
    ``base.just_reset``; Gymnasium 1.x's next-step autoreset resets vehicles inside ``step``) and
    :meth:`apply` (called before every inner ``step``). :meth:`rng` is vehicle ``i``'s generator;
    :attr:`pending` marks the vehicles whose next step is an autoreset (their episode just ended).

    Reporting: a wrapper sets its wrench with :meth:`set_wrench`, which remembers it for ``info`` (the rows
    of a vehicle that resets read zero, as the engine zeroes them); :meth:`detail` returns the batched detail
    for ``info`` (none by default); a wrapper that changes observations overrides :meth:`on_observation`.
    """

    twin: str = "VectorDisturbance"
    requires: tuple[str, ...] = ("num_envs", "just_reset")

    def __init__(self, env: VectorEnv, source: str | None = None) -> None:
        if not isinstance(env, VectorEnv):
            raise TypeError(
                f"{type(self).__name__}: env must be a gymnasium.vector.VectorEnv, got {type(env).__name__}"
            )
        super().__init__(env)
        if source is not None and not (isinstance(source, str) and source):
            raise ValueError(f"source must be a non-empty string, got {source!r}")
        members = tuple(dict.fromkeys(("num_envs", "just_reset") + tuple(self.requires)))
        self.base = find_protocol(env, members, type(self).__name__)
        self.source = unique_source(env, source or self.twin)
        n = int(self.base.num_envs)
        # per vehicle: its generator, or what makes it on first use (a seed, or None: fresh entropy), so that a
        # wrapper that never draws (a schedule) never builds its N generators
        self._rngs: list[np.random.Generator | int | None] = [None] * n
        self.pending = np.zeros(n, dtype=bool)
        self._force = np.zeros((n, 3))
        self._torque = np.zeros((n, 3))

    def rng(self, i: int) -> np.random.Generator:
        """Vehicle ``i``'s own generator for this wrapper."""
        g = self._rngs[i]
        if not isinstance(g, np.random.Generator):
            g = self._rngs[i] = np.random.default_rng(stream_seed(g, self.source))
        return g

    def _seed_streams(self, seed: int | list[int | None] | None, ids: NDArray[np.intp]) -> NDArray[np.intp]:
        """Re-derive the streams of the vehicles ``ids`` that ``seed`` seeds; return those vehicles."""
        if seed is None:
            return ids[:0]
        n = len(self._rngs)
        seeds = [seed + i for i in range(n)] if isinstance(seed, int | np.integer) else list(seed)
        reseeded = [i for i in ids.tolist() if seeds[i] is not None]
        for i in reseeded:
            self._rngs[i] = int(seeds[i])
        return np.array(reseeded, dtype=np.intp)

    def set_wrench(self, force_world: Array, torque_body: Array | None = None) -> None:
        """Set this wrapper's external wrench, (N, 3) N (world) and N m (body), and remember it for ``info``
        (the env checks it)."""
        self._set(self.base.set_external_wrench, force_world, torque_body)

    def set_model_wrench(self, force_world: Array, torque_body: Array | None = None) -> None:
        """:meth:`set_wrench` for a wrench that a disturbance model of :mod:`hexa_gym.disturbances` computed from
        its checked arguments (finite float64 (N, 3) arrays): an env that offers ``set_checked_external_wrench``
        (hexa_gym's, and a :class:`VectorSubset` over it) takes it without checking it again at every step."""
        self._set(model_wrench_setter(self.base), force_world, torque_body)

    def _set(self, setter: Any, force_world: Array, torque_body: Array | None) -> None:
        self._force = force_world
        self._torque = np.zeros_like(force_world) if torque_body is None else torque_body
        setter(self.source, self._force, self._torque)

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        """Hook: the vehicles ``ids`` were just reset (their params, effectiveness and wrenches restored)."""

    def apply(self) -> None:
        """Hook: change the world before the inner ``step``."""

    def detail(self) -> dict[str, Any]:
        """Hook: this wrapper's per-vehicle entries for ``info["disturbance"]["sources"][source]`` (fresh arrays)."""
        return {}

    def on_observation(self, obs: Any, ids: NDArray[np.intp], stepped: bool) -> Any:
        """Hook: the observation this wrapper returns (``ids``: the vehicles just reset; ``stepped``: after a step)."""
        return obs

    def _report(self, info: dict[str, Any], ids: NDArray[np.intp], stepped: bool) -> dict[str, Any]:
        if len(ids):  # the engine zeroed the wrench rows of the vehicles it reset
            self._force = self._force.copy()
            self._torque = self._torque.copy()
            self._force[ids] = 0.0
            self._torque[ids] = 0.0
        if stepped:
            mask = np.ones(len(self.pending), dtype=bool)
        else:
            mask = np.zeros(len(self.pending), dtype=bool)
            mask[ids] = True
        return add_vector_disturbance_info(
            info, self.source, mask, self._force.copy(), self._torque.copy(), **self.detail()
        )

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        ids = np.flatnonzero(self.base.just_reset)
        self._seed_streams(seed, ids)
        self.pending[ids] = False  # as the engine: a reset clears the pending autoresets of the vehicles it resets
        self.on_reset(ids)
        obs = self.on_observation(obs, ids, stepped=False)
        return obs, self._report(info, ids, stepped=False)

    def step(self, actions: ArrayLike):
        self.apply()
        obs, reward, terminated, truncated, info = self.env.step(actions)
        ids = np.flatnonzero(self.base.just_reset)
        if len(ids):
            self.on_reset(ids)
        self.pending = np.asarray(terminated | truncated, dtype=bool)
        obs = self.on_observation(obs, ids, stepped=True)
        return obs, reward, terminated, truncated, self._report(info, ids, stepped=True)


class VectorModelWrapper(VectorDisturbance):
    """The shell of a wrench disturbance of :mod:`hexa_gym.disturbances` on n vehicles: the twin of
    :class:`~hexa_gym.wrappers.base.ModelWrapper`. It holds the batched state (``model.init(self.rng, n)``),
    re-initialises the vehicles each reset resets (``model.reset(state, ids)``), and before every step calls
    ``model.step(state, sim_time, true_state)`` and sets the wrench."""

    def __init__(self, env: VectorEnv, model: Any, source: str | None = None) -> None:
        self.model = model
        self.twin = model.name
        self.requires = ("sim_time", "set_external_wrench") + (("true_state",) if model.uses_state else ())
        super().__init__(env, source)
        self.state = model.init(self.rng, len(self.pending))
        self._detail: dict[str, Any] = {}
        self._quiet = getattr(model, "quiet", None)  # a schedule's test for a zero wrench on every vehicle
        self._zero_set = False  # whether the wrench set last is a quiet step's zeros

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        self.state = self.model.reset(self.state, ids)

    def times(self) -> Array:
        """The vehicles' times for ``model.step``, s (N,)."""
        return np.asarray(self.base.sim_time, dtype=float)

    def read_state(self) -> Any:
        """What ``model.step`` is given of the true states when the model reads them: ``base.true_state``."""
        return self.base.true_state

    def apply(self) -> None:
        t = self.times()
        quiet = self._quiet is not None and self._quiet(t)
        if quiet and self._zero_set:  # a schedule off on every vehicle, its zeros set already: they stand
            return  # (most steps of a case; about 20 to 8 us on 4 vehicles)
        true_state = self.read_state() if self.model.uses_state else None
        self.state, force, torque, self._detail = self.model.step(self.state, t, true_state)
        self.set_model_wrench(force, torque)
        self._zero_set = quiet

    def detail(self) -> dict[str, Any]:
        return self._detail
