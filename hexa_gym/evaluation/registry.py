"""The policy registry: every policy the evaluation can fly, by name, and the plug-ins that add to it.

A policy is registered with a *factory*: ``factory(env)`` (or ``factory(env, observer_on_after_s)`` when the
factory takes a second argument: the time in s after which a scenario switches disturbance observers on) returns an object with the stable-baselines3 ``predict`` signature. The evaluation looks
it up by name (:func:`get_policy`) and builds it for each run's env (:meth:`PolicySpec.build`).

Three routes fill the registry, the same for the built-in policies and for anyone's own:

* :func:`register_policy` from Python (a notebook, a script, a test);
* the ``hexa_gym.policies`` entry-point group: a pip-installed package declares, in its ``pyproject.toml``::

      [project.entry-points."hexa_gym.policies"]
      my_controllers = "my_package.hexa:register"

  where ``register()`` (no arguments) calls :func:`register_policy` for each of its policies. The group is loaded
  once, lazily, at the first lookup; hexa_gym's own RL policies come this way (``hexa_gym.rl.registration``), so
  ``hexa_gym.evaluation`` never imports ``hexa_gym.rl``;
* :mod:`hexa_gym.evaluation.policies`, which registers ADRC, SMC and PD when it is imported.

Example
-------
>>> import numpy as np
>>> from hexa_gym.evaluation.registry import POLICIES, get_policy, register_policy
>>> class Hover:
...     def predict(self, observation, state=None, episode_start=None, deterministic=True):
...         return np.full(6, 700.0), state
>>> spec = register_policy("doc_hover", lambda env: Hover(), description="constant speeds", control_hz=250)
>>> get_policy("doc_hover").control_hz
250
>>> del POLICIES["doc_hover"]
"""

from __future__ import annotations

import inspect
import logging
from collections.abc import Callable, Iterator, MutableMapping, Sequence
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any

import numpy as np

from hexa_gym.model.params import DEFAULT_CONTROL_HZ

__all__ = [
    "ENTRY_POINT_GROUP",
    "POLICIES",
    "PerVehiclePolicy",
    "PolicyRegistry",
    "PolicySpec",
    "PolicyUnavailable",
    "UnknownPolicyError",
    "check_available",
    "get_policy",
    "policy_names",
    "register_policy",
]

ENTRY_POINT_GROUP = "hexa_gym.policies"
"""The entry-point group whose hooks register policies: ``name = "package.module:register"``."""

logger = logging.getLogger(__name__)


class PolicyUnavailable(RuntimeError):
    """A policy that cannot be built here (e.g. no RL checkpoint); the sweep skips it."""


class UnknownPolicyError(KeyError, ValueError):
    """A policy name that is not registered. A ``ValueError`` (what a caller checks for) and a ``KeyError``
    (what a mapping raises), with a message that lists the registered names."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


def _takes_observer_on_after(factory: Callable[..., Any]) -> bool:
    """Whether ``factory(env, observer_on_after_s)`` binds (two positional arguments, or ``*args``)."""
    try:
        inspect.signature(factory).bind(None, 0.0)
    except TypeError:  # takes the env only (or a builtin without a signature)
        return False
    except ValueError:  # no signature to inspect
        return False
    return True


@dataclass(frozen=True)
class PolicySpec:
    """One registered policy: how to build it for an env.

    Attributes
    ----------
    name, description:
        Identifier and one line for reports.
    control_hz:
        Control rate of the env it runs in, Hz.
    factory:
        ``factory(env)`` or ``factory(env, observer_on_after_s)`` -> a policy with the SB3 ``predict`` signature.
    batched:
        Whether the policy's ``predict`` takes a batch of observations ``(n_envs, 30)``; when False,
        :meth:`build_batch` calls one copy per vehicle (:class:`PerVehiclePolicy`).
    available:
        ``available()`` -> ``None`` if the policy can be built here, else the reason it is skipped (one line).
    """

    name: str
    description: str
    control_hz: int
    factory: Callable[..., Any] = field(repr=False)
    batched: bool = False
    available: Callable[[], str | None] | None = field(default=None, repr=False, compare=False)

    def build(self, env: Any, observer_on_after_s: float = 0.0) -> Any:
        """The policy for ``env`` (its observer switched on after ``observer_on_after_s`` s, where the factory
        takes that second argument); ``TypeError`` naming the policy if the result has no ``predict``."""
        if _takes_observer_on_after(self.factory):
            policy = self.factory(env, observer_on_after_s)
        else:
            policy = self.factory(env)
        if not callable(getattr(policy, "predict", None)):
            raise TypeError(
                f"the factory of policy {self.name!r} returned {type(policy).__name__}, which has no "
                "predict(observation, state=None, episode_start=None, deterministic=True) method"
            )
        return policy

    def build_batch(self, env: Any, n: int, observer_on_after_s: float = 0.0) -> Any:
        """A policy for a batch of ``n`` vehicles like ``env``: the policy itself if it is :attr:`batched`,
        else ``n`` copies called one vehicle at a time (:class:`PerVehiclePolicy`)."""
        if self.batched:
            return self.build(env, observer_on_after_s)
        return PerVehiclePolicy([self.build(env, observer_on_after_s) for _ in range(int(n))])

    def check_available(self) -> str | None:
        """``None`` if this policy can be built here, else the reason (a visible skip message)."""
        return None if self.available is None else self.available()


class PerVehiclePolicy:
    """Runs single-observation policies on a batch: vehicle ``i``'s observation goes to ``policies[i]``.

    Each vehicle has its own copy, so a policy's internal state (an observer, an integral) stays per vehicle.
    ``predict`` takes observations of shape ``(n, ...)`` and returns the actions stacked, shape ``(n, ...)``;
    ``state`` is ``None`` or a sequence of one state per vehicle, returned the same way.
    """

    def __init__(self, policies: Sequence[Any]) -> None:
        if len(policies) < 1:
            raise ValueError(f"PerVehiclePolicy needs at least one policy, got {len(policies)}")
        for i, p in enumerate(policies):
            if not callable(getattr(p, "predict", None)):
                raise TypeError(f"policies[{i}] has no predict method: {type(p).__name__}")
        self.policies = list(policies)

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, Any]:
        obs = np.asarray(observation)
        n = len(self.policies)
        if obs.ndim < 2 or obs.shape[0] != n:
            raise ValueError(f"observation must have shape ({n}, ...) for {n} vehicles, got {obs.shape}")
        if episode_start is not None and not isinstance(episode_start, bool):
            starts = np.broadcast_to(np.asarray(episode_start, dtype=bool).reshape(-1), (n,))
        else:
            starts = None
        actions, states = [], []
        for i, policy in enumerate(self.policies):
            start = episode_start if starts is None else bool(starts[i])
            a, s = policy.predict(obs[i], None if state is None else state[i], start, deterministic)
            actions.append(np.asarray(a))
            states.append(s)
        return np.stack(actions), (None if state is None else states)

    def reset(self) -> None:
        """Reset every vehicle's policy that has a ``reset``."""
        for p in self.policies:
            if callable(getattr(p, "reset", None)):
                p.reset()


class PolicyRegistry(MutableMapping[str, PolicySpec]):
    """Name -> :class:`PolicySpec`, in registration order; the ``hexa_gym.policies`` entry points load at the
    first lookup. An unknown name raises :class:`UnknownPolicyError` (a ``ValueError``) listing the names."""

    def __init__(self, group: str = ENTRY_POINT_GROUP) -> None:
        self._specs: dict[str, PolicySpec] = {}
        self._group = group
        self._loaded = False
        self._loading = False

    def _load_entry_points(self) -> None:
        if self._loaded or self._loading:
            return
        self._loading = True
        try:
            for ep in sorted(metadata.entry_points(group=self._group), key=lambda e: e.name):
                try:
                    hook = ep.load()
                    hook()
                except Exception as exc:  # one broken plug-in must not hide the others
                    logger.warning(
                        "policy plug-in %r (%s) failed to register: %s: %s", ep.name, ep.value, type(exc).__name__, exc
                    )
        finally:
            self._loading = False
        self._loaded = True

    def __getitem__(self, name: str) -> PolicySpec:
        self._load_entry_points()
        try:
            return self._specs[name]
        except (KeyError, TypeError):
            known = ", ".join(self._specs) or "(none)"
            raise UnknownPolicyError(f"unknown policy {name!r}; registered: {known}") from None

    def __setitem__(self, name: str, spec: PolicySpec) -> None:
        if not isinstance(spec, PolicySpec) or spec.name != name:
            raise TypeError(f"POLICIES[{name!r}] must be a PolicySpec named {name!r}, got {spec!r}")
        self._specs[name] = spec

    def __delitem__(self, name: str) -> None:
        del self._specs[name]

    def __iter__(self) -> Iterator[str]:
        self._load_entry_points()
        return iter(list(self._specs))

    def __len__(self) -> int:
        self._load_entry_points()
        return len(self._specs)

    def __contains__(self, name: object) -> bool:
        self._load_entry_points()
        return name in self._specs

    def __repr__(self) -> str:
        return f"PolicyRegistry({', '.join(self)})"


POLICIES = PolicyRegistry()
"""Every registered policy by name (a mapping; :func:`register_policy` adds to it)."""


def _check_name(name: Any) -> str:
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(f"a policy name must be a Python identifier (letters, digits, _), got {name!r}")
    return name


def register_policy(
    name: str,
    factory: Callable[..., Any],
    *,
    description: str = "",
    control_hz: int = DEFAULT_CONTROL_HZ,
    batched: bool = False,
    available: Callable[[], str | None] | None = None,
    replace: bool = False,
) -> PolicySpec:
    """Add a policy to :data:`POLICIES` and return its :class:`PolicySpec`.

    Parameters
    ----------
    name:
        A Python identifier, unique unless ``replace``.
    factory:
        ``factory(env)``, or ``factory(env, observer_on_after_s)`` to be told when (s) a scenario switches
        observers on, returns a policy with the SB3 ``predict(observation, state, episode_start, deterministic)``.
    description:
        One line for the report.
    control_hz:
        Control rate in Hz of the env the policy runs in (an integer in [1, 100000]).
    batched:
        Whether ``predict`` takes a batch ``(n_envs, 30)``; if not, batched engines call one copy per vehicle.
    available:
        ``available()`` -> ``None`` or the reason the policy cannot be built here (a missing extra or file).
    replace:
        Replace an existing policy of that name instead of raising ``ValueError``.
    """
    _check_name(name)
    if not callable(factory):
        raise TypeError(f"factory of policy {name!r} must be callable (env -> policy), got {type(factory).__name__}")
    if not isinstance(description, str):
        raise TypeError(f"description of policy {name!r} must be a str, got {type(description).__name__}")
    if isinstance(control_hz, bool) or not isinstance(control_hz, (int, np.integer)) or not 1 <= control_hz <= 100_000:
        raise ValueError(f"control_hz of policy {name!r} must be an integer in [1, 100000] Hz, got {control_hz!r}")
    if not isinstance(batched, (bool, np.bool_)):
        raise TypeError(f"batched of policy {name!r} must be a bool, got {batched!r}")
    if available is not None and not callable(available):
        raise TypeError(f"available of policy {name!r} must be callable or None, got {type(available).__name__}")
    if not replace and name in POLICIES._specs:
        raise ValueError(f"policy {name!r} is already registered (pass replace=True to replace it)")
    spec = PolicySpec(name, description, int(control_hz), factory, bool(batched), available)
    POLICIES[name] = spec
    return spec


def get_policy(name: str) -> PolicySpec:
    """The :class:`PolicySpec` registered as ``name``; :class:`UnknownPolicyError` (a ``ValueError``) listing the
    registered names otherwise."""
    return POLICIES[name]


def policy_names() -> tuple[str, ...]:
    """The registered names, in registration order (entry points loaded)."""
    return tuple(POLICIES)


def check_available(name: str) -> str | None:
    """``None`` if policy ``name`` can be built here, else the reason (a visible skip message)."""
    return get_policy(name).check_available()
