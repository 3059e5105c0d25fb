"""Shared machinery of the disturbance wrappers.

Every disturbance wrapper talks to the env only through the members of :mod:`hexa_gym.protocol`
that it lists in ``requires`` (found on ``env.unwrapped`` or on any wrapper of the chain), so it
runs on ``TiltedHexarotor-v0`` and on any env of one's own that provides those few members.

Random streams
--------------
No wrapper draws from the env's ``np_random``. Each random wrapper owns a generator
(:attr:`DisturbanceMixin.rng`), re-derived at every ``reset(seed=s)`` from ``s`` and the
wrapper's ``source`` name (:func:`stream_seed`: a ``numpy.random.SeedSequence`` whose spawn
key is a hash of the name). Adding, removing or reordering other wrappers therefore leaves a
wrapper's draws bit-identical (two wrappers of one kind are told apart by their names,
``DrydenWind`` and ``DrydenWind#2``, numbered inside out); a ``reset()`` without a seed
continues the stream, and a first reset without any seed draws fresh entropy (as Gymnasium envs
do). A wrapper of one's own draws from ``self.rng`` in ``on_reset``/``apply``.

What a wrapper applied is reported in ``info["disturbance"]``:

``force_world`` (3,), N
    sum over every disturbance wrapper in the stack of the external force it set, world frame;
``torque_body`` (3,), N m
    the same for the external torque, body frame;
``sources`` dict
    per-wrapper detail, keyed by each wrapper's ``source`` name (its own ``force_world`` and
    ``torque_body``, plus wrapper-specific entries such as a gust velocity or a fault state).

An outer wrapper adds its contribution to what inner wrappers already put there, so stacked
wrappers sum rather than overwrite; with only hexa_gym wrappers setting external wrenches,
``info["disturbance"]["force_world"]`` equals the env's own summed external force.

Timing: a wrench wrapper evaluates its wrench at ``sim_time`` at the *start* of each control
step and holds it for that step (zero-order hold at the control rate).
"""

from __future__ import annotations

import functools
import hashlib
from collections.abc import Sequence
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike

from hexa_gym.disturbances.base import ZERO3, Array
from hexa_gym.protocol import PROTOCOL_MEMBERS, State, declared, find_protocol, model_wrench_setter


def airframe_mass(env: Any) -> Any:
    """The ``mass`` of the ``true_params`` found along the chain of ``env`` (kg; one per vehicle on a batched
    env), or None where no layer offers them (the defaults sized for hexa_gym's airframe are then kept)."""
    try:
        return getattr(declared(env, "true_params"), "mass", None)
    except (
        AttributeError,
        RuntimeError,
        TypeError,
        ValueError,
    ):  # a foreign env's property that cannot answer yet: nothing to scale from
        return None


def add_disturbance_info(
    info: dict[str, Any],
    source: str,
    force_world: ArrayLike = ZERO3,
    torque_body: ArrayLike = ZERO3,
    **detail: Any,
) -> dict[str, Any]:
    """Return ``info`` with one wrapper's contribution added to ``info["disturbance"]``.

    The result is a new top-level dict (the inner env's own dict is never changed, even when it returns the same
    dict at every step); the ``"disturbance"`` entry that an inner wrapper made for this step is added to in
    place.

    Parameters
    ----------
    info:
        The info dict returned by the inner env.
    source:
        The wrapper's source name (key in ``info["disturbance"]["sources"]``).
    force_world:
        External force this wrapper set for the step, N, world frame, shape (3,).
    torque_body:
        External torque this wrapper set for the step, N m, body frame, shape (3,).
    **detail:
        Wrapper-specific entries stored under ``sources[source]``.
    """
    force = ZERO3 if force_world is ZERO3 else np.asarray(force_world, dtype=float)
    torque = ZERO3 if torque_body is ZERO3 else np.asarray(torque_body, dtype=float)
    return report(info, source, force, torque, detail)  # which copies them


_FLOAT64 = np.dtype(np.float64)


def _fresh_sum(vector: Array) -> Array:
    """The first term of a step's summed force or torque, a new array (and 0.0 + -0.0 = 0.0, as a sum of every
    layer gives)."""
    return np.zeros(3) if vector is ZERO3 else ZERO3 + vector


def owned(vector: ArrayLike) -> Array:
    """A new float64 array of a force, a torque or any vector for ``info`` (Gymnasium wants new info data at every
    call)."""
    if vector is ZERO3:
        return np.zeros(3)
    if type(vector) is np.ndarray and vector.dtype is _FLOAT64:  # the usual case (any other dtype: np.array)
        return vector.copy()
    return np.array(vector, dtype=float)


def report(info: dict[str, Any], source: str, force: Array, torque: Array, detail: dict[str, Any]) -> dict[str, Any]:
    """:func:`add_disturbance_info` for the wrappers' own step: the entry holds new copies of ``force`` and
    ``torque`` (float64 (3,) arrays; :data:`ZERO3` marks a zero that the sums skip) and the items of ``detail``."""
    entry = {"force_world": owned(force), "torque_body": owned(torque), **detail}
    out = dict(info)
    made = out.get("disturbance")
    if made is None:  # a fresh sum
        out["disturbance"] = {
            "force_world": _fresh_sum(force),
            "torque_body": _fresh_sum(torque),
            "sources": {source: entry},
        }
    else:
        if force is not ZERO3:  # adding zeros changes no sum (but a -0.0 to 0.0)
            made["force_world"] = made["force_world"] + force
        if torque is not ZERO3:
            made["torque_body"] = made["torque_body"] + torque
        made["sources"][source] = entry
    return out


def unique_source(env: Any, wanted: str) -> str:
    """Return ``wanted``, or ``wanted#2``, ``wanted#3``... if an inner wrapper already uses it.

    ``env``: the env being wrapped, a ``gymnasium.Wrapper`` chain or a ``gymnasium.vector.VectorWrapper`` chain.
    """
    taken: set[str] = set()
    e: Any = env
    while isinstance(e, gym.Wrapper | gym.vector.VectorWrapper):
        name = vars(e).get("source")
        if isinstance(name, str):
            taken.add(name)
        e = e.env
    if wanted not in taken:
        return wanted
    k = 2
    while f"{wanted}#{k}" in taken:
        k += 1
    return f"{wanted}#{k}"


def check_env(env: Any, who: str) -> None:
    """``TypeError`` unless ``env`` is a ``gymnasium.Env`` (Gymnasium itself would only assert)."""
    if not isinstance(env, gym.Env):
        raise TypeError(f"{who}: env must be a gymnasium.Env, got {type(env).__name__}")


@functools.lru_cache(maxsize=1024)
def stream_key(source: str) -> tuple[int, ...]:
    """Spawn key of the random stream of the wrapper named ``source``: 4 words of its SHA-256."""
    digest = hashlib.sha256(source.encode("utf-8")).digest()
    return tuple(int.from_bytes(digest[i : i + 4], "little") for i in range(0, 16, 4))


def stream_seed(seed: int | None, source: str) -> np.random.SeedSequence:
    """The ``SeedSequence`` of wrapper ``source`` for ``reset(seed=seed)`` (``None``: fresh entropy)."""
    return np.random.SeedSequence(seed, spawn_key=stream_key(source))


class DisturbanceMixin:
    """Protocol check, source naming and the own random stream shared by all hexa_gym wrappers.

    Call :meth:`_init_disturbance` right after ``gym.Wrapper.__init__`` and
    :meth:`_seed_stream` with the ``seed`` of every ``reset``.

    ``requires`` lists the protocol members the wrapper uses (checked at construction, on the
    first layer of the wrapper chain that has them all; that layer is ``self.base``). A subclass
    that does not set it is checked for the whole protocol.
    """

    requires: tuple[str, ...] = PROTOCOL_MEMBERS
    source: str
    base: Any
    _rng: np.random.Generator | None = None

    def _init_disturbance(self, env: gym.Env, source: str | None, requires: Sequence[str] | None = None) -> None:
        if source is not None and not (isinstance(source, str) and source):
            raise ValueError(f"source must be a non-empty string, got {source!r}")
        members = tuple(self.requires if requires is None else requires)
        self.base = find_protocol(env, members, type(self).__name__)
        self.source = unique_source(env, source or type(self).__name__)
        self._rng = None

    @property
    def rng(self) -> np.random.Generator:
        """This wrapper's own generator (see the module doc: independent of every other wrapper)."""
        if self._rng is None:
            self._seed_stream(None)
        assert self._rng is not None
        return self._rng

    def _seed_stream(self, seed: int | None) -> None:
        """Re-derive :attr:`rng` from ``seed`` and ``self.source``; ``None`` keeps the current stream."""
        if seed is not None or self._rng is None:
            self._rng = np.random.default_rng(stream_seed(seed, self.source))


class DisturbanceWrapper(DisturbanceMixin, gym.Wrapper):
    """Base of wrappers that change the simulated world at the start of each control step.

    Subclasses override :meth:`apply` (called before every inner ``step``) and optionally
    :meth:`on_reset` (called after the inner ``reset``). ``apply`` returns the
    ``(force_world, torque_body)`` this wrapper set (zeros if it sets none) and a dict of
    detail for ``info["disturbance"]["sources"][self.source]``. A subclass that does not read
    the true state sets ``uses_state = False`` and is given ``None`` (saves an engine query); one that reads only
    part of it overrides :meth:`read_state`.
    Random draws come from :attr:`rng`; ``requires`` lists the protocol members used (default:
    all of them).
    """

    uses_state: bool = True

    def __init__(self, env: gym.Env, source: str | None = None, requires: Sequence[str] | None = None) -> None:
        check_env(env, type(self).__name__)
        gym.Wrapper.__init__(self, env)
        self._init_disturbance(env, source, requires)

    def on_reset(self) -> dict[str, Any]:
        """Hook run after the inner ``reset``; returns detail for the reset info."""
        return {}

    def apply(self, t: float, state: State | None) -> tuple[Array, Array, dict[str, Any]]:
        """Change the world for the step starting at time ``t`` (s); see the class docstring."""
        raise NotImplementedError

    def read_state(self) -> Any:
        """What :meth:`apply` is given of the true state when ``uses_state``: ``base.true_state``."""
        return self.base.true_state

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        self._seed_stream(seed)
        detail = self.on_reset()
        return obs, report(info, self.source, ZERO3, ZERO3, detail)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        base = self.base
        force, torque, detail = self.apply(float(base.sim_time), self.read_state() if self.uses_state else None)
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, report(info, self.source, force, torque, detail)


class WrenchWrapper(DisturbanceWrapper):
    """Base of wrappers that add an external force/torque through ``set_external_wrench``.

    Subclasses implement :meth:`wrench`; this class sets it under ``self.source`` before every
    inner step (zero-order hold at the control rate) and reports it in ``info``. It needs
    ``sim_time`` and ``set_external_wrench``, plus ``true_state`` when ``uses_state``. The wrench
    is checked once, where it enters the env (``set_external_wrench``).
    """

    requires = ("sim_time", "set_external_wrench", "true_state")

    def wrench(self, t: float, state: State | None) -> tuple[Array, Array]:
        """Return ``(force_world, torque_body)`` in (N, N m), shapes (3,), for time ``t`` in s."""
        raise NotImplementedError

    def wrench_detail(self) -> dict[str, Any]:
        """Extra entries for ``info`` about the latest wrench (none by default)."""
        return {}

    def apply(self, t: float, state: State | None) -> tuple[Array, Array, dict[str, Any]]:
        force, torque = self.wrench(t, state)
        self.base.set_external_wrench(self.source, force, torque)
        return force, torque, self.wrench_detail()


class ModelWrapper(WrenchWrapper):
    """The shell of a wrench disturbance of :mod:`hexa_gym.disturbances` on one env (n = 1).

    ``model`` is the disturbance's frozen dataclass (its arguments, checked); the shell keeps the episode's
    state, calls ``model.init(self.rng)`` after every reset and ``model.step(state, t, true_state)`` before
    every inner step, sets the wrench and reports the model's detail. It needs ``sim_time``,
    ``set_external_wrench`` and, when the model reads it, ``true_state``.
    """

    def __init__(self, env: gym.Env, model: Any, source: str | None = None) -> None:
        self.model = model
        self.uses_state = bool(model.uses_state)
        needs = ("sim_time", "set_external_wrench") + (("true_state",) if self.uses_state else ())
        DisturbanceWrapper.__init__(self, env, source, requires=needs)
        self._set_wrench = model_wrench_setter(self.base)
        self.state: Any = None
        self._ready = False  # True after the first reset
        self._detail: dict[str, Any] = {}

    def on_reset(self) -> dict[str, Any]:
        self.state = self.init_state()
        self._ready = True
        self._detail = self.reset_detail()
        return dict(self._detail)

    def init_state(self) -> Any:
        """The model's state of a fresh episode (after the inner reset): ``model.init(self.rng)``."""
        return self.model.init(self.rng)

    def reset_detail(self) -> dict[str, Any]:
        """What the model reports after a reset (its detail at t = 0 without a step: none by default)."""
        return {}

    def wrench(self, t: float, state: State | None) -> tuple[Array, Array]:
        if not self._ready:  # before the first reset: nothing (the env itself refuses the step)
            return ZERO3, ZERO3
        self.state, force, torque, self._detail = self.model.step(self.state, t, state)
        return force, torque

    def apply(self, t: float, state: State | None) -> tuple[Array, Array, dict[str, Any]]:
        force, torque = self.wrench(t, state)
        self._set_wrench(self.source, force, torque)
        return force, torque, self._detail
