"""How the vector engine's sweep groups a batch: its wrapper layers and its policy groups.

The vehicles of a batch are the jobs of one control rate (vehicle ``i`` is job ``i``); :func:`plan_layers` turns the
scenarios' wrappers into batched layers, each on the vehicles that have it, and :func:`plan_groups`,
:func:`merge_groups` and :func:`stack_groups` decide which vehicles share one batched policy (built by
:func:`build_group` on a single env, as the PyBullet engine builds it). :mod:`hexa_gym.evaluation.vector_batch`
flies the result.
"""

from __future__ import annotations

import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from hexa_gym.evaluation.policies import PHYSICS_HZ, describe_policy
from hexa_gym.evaluation.registry import POLICIES, PerVehiclePolicy
from hexa_gym.evaluation.runner import Job, make_env
from hexa_gym.evaluation.scenario import Scenario


@dataclass
class Layer:
    """One batched wrapper of a batch: the twin, its arguments and source name, and the vehicles it acts on."""

    factory: Callable[..., Any]
    kwargs: dict[str, Any]
    source: str
    vehicles: list[int] = field(default_factory=list)


def _layer_key(factory: Callable[..., Any], kwargs: dict[str, Any], source: str) -> tuple[Any, str, str]:
    return (factory, repr(sorted(kwargs.items())), source)


def _scenario_layers(scenario: Scenario) -> list[tuple[Callable[..., Any], dict[str, Any], str]]:
    """``(twin, kwargs, source)`` of each wrapper of ``scenario``, innermost first; ``source`` is the name the
    wrapper gets in the scenario's own chain (its twin's name, numbered ``#2``... for repeats, as
    :func:`~hexa_gym.wrappers.base.unique_source` numbers them), which seeds its random streams."""
    out = []
    taken: list[str] = []
    for factory, spec in zip(scenario.vector_factories(), scenario.wrappers):
        wanted = spec.kwargs.get("source") or _twin_name(factory)
        name, k = wanted, 2
        while name in taken:
            name, k = f"{wanted}#{k}", k + 1
        taken.append(name)
        kwargs = {key: v for key, v in spec.kwargs.items() if key != "source"}
        out.append((factory, kwargs, name))
    return out


def _twin_name(factory: Callable[..., Any]) -> str:
    """The default ``source`` of a batched wrapper: its ``twin`` (the single-env wrapper's name)."""
    twin = getattr(factory, "twin", None)
    if isinstance(twin, str) and twin != "VectorDisturbance":
        return twin
    name = getattr(factory, "__name__", "wrapper")
    return name[len("Vector") :] if name.startswith("Vector") else name


def plan_layers(scenarios: list[Scenario]) -> list[Layer]:
    """The batched wrappers of a batch whose vehicle ``i`` flies ``scenarios[i]``, innermost first.

    Equal wrappers (same twin, arguments and source name) of different scenarios become one layer on all their
    vehicles. The order keeps every scenario's own order (a topological sort of the scenarios' stacks, ties in
    order of first appearance); ``ValueError`` if two scenarios stack the same wrappers in opposite orders.
    """
    layers: dict[tuple[Any, str, str], Layer] = {}
    after: dict[tuple[Any, str, str], set[tuple[Any, str, str]]] = {}
    for i, scenario in enumerate(scenarios):
        previous = None
        for factory, kwargs, source in _scenario_layers(scenario):
            key = _layer_key(factory, kwargs, source)
            layer = layers.setdefault(key, Layer(factory, kwargs, source))
            layer.vehicles.append(i)
            after.setdefault(key, set())
            if previous is not None:
                after[key].add(previous)
            previous = key
    ordered: list[tuple[Any, str, str]] = []
    pending = list(layers)
    while pending:
        ready = next((k for k in pending if after[k] <= set(ordered)), None)
        if ready is None:
            names = ", ".join(layers[k].source for k in pending)
            raise ValueError(
                f"the scenarios stack the wrappers {names} in different orders: run them in separate sweeps"
            )
        ordered.append(ready)
        pending.remove(ready)
    return [layers[k] for k in ordered]


def _sensing_key(scenario: Scenario) -> str:
    """What a policy factory may read of the sensing in the scenario's chain: the outermost ``SensorNoise``."""
    from hexa_gym.wrappers import SensorNoise

    specs = [w for w in scenario.wrappers if w.factory is SensorNoise]
    return repr(sorted(specs[-1].kwargs.items())) if specs else ""


@dataclass
class Group:
    """Vehicles of one batch that share one batched policy."""

    policy_name: str
    scenario: Scenario
    observer_on_after_s: float
    vehicles: list[int] = field(default_factory=list)
    policy: Any = None
    config: dict[str, Any] = field(default_factory=dict)
    error: str | None = None


def plan_groups(jobs: list[Job]) -> list[Group]:
    """The policy groups of a batch (vehicle ``i`` is ``jobs[i]``): one per policy, sensing and observer time."""
    groups: dict[tuple[str, str, float], Group] = {}
    for i, job in enumerate(jobs):
        scenario = job.scenario_spec
        key = (job.policy, _sensing_key(scenario), float(scenario.observer_on_after_s))
        group = groups.setdefault(key, Group(job.policy, scenario, float(scenario.observer_on_after_s)))
        group.vehicles.append(i)
    return list(groups.values())


def build_group(group: Group, control_hz: int) -> None:
    """Build the group's batched policy on a single env of its first scenario (as the PyBullet engine does)."""
    spec = POLICIES[group.policy_name]
    group.config = {"control_hz": spec.control_hz, "physics_hz": PHYSICS_HZ}
    env = None
    try:
        env, _ = make_env(group.scenario, control_hz)
        group.policy = spec.build_batch(env, len(group.vehicles), group.observer_on_after_s)
        first = group.policy.policies[0] if isinstance(group.policy, PerVehiclePolicy) else group.policy
        group.config["policy"] = describe_policy(first)
    except Exception as exc:  # PolicyUnavailable included: recorded for each of its runs, as on PyBullet
        group.error = f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=4)}"
    finally:
        if env is not None:
            env.close()


def merge_groups(groups: list[Group]) -> list[Group]:
    """``groups`` with those of one policy whose built policies describe themselves alike merged into one.

    Alike: the same class and the same :func:`~hexa_gym.evaluation.policies.describe_policy` (rate, gains,
    observer settings and the time it switches on, sensing tuning), where that description says more than the
    class; policies called per vehicle are never merged. PD is the same whatever the sensing, so its vehicles
    share one batched policy; the ADRCs tuned for two sensors do not.
    """
    merged: list[Group] = []
    for g in groups:
        said = g.config.get("policy", {})
        twin = None
        if len(said) > 1 and not isinstance(g.policy, PerVehiclePolicy):
            twin = next(
                (m for m in merged if m.policy_name == g.policy_name and type(m.policy) is type(g.policy)
                 and m.config.get("policy") == said),
                None,
            )  # fmt: skip
        if twin is None:
            merged.append(g)
        else:
            twin.vehicles = twin.vehicles + g.vehicles
    return merged


def stack_groups(groups: list[Group]) -> list[Group]:
    """``groups`` with those of one policy whose classical policies can fly as one joined into one group whose
    policy holds each vehicle's own gains (:meth:`ClassicalPolicy.stack
    <hexa_gym.controllers.base.ClassicalPolicy.stack>`), so that a step is one ``predict`` call per policy;
    groups that cannot be stacked (another class, per-vehicle calls, other nominal params) stay as they are."""
    from hexa_gym.controllers.base import ClassicalPolicy

    out: list[Group] = []
    joined: dict[tuple[str, type], list[Group]] = {}
    for g in groups:
        if isinstance(g.policy, ClassicalPolicy) and g.policy.stacked_from is None:
            joined.setdefault((g.policy_name, type(g.policy)), []).append(g)
        else:
            out.append(g)
    for (_, cls), members in joined.items():
        if len(members) == 1:
            out.append(members[0])
            continue
        try:
            policy = cls.stack([g.policy for g in members for _ in g.vehicles])
        except ValueError:  # they do not share what a stacked policy needs: each group keeps its own call
            out.extend(members)
            continue
        first = members[0]
        vehicles = [i for g in members for i in g.vehicles]
        out.append(Group(first.policy_name, first.scenario, first.observer_on_after_s, vehicles, policy, first.config))
    return out


def regroup(group: Group, local: dict[int, int]) -> Group:
    """``group`` with its vehicles renumbered to the batch that flies (the failed groups left out)."""
    return Group(
        group.policy_name, group.scenario, group.observer_on_after_s, [local[i] for i in group.vehicles],
        group.policy, group.config, group.error,
    )  # fmt: skip
