"""One vector disturbance on some vehicles of a batch only: :class:`VectorSubset`.

A batch that flies different cases (a sweep: one vehicle per scenario x seed) needs each disturbance on the
vehicles of its cases and on no other. ``VectorSubset(env, make, env_ids)`` builds the disturbance ``make(view)``
on a *view* of the vehicles ``env_ids``: a stand-in env of ``len(env_ids)`` vehicles whose batched protocol
members (:data:`~hexa_gym.protocol.BATCHED_PROTOCOL_MEMBERS`, plus ``true_velocity``, ``control_dt`` and
``observation_layout`` where the env has them) read and write those vehicles' rows of the env below. The
wrapper then drives the disturbance's hooks (:class:`~hexa_gym.wrappers.vector.base.VectorDisturbance`:
``apply`` before each step, ``on_reset`` for the vehicles a reset or an autoreset reset, ``on_observation`` on
their rows) and leaves every other vehicle as the env left it.

Vehicle ``j`` of the view (vehicle ``env_ids[j]`` of the env) draws from the disturbance's stream seeded with
the seed of vehicle ``env_ids[j]`` (``reset(seed=s)``: ``s + env_ids[j]``; a list: its entry), so it draws what
the single-env twin draws on a single env reset with that seed. The disturbance keeps its twin's ``source``
name for its streams and in ``info["disturbance"]["sources"]`` (two subsets with one name report into one
entry, each on its own rows); on the env its wrench is set under :attr:`VectorSubset.source`, unique in the
chain, so subsets never overwrite each other's wrench.

Example
-------
>>> from hexa_gym.vector import TiltedHexarotorVectorEnv
>>> from hexa_gym.wrappers.vector import VectorSubset, VectorWindShear
>>> env = VectorSubset(TiltedHexarotorVectorEnv(4), lambda e: VectorWindShear(e, start=0.0), [1, 3])
>>> obs, info = env.reset(seed=0)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from gymnasium.vector import VectorEnv, VectorWrapper
from gymnasium.vector.utils import batch_space
from numpy.typing import ArrayLike, NDArray

from hexa_gym.protocol import (
    State,
    declared,
    find_protocol,
    has_member,
    protocol_chain,
    vehicle_params,
)
from hexa_gym.task.episodes import reset_seeds, vehicle_ids
from hexa_gym.wrappers.base import unique_source
from hexa_gym.wrappers.vector.base import Array, VectorDisturbance, add_vector_disturbance_info

_NO_ROWS = np.zeros(0, dtype=np.intp)
_NO_ROWS.flags.writeable = False
_OPTIONAL = ("true_velocity", "control_dt", "observation_layout")
"""Members the view offers only where the env below has them (wrappers check for them statically)."""


class _SubsetParams:
    """The ``true_params`` of the view: ``params(j)`` is vehicle ``ids[j]``'s params of the env below."""

    def __init__(self, params: Any, ids: NDArray[np.intp]) -> None:
        self._params, self._ids = params, ids
        self.num_envs = len(ids)

    def params(self, j: int) -> Any:
        return vehicle_params(self._params, int(self._ids[j]))

    def __len__(self) -> int:
        return self.num_envs

    def __getitem__(self, j: int) -> Any:
        return self.params(j)


class _SubsetView(VectorEnv):
    """The vehicles ``ids`` of ``env`` as an env of ``len(ids)`` vehicles, for the protocol members only.

    It is never stepped or reset itself (:class:`VectorSubset` drives the disturbance built on it).
    """

    def __init__(self, env: VectorEnv, ids: NDArray[np.intp], source: str) -> None:
        self._env, self._ids, self._source = env, ids, source
        self._base = find_protocol(env, ("num_envs", "just_reset"), "VectorSubset")
        self._n_all = int(self._base.num_envs)
        self._layers: dict[str, Any] = {}
        self.num_envs = len(ids)
        self.single_observation_space = env.single_observation_space
        self.single_action_space = env.single_action_space
        self.observation_space = batch_space(env.single_observation_space, self.num_envs)
        self.action_space = batch_space(env.single_action_space, self.num_envs)
        self.metadata = dict(getattr(env, "metadata", {}))
        self.render_mode = None
        for name in _OPTIONAL:  # instance attributes, so that has_member sees them exactly where the env has them
            value = declared(env, name)
            if value is not None and name != "true_velocity":
                setattr(self, name, value)
        self._velocity_layer = next(
            (layer for layer in protocol_chain(env) if has_member(layer, "true_velocity")), None
        )

    def _layer(self, member: str) -> Any:
        """The first layer of the env below with ``member`` (looked up once)."""
        layer = self._layers.get(member)
        if layer is None:
            layer = self._layers[member] = find_protocol(self._env, (member,), "VectorSubset")
        return layer

    def step(self, actions: Any) -> Any:
        raise RuntimeError("a VectorSubset view is not stepped itself: step the VectorSubset wrapper")

    def reset(self, *, seed: Any = None, options: Any = None) -> Any:
        raise RuntimeError("a VectorSubset view is not reset itself: reset the VectorSubset wrapper")

    # ------------------------------------------------------------------ the batched protocol, on the subset
    @property
    def just_reset(self) -> NDArray[np.bool_]:
        return np.asarray(self._base.just_reset, dtype=bool)[self._ids]

    def reset_rows(self) -> NDArray[np.intp]:
        """The subset's vehicles that the last call reset, as indices into the subset (most steps: none)."""
        flags = np.asarray(self._base.just_reset, dtype=bool)
        return np.flatnonzero(flags[self._ids]) if flags.any() else _NO_ROWS

    @property
    def sim_time(self) -> Array:
        return np.asarray(self._layer("sim_time").sim_time, dtype=float)[self._ids]

    def _rows(self, value: ArrayLike, name: str) -> Array:
        """``value`` ((3,) or (k, 3)) as (N, 3) rows of the env below, zero outside the subset."""
        v = np.asarray(value, dtype=float)
        if v.shape not in ((3,), (self.num_envs, 3)):
            raise ValueError(f"{name} must have shape (3,) or ({self.num_envs}, 3), got {v.shape}")
        return self._spread(v)

    def set_external_wrench(
        self, source: str, force_world: ArrayLike = (0, 0, 0), torque_body: ArrayLike = (0, 0, 0)
    ) -> None:
        if not isinstance(source, str):
            raise TypeError(f"source must be a string, got {source!r}")
        layer = self._layer("set_external_wrench")
        layer.set_external_wrench(
            f"{self._source}:{source}",
            self._rows(force_world, f"force_world of {source!r}"),
            self._rows(torque_body, f"torque_body of {source!r}"),
        )

    def set_checked_external_wrench(self, source: str, force_world: Array, torque_body: Array) -> None:
        """:meth:`set_external_wrench` for a model's wrench ((k, 3) float64 rows of the subset, finite)."""
        layer = self._layer("set_external_wrench")
        name = f"{self._source}:{source}"
        checked = getattr(layer, "set_checked_external_wrench", None)
        if checked is not None:  # a hexa_gym engine (or a view over one) takes the subset's rows and their ids
            checked(name, force_world, torque_body, env_ids=self._ids)
        else:
            layer.set_external_wrench(name, self._spread(force_world), self._spread(torque_body))

    def _spread(self, rows: Array) -> Array:
        """Rows of the subset ((3,) or (k, 3)) as (N, 3) rows of the env below, zero outside the subset."""
        out = np.zeros((self._n_all, 3))
        out[self._ids] = rows
        return out

    @property
    def true_state(self) -> State:
        s = self._layer("true_state").true_state
        ids = self._ids
        return State(
            position=s.position[ids],
            euler=s.euler[ids],
            velocity=s.velocity[ids],
            euler_rates=s.euler_rates[ids],
            angular_velocity_body=s.angular_velocity_body[ids],
            rotation=s.rotation[ids],
        )

    @property
    def true_params(self) -> _SubsetParams:
        return _SubsetParams(self._layer("true_params").true_params, self._ids)

    def set_true_params(self, params: Any, env_ids: ArrayLike | None = None) -> None:
        local = vehicle_ids(env_ids, self.num_envs)
        if (
            hasattr(params, "select")
            and getattr(params, "num_envs", None) == self.num_envs
            and len(local) < self.num_envs
        ):
            params = params.select(local)  # a batch of the whole subset: keep the rows of the chosen vehicles
        self._layer("set_true_params").set_true_params(params, env_ids=self._ids[local])

    @property
    def rotor_effectiveness(self) -> Array:
        return np.asarray(self._layer("rotor_effectiveness").rotor_effectiveness, dtype=float)[self._ids]

    def set_rotor_effectiveness(self, values: ArrayLike, env_ids: ArrayLike | None = None) -> None:
        local = vehicle_ids(env_ids, self.num_envs)
        self._layer("set_rotor_effectiveness").set_rotor_effectiveness(values, env_ids=self._ids[local])


class _SubsetViewWithVelocity(_SubsetView):
    """A view over an env that offers ``true_velocity`` (read instead of the whole ``true_state``)."""

    @property
    def true_velocity(self) -> Array:
        return np.asarray(self._velocity_layer.true_velocity, dtype=float)[self._ids]


def _expand(value: Any, ids: NDArray[np.intp], n: int) -> Any:
    """A per-vehicle entry of ``len(ids)`` rows as ``n`` rows (zeros, or None for objects, elsewhere)."""
    if isinstance(value, dict):
        return {k: _expand(v, ids, n) for k, v in value.items()}
    v = np.asarray(value)
    if v.ndim == 0 or v.shape[0] != len(ids):
        return value
    out = np.zeros((n,) + v.shape[1:], dtype=v.dtype) if v.dtype != object else np.full((n,) + v.shape[1:], None)
    out[ids] = v
    return out


def _merge(old: Any, new: Any, rows: NDArray[np.bool_]) -> Any:
    """``new`` on ``rows``, ``old`` elsewhere (nested dicts of per-vehicle arrays); ``_key`` masks are or-ed."""
    if isinstance(new, dict) and isinstance(old, dict):
        out = dict(old)
        for k, v in new.items():
            if k.startswith("_") and k in old:
                out[k] = np.asarray(old[k], dtype=bool) | np.asarray(v, dtype=bool)
            else:
                out[k] = _merge(old[k], v, rows) if k in old else v
        return out
    o, v = np.asarray(old), np.asarray(new)
    if o.shape != v.shape or o.ndim == 0:
        return new
    out = o.copy()
    out[rows] = v[rows]
    return out


class VectorSubset(VectorWrapper):
    """Run the vector disturbance ``make(view)`` on the vehicles ``env_ids`` of ``env`` only (see the module doc).

    Parameters
    ----------
    env:
        A batched env (or a chain of vector wrappers over one) with the members the disturbance needs.
    make:
        ``make(view) -> VectorDisturbance`` built directly on the view, e.g.
        ``lambda e: VectorDrydenWind(e, w20=7.7)``.
    env_ids:
        The vehicles it acts on: integer indices or an (N,) bool mask (at least one vehicle).
    report:
        Whether to add the disturbance's report to ``info["disturbance"]`` (False saves its cost where nobody
        reads it).

    Attributes
    ----------
    disturbance:
        The disturbance built on the view (its ``source`` is its twin's name).
    env_ids:
        The vehicles, (k,) indices into the batch.
    source:
        The name its wrench is set under on the env: ``"<disturbance source>@subset"``, numbered if taken.
    paused:
        Set it True to stop the disturbance where nobody reads its vehicles any more (a sweep whose runs on
        them have ended): ``step`` then steps the env below and nothing else (the wrench last set stays on
        those vehicles, their observations pass unchanged). False by default.
    """

    def __init__(
        self,
        env: VectorEnv,
        make: Callable[[VectorEnv], VectorDisturbance],
        env_ids: ArrayLike,
        report: bool = True,
    ) -> None:
        if not isinstance(env, VectorEnv):
            raise TypeError(f"VectorSubset: env must be a gymnasium.vector.VectorEnv, got {type(env).__name__}")
        if not callable(make):
            raise TypeError(f"make must be callable as make(env) -> a vector disturbance, got {type(make).__name__}")
        super().__init__(env)
        base = find_protocol(env, ("num_envs", "just_reset"), "VectorSubset")
        self.env_ids = vehicle_ids(env_ids, int(base.num_envs))
        if len(self.env_ids) == 0:
            raise ValueError("env_ids must select at least one vehicle")
        self.source = unique_source(env, "subset")
        has_velocity = any(has_member(layer, "true_velocity") for layer in protocol_chain(env))
        view_cls = _SubsetViewWithVelocity if has_velocity else _SubsetView
        self.view = view_cls(env, self.env_ids, self.source)
        self.disturbance = make(self.view)
        if not isinstance(self.disturbance, VectorDisturbance) or self.disturbance.env is not self.view:
            raise TypeError(
                "make must return a vector disturbance (VectorDisturbance) built directly on the env it is given, "
                f"got {type(self.disturbance).__name__}"
            )
        self.source = unique_source(env, f"{self.disturbance.source}@subset")
        self.view._source = self.source
        self.report = bool(report)
        self._changes_obs = type(self.disturbance).on_observation is not VectorDisturbance.on_observation
        self._n_all = int(base.num_envs)
        self.paused = False

    def _observe(self, obs: Any, local: NDArray[np.intp], stepped: bool) -> Any:
        if not self._changes_obs:
            return obs
        out = np.array(obs, dtype=np.float64)
        out[self.env_ids] = self.disturbance.on_observation(out[self.env_ids], local, stepped)
        return out

    def _report(self, info: dict[str, Any], local: NDArray[np.intp], stepped: bool) -> dict[str, Any]:
        if not self.report:
            return info
        d, ids, n = self.disturbance, self.env_ids, self._n_all
        sub = d._report({}, local, stepped)["disturbance"]["sources"]  # the disturbance's own entry, k rows
        entry = {k: v for k, v in sub[d.source].items() if not k.startswith("_")}
        rows = np.zeros(n, dtype=bool)
        rows[ids[local] if not stepped else ids] = True
        force, torque = _expand(entry.pop("force_world"), ids, n), _expand(entry.pop("torque_body"), ids, n)
        detail = _expand(entry, ids, n)
        old_entry = info.get("disturbance", {}).get("sources", {}).get(d.source)
        out = add_vector_disturbance_info(info, d.source, rows, force, torque, **detail)
        if old_entry is not None:  # another subset with this name: keep its rows
            sources = dict(out["disturbance"]["sources"])
            sources[d.source] = _merge(old_entry, sources[d.source], rows)
            out["disturbance"] = {**out["disturbance"], "sources": sources}
        return out

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        d = self.disturbance
        local = self.view.reset_rows()
        seeds = reset_seeds(seed, self._n_all)
        d._seed_streams(None if seeds is None else [seeds[i] for i in self.env_ids.tolist()], local)
        d.pending[local] = False
        d.on_reset(local)
        return self._observe(obs, local, stepped=False), self._report(info, local, stepped=False)

    def step(self, actions: ArrayLike):
        if self.paused:
            return self.env.step(actions)
        d = self.disturbance
        d.apply()
        obs, reward, terminated, truncated, info = self.env.step(actions)
        local = self.view.reset_rows()
        if len(local):
            d.on_reset(local)
        d.pending = np.asarray(terminated | truncated, dtype=bool)[self.env_ids]
        return self._observe(obs, local, stepped=True), reward, terminated, truncated, self._report(info, local, True)
