"""What a comparison runs: plug-in policies and scenarios from your own modules, and the TOML study file.

A *plug-in spec* names an object in a module: ``NAME=module:factory``. The module is imported from the
working directory (added to ``sys.path``; a study file's own folder too) or from an installed package:

* a policy plug-in's ``factory(env)`` (or ``factory(env, observer_on_after_s)``) returns an object with the
  stable-baselines3 ``predict`` signature; it is registered with
  :func:`~hexa_gym.evaluation.registry.register_policy` under ``NAME`` (its description is the first line of the
  factory's docstring, its control rate the factory's ``control_hz`` attribute if it has one, else 250 Hz);
* a scenario plug-in's ``factory()`` returns a :class:`~hexa_gym.evaluation.scenario.Scenario` (or the name is a
  ``Scenario`` itself); it is registered with :func:`~hexa_gym.evaluation.scenarios.register_scenario`.

A study file holds what ``compare.py`` would be told on its command line::

    # study.toml
    scenarios = ["paper_smc_comparison", "gusty=my_cases:gusty_hover"]
    policies = ["adrc", "pd", "mypd=my_controllers:make_pd"]
    seeds = [0, 1]
    engine = "pybullet"        # or "vector"
    out = "runs/mypd"
    workers = 2
    time_scale = 0.5           # or quick = true

A policy may also be an inline table, ``{name = "mypd", factory = "my_controllers:make_pd", control_hz = 500,
description = "my PD"}``. :data:`STUDY_KEYS` lists the keys; any other key is refused naming it. Relative
paths (``out``) are relative to the working directory, as on the command line.
"""

from __future__ import annotations

import importlib
import inspect
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from hexa_gym.evaluation.registry import POLICIES, register_policy
from hexa_gym.evaluation.scenario import Scenario
from hexa_gym.evaluation.scenarios import register_scenario
from hexa_gym.model.params import DEFAULT_CONTROL_HZ

__all__ = [
    "POLICY_TABLE_KEYS",
    "STUDY_KEYS",
    "import_target",
    "load_study",
    "policy_from_spec",
    "resolve_policies",
    "resolve_scenarios",
    "scenario_from_spec",
    "split_spec",
]

STUDY_KEYS: dict[str, str] = {
    "scenarios": "list of scenario names or NAME=module:factory plug-ins",
    "policies": "list of policy names, NAME=module:factory plug-ins or {name, factory, control_hz, description} tables",
    "seeds": "list of integers >= 0 (default: each scenario's own)",
    "engine": "'pybullet' (default) or 'vector'",
    "engine_reference": "with engine 'vector': the PyBullet sweep folder the Engines table compares with",
    "out": "output folder (default runs/<date-time>/)",
    "workers": "processes (integer >= 1)",
    "time_scale": "number in [0.05, 1]",
    "quick": "true: time_scale 0.2",
    "backend": "'processes' or 'ray'",
    "address": "HOST:PORT of a Ray cluster",
    "progress": "true/false: the progress bar",
}
"""The keys of a study file, with what each holds."""

POLICY_TABLE_KEYS = ("name", "factory", "control_hz", "description")
"""The keys of a policy's inline table in a study file."""


def split_spec(spec: str, what: str) -> tuple[str, str] | None:
    """``(NAME, "module:attr")`` for a plug-in spec ``NAME=module:attr``, ``None`` for a plain name;
    ``ValueError`` naming ``what`` (e.g. ``--policy``) for a malformed one."""
    if not isinstance(spec, str):
        raise ValueError(f"{what} must be a name or NAME=module:factory, got {spec!r}")
    if "=" not in spec:
        return None
    name, _, target = (part.strip() for part in spec.partition("="))
    module, _, attr = target.partition(":")
    if not name.isidentifier() or not module or not attr:
        raise ValueError(f"{what} {spec!r}: expected NAME=module:factory (NAME a Python identifier)")
    return name, target


def _import_paths(extra: Sequence[Path] = ()) -> None:
    """Put the working directory (and ``extra`` folders) on ``sys.path``, so a user's own file imports."""
    for folder in [Path(os.getcwd()), *extra]:
        folder = str(Path(folder).absolute())
        if folder not in sys.path:
            sys.path.insert(0, folder)


def import_target(target: str, what: str, search: Sequence[Path] = ()) -> Any:
    """The object ``attr`` of ``module`` for ``target = "module:attr"`` (``attr`` may be dotted).

    The module is imported from the working directory, the ``search`` folders or an installed package. Any
    failure is a ``ValueError`` of one line naming ``what`` and the target.
    """
    module_name, _, attr = target.partition(":")
    if not module_name or not attr:
        raise ValueError(f"{what} {target!r}: expected module:factory")
    _import_paths(search)
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:  # ImportError, or the user's module failing at import
        raise ValueError(
            f"{what} {target!r}: cannot import module {module_name!r}: {type(exc).__name__}: {exc}"
        ) from None
    obj: Any = module
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ValueError(f"{what} {target!r}: module {module_name!r} has no attribute {attr!r}") from None
    return obj


def _first_line(obj: Any) -> str:
    doc = inspect.getdoc(obj) or ""
    return doc.strip().splitlines()[0] if doc.strip() else ""


def policy_from_spec(
    name: str,
    target: str,
    *,
    control_hz: int | None = None,
    description: str | None = None,
    what: str = "--policy",
    search: Sequence[Path] = (),
) -> str:
    """Register the policy plug-in ``name`` whose factory is ``target`` (``module:factory``); returns ``name``.

    A plug-in given again (a rerun in a notebook) replaces the earlier one; a built-in policy's name, a target that
    does not import or one that is not callable is a ``ValueError``.
    """
    factory = import_target(target, what, search)
    if not callable(factory):
        raise ValueError(
            f"{what} {name}={target}: {target!r} is a {type(factory).__name__}, not a factory (env -> policy)"
        )
    hz = control_hz if control_hz is not None else getattr(factory, "control_hz", DEFAULT_CONTROL_HZ)
    desc = description if description is not None else (_first_line(factory) or f"{target} (plug-in)")
    if name in POLICIES and _is_built_in(POLICIES[name].factory):
        raise ValueError(f"{what} {name}={target}: {name!r} is a built-in policy; choose another name")
    try:
        register_policy(name, factory, description=desc, control_hz=hz, replace=True)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{what} {name}={target}: {exc}") from None
    return name


def scenario_from_spec(name: str, target: str, *, what: str = "--scenario", search: Sequence[Path] = ()) -> str:
    """Register the scenario plug-in ``name`` from ``target`` (``module:factory``, ``factory() -> Scenario``, or
    ``module:SCENARIO``); returns ``name``. Any failure is a one-line ``ValueError`` naming ``what``."""
    obj = import_target(target, what, search)
    if not isinstance(obj, Scenario) and not callable(obj):
        raise ValueError(f"{what} {name}={target}: {target!r} is a {type(obj).__name__}, not a Scenario or a factory")
    try:
        made = obj if isinstance(obj, Scenario) else obj()
    except Exception as exc:
        raise ValueError(f"{what} {name}={target}: the factory raised {type(exc).__name__}: {exc}") from None
    if not isinstance(made, Scenario):
        raise ValueError(
            f"{what} {name}={target}: the factory returned {type(made).__name__}, not a hexa_gym.evaluation.Scenario"
        )
    try:
        register_scenario(name, made, replace=True)  # a built-in name is still refused
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{what} {name}={target}: {exc}") from None
    return name


def _is_built_in(factory: Callable[..., Any]) -> bool:
    """Whether a registered factory is hexa_gym's own (a plug-in spec never replaces those)."""
    return str(getattr(factory, "__module__", "")).startswith("hexa_gym.")


def resolve_policies(items: Sequence[Any], what: str = "--policy", search: Sequence[Path] = ()) -> list[str]:
    """Names for ``items``: each a registered name, a ``NAME=module:factory`` plug-in (registered now) or, from a
    study file, a table ``{name, factory, control_hz, description}``. Unknown names are left for the caller."""
    names = []
    for item in items:
        if isinstance(item, dict):
            unknown = sorted(set(item) - set(POLICY_TABLE_KEYS))
            if unknown:
                raise ValueError(
                    f"{what} table {item!r}: unknown key {', '.join(map(repr, unknown))}; "
                    f"allowed: {', '.join(POLICY_TABLE_KEYS)}"
                )
            if not isinstance(item.get("name"), str) or not isinstance(item.get("factory"), str):
                raise ValueError(f'{what} table {item!r}: needs name = "..." and factory = "module:factory"')
            names.append(
                policy_from_spec(
                    item["name"], item["factory"], control_hz=item.get("control_hz"),
                    description=item.get("description"), what=what, search=search,
                )
            )  # fmt: skip
            continue
        parsed = split_spec(item, what)
        names.append(item.strip() if parsed is None else policy_from_spec(*parsed, what=what, search=search))
    return names


def resolve_scenarios(items: Sequence[Any], what: str = "--scenario", search: Sequence[Path] = ()) -> list[str]:
    """Names for ``items``: each a registered name or a ``NAME=module:factory`` plug-in (registered now)."""
    names = []
    for item in items:
        parsed = split_spec(item, what)
        names.append(item.strip() if parsed is None else scenario_from_spec(*parsed, what=what, search=search))
    return names


def _toml_loads(text: str) -> dict[str, Any]:
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover - Python 3.10
        import tomli as tomllib
    return tomllib.loads(text)


_TYPES: dict[str, tuple[type, ...]] = {
    "scenarios": (list,),
    "policies": (list,),
    "seeds": (list,),
    "engine": (str,),
    "engine_reference": (str,),
    "out": (str,),
    "workers": (int,),
    "time_scale": (int, float),
    "quick": (bool,),
    "backend": (str,),
    "address": (str,),
    "progress": (bool,),
}


def load_study(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The settings of the study file at ``path``, checked: only :data:`STUDY_KEYS`, each of its type.

    Plug-in specs are left as given (:func:`resolve_policies` registers them; the study file's folder is then
    searched for their modules too, under the key ``"search"``). ``ValueError`` of one line for a missing or
    unreadable file, bad TOML, an unknown key (naming it and the allowed ones) or a value of the wrong type.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ValueError(f"--study {str(path)!r}: cannot read it: {exc.strerror or exc}") from None
    try:
        doc = _toml_loads(text)
    except Exception as exc:  # tomllib.TOMLDecodeError
        raise ValueError(f"--study {str(path)!r} is not valid TOML: {exc}") from None
    unknown = [k for k in doc if k not in STUDY_KEYS]
    if unknown:
        raise ValueError(
            f"--study {str(path)!r}: unknown key {', '.join(map(repr, unknown))}; allowed keys: {', '.join(STUDY_KEYS)}"
        )
    for key, value in doc.items():
        types = _TYPES[key]
        if isinstance(value, bool) and bool not in types or not isinstance(value, types):
            raise ValueError(f"--study {str(path)!r}: {key} must be a {STUDY_KEYS[key]}, got {value!r}")
    for key in ("scenarios", "seeds"):
        item_type = int if key == "seeds" else str
        for v in doc.get(key, []):
            if isinstance(v, bool) or not isinstance(v, item_type):
                raise ValueError(f"--study {str(path)!r}: {key} must be a {STUDY_KEYS[key]}, got {v!r}")
    for v in doc.get("policies", []):
        if not isinstance(v, (str, dict)):
            raise ValueError(f"--study {str(path)!r}: policies must be a {STUDY_KEYS['policies']}, got {v!r}")
    doc["search"] = [path.absolute().parent]
    return doc
