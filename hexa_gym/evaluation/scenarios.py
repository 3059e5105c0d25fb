"""Every scenario of the evaluation, in report order, and :func:`get_scenario` by name.

==========================  ===================================================================
name                        set-up
==========================  ===================================================================
``paper_tracking``          take off, go to the start, one loop of eq. 40 at a flyable f_t
                            (picked with :meth:`Lemniscate.feasibility`, docs/paper-notes.md#e8), hover
``paper_tracking_stress``   the same at the paper's f_t = 0.5 Hz (41 m/s^2: saturates, docs/paper-notes.md#e8)
``paper_wind_shear``        take off to (1, 1, 2) m, eq. 41 (0.5 N square waves, 31-45 s)
``paper_wind_blow``         take off to (1, 1, 2) m, eq. 42 (0.5 N rotating, 22-32 s)
``paper_payload``           take off to 2 m with the observer out of the loop until 10 s,
                            then -5 N in z on 20-32 s
``paper_smc_comparison``    take off to (0, 0, 2) m with 10 deg yaw, 20 s
``realistic_tracking``      ``paper_tracking`` with RotorS-like odometry (``SensorNoise(preset="rotors")``)
``realistic_wind_shear``    ``paper_wind_shear`` with RotorS-like odometry
``realistic_wind_blow``     ``paper_wind_blow`` with RotorS-like odometry
``realistic_payload``       ``paper_payload`` with RotorS-like odometry
``dryden``                  hover at (1, 1, 2) m in light Dryden turbulence (15 kt at 20 ft)
``sensor_noise``            hover at (1, 1, 2) m, Gaussian noise on x1, x2 (SensorNoise defaults)
``model_mismatch``          hover at (1, 1, 2) m, true mass +20 %, true inertia +30 %
``motor_fault``             hover at (1, 1, 2) m, rotor 1 loses 30 % of its thrust at 10 s
``combined``                all four of the above at once
==========================  ===================================================================

Every flight starts on the ground (``initial_state="ground"``) and takes off along a minimum-jerk
set point, as in the paper. Where things are:

* what a scenario is, and the one rule that shortens it (:meth:`Scenario.scaled`):
  :mod:`hexa_gym.evaluation.scenario`;
* the paper's cases and their realistic-sensing twins: :mod:`hexa_gym.evaluation.paper_cases`
  (the tracking flight: :mod:`hexa_gym.evaluation.flight`);
* the harder cases: :mod:`hexa_gym.evaluation.harder_cases`;
* the paper's numbers and how ours are judged: :mod:`hexa_gym.evaluation.claims`.

The groups (:data:`PAPER_SCENARIOS`, :data:`REALISTIC_SCENARIOS`, :data:`HARDER_SCENARIOS`) come from
each scenario's :attr:`Scenario.group <hexa_gym.evaluation.scenario.Scenario.group>`.

Your own scenario: :func:`register_scenario` adds a :class:`Scenario` under a name, after the built-in ones
(:func:`scenario_names` lists them all; :data:`SCENARIO_NAMES` stays the built-in fifteen), and
``compare.py --scenario NAME=module:factory`` does the same from the command line
(:mod:`hexa_gym.evaluation.study`).

Example
-------
>>> from dataclasses import replace
>>> from hexa_gym.evaluation.scenarios import get_scenario, register_scenario, scenario_names, unregister_scenario
>>> short = register_scenario("doc_short_hover", replace(get_scenario("sensor_noise"), duration_s=2.0))
>>> scenario_names()[-1], get_scenario("doc_short_hover").duration_s
('doc_short_hover', 2.0)
>>> unregister_scenario("doc_short_hover")
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

from hexa_gym.evaluation import harder_cases as harder
from hexa_gym.evaluation import paper_cases as paper
from hexa_gym.evaluation.claims import PaperClaim
from hexa_gym.evaluation.flight import FEASIBILITY_MARGIN, STRESS_F_T_HZ, flyable_frequency
from hexa_gym.evaluation.paper_cases import change_times
from hexa_gym.evaluation.scenario import QUICK_TIME_SCALE, Scenario, WrapperSpec, check_time_scale
from hexa_gym.wrappers.randomization import ModelMismatch  # noqa: F401  (its old home; now in hexa_gym.wrappers)

__all__ = [
    "FEASIBILITY_MARGIN",
    "HARDER_SCENARIOS",
    "PAPER_SCENARIOS",
    "QUICK_TIME_SCALE",
    "REALISTIC_SCENARIOS",
    "SCENARIOS",
    "SCENARIO_NAMES",
    "STRESS_F_T_HZ",
    "PaperClaim",
    "Scenario",
    "WrapperSpec",
    "change_times",
    "flyable_frequency",
    "get_scenario",
    "realistic_twin",
    "register_scenario",
    "scenario_names",
    "unregister_scenario",
]

_tracking, _shear, _blow, _payload = paper.tracking(), paper.wind_shear(), paper.wind_blow(), paper.payload()

SCENARIOS: tuple[Scenario, ...] = (
    _tracking,
    paper.tracking(stress=True),
    _shear,
    _blow,
    _payload,
    paper.smc_comparison(),
    paper.realistic(_tracking),
    paper.realistic(_shear),
    paper.realistic(_blow),
    paper.realistic(_payload),
    harder.dryden(),
    harder.sensor_noise(),
    harder.model_mismatch(),
    harder.motor_fault(),
    harder.combined(),
)
"""Every scenario at full length, in report order."""

_BY_NAME: dict[str, Scenario] = {s.name: s for s in SCENARIOS}
"""Every registered scenario by name: the built-in ones, then :func:`register_scenario`'s."""
SCENARIO_NAMES: tuple[str, ...] = tuple(_BY_NAME)
"""Every built-in scenario's name, in report order (:func:`scenario_names` adds the registered ones)."""
PAPER_SCENARIOS: tuple[str, ...] = tuple(s.name for s in SCENARIOS if s.group == "paper")
"""The paper's case studies with ideal sensing."""
REALISTIC_SCENARIOS: tuple[str, ...] = tuple(s.name for s in SCENARIOS if s.group == "realistic")
"""Paper cases repeated with realistic sensing (each names its case in ``paper_case``)."""
HARDER_SCENARIOS: tuple[str, ...] = tuple(s.name for s in SCENARIOS if s.group == "harder")
"""Cases the paper never tried."""


def scenario_names() -> tuple[str, ...]:
    """Every registered scenario's name: the built-in ones in report order, then yours in registration order."""
    return tuple(_BY_NAME)


def register_scenario(name: str, scenario: Scenario | Callable[[], Scenario], *, replace: bool = False) -> Scenario:
    """Add ``scenario`` (a :class:`Scenario`, or a callable of no arguments returning one) under ``name``.

    The scenario is stored at full length under ``name`` (its own ``name`` field is set to it), after the
    built-in ones; :func:`get_scenario`, the runner and the report then find it like any other. ``name`` must be
    a Python identifier, new unless ``replace`` (a built-in scenario is never replaced). Returns the
    stored scenario.
    """
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(f"a scenario name must be a Python identifier (letters, digits, _), got {name!r}")
    if not isinstance(scenario, Scenario) and callable(scenario):
        made = scenario()
        if not isinstance(made, Scenario):
            raise TypeError(
                f"the factory of scenario {name!r} returned {type(made).__name__}, not a hexa_gym.evaluation.Scenario"
            )
        scenario = made
    if not isinstance(scenario, Scenario):
        raise TypeError(
            f"scenario {name!r} must be a hexa_gym.evaluation.Scenario or a callable returning one, "
            f"got {type(scenario).__name__}"
        )
    if scenario.time_scale != 1.0:
        raise ValueError(
            f"scenario {name!r} must be registered at full length (time_scale 1), got {scenario.time_scale}"
        )
    if name in SCENARIO_NAMES:
        raise ValueError(f"{name!r} is a built-in scenario; choose another name")
    if name in _BY_NAME and not replace:
        raise ValueError(f"scenario {name!r} is already registered (pass replace=True to replace it)")
    stored = scenario if scenario.name == name else dataclasses.replace(scenario, name=name)
    _BY_NAME[name] = stored
    return stored


def unregister_scenario(name: str) -> None:
    """Remove the scenario ``name`` that :func:`register_scenario` added (``ValueError`` for a built-in one)."""
    if name in SCENARIO_NAMES:
        raise ValueError(f"{name!r} is a built-in scenario and cannot be removed")
    if name not in _BY_NAME:
        raise ValueError(f"unknown scenario {name!r}; registered: {', '.join(_BY_NAME)}")
    del _BY_NAME[name]


def get_scenario(name: str, time_scale: float = 1.0, *, quick: bool = False) -> Scenario:
    """Scenario ``name`` with every time multiplied by ``time_scale`` in [MIN_TIME_SCALE, 1] (:meth:`Scenario.scaled`).

    ``quick=True`` is ``time_scale=QUICK_TIME_SCALE``, the short test version. An unknown name
    raises ``ValueError`` listing the registered ones.
    """
    if name not in _BY_NAME:
        raise ValueError(f"unknown scenario {name!r}; valid scenarios: {', '.join(_BY_NAME)}")
    k = check_time_scale(time_scale)
    if quick:
        if k != 1.0:
            raise ValueError(f"give quick=True or time_scale, not both (got time_scale={time_scale!r})")
        k = QUICK_TIME_SCALE
    return _BY_NAME[name].scaled(k)


def realistic_twin(name: str) -> str | None:
    """The name of the scenario that repeats ``name`` with realistic sensing, or ``None``."""
    return next((s.name for s in SCENARIOS if s.paper_case == name), None)
