"""Evaluation scenarios: the paper's section 5 case studies and harder cases it never tried.

A :class:`Scenario` is env options (task, duration, initial state), a stack of wrappers, the
seeds, and what the metrics need (disturbance onsets, an evaluation window, when the observer
enters the feedback). :func:`get_scenario` builds one by name; ``quick=True`` gives a short
version of the same case for tests (every timing compressed, same wrappers).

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

Every flight starts on the ground (``initial_state="ground"``) and takes off along a
minimum-jerk set point, as in the paper. The builders live in :mod:`hexa_gym.evaluation.cases`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from hexa_gym.params import HexarotorParams
from hexa_gym.trajectories import Lemniscate, Trajectory
from hexa_gym.wrappers.base import Array
from hexa_gym.wrappers.randomization import ModelMismatch  # noqa: F401  (its old home; now in hexa_gym.wrappers)

FEASIBILITY_MARGIN = 0.6
"""Fraction of the weakest-direction lateral authority a flyable lemniscate may use (the rest is
left to feedback); with it the feasibility check picks f_t = 0.08 Hz (peak 1.05 m/s^2)."""
STRESS_F_T_HZ = 0.5
"""The paper's f_t (eq. 40), kept as a stress case (docs/paper-notes.md#e8)."""


@dataclass(frozen=True)
class WrapperSpec:
    """One wrapper of a scenario's stack: ``factory(env, **kwargs)``, applied inside-out."""

    factory: Callable[..., gym.Env]
    kwargs: dict[str, Any] = field(default_factory=dict)

    @property
    def name(self) -> str:
        return getattr(self.factory, "__name__", str(self.factory))

    def describe(self) -> str:
        args = ", ".join(f"{k}={_fmt(v)}" for k, v in self.kwargs.items())
        return f"{self.name}({args})"


@dataclass(frozen=True)
class PaperClaim:
    """One number the paper reports for a case study, and how to read ours.

    ``metric`` is a key of the run metrics, or ``"events_on:<field>:<axis>"``: the mean of that
    onset-record field (see :func:`~hexa_gym.evaluation.metrics.event_metrics`) over the onsets
    whose window has a non-zero true force. ``policy`` is the policy whose runs are compared;
    ``kind`` says how to judge: ``"bound"`` (paper: at most ``value``), ``"value"`` (paper: about
    ``value``; a match within ``tolerance``, relative), ``"zero"`` (paper: about 0; a match below
    ``value``) or ``"report"`` (shown, not judged). ``scale`` multiplies our number before the
    comparison and display (e.g. 100 for a percentage).
    """

    label: str
    paper_text: str
    value: float
    metric: str
    policy: str = "adrc"
    kind: str = "bound"
    tolerance: float = 0.25
    scale: float = 1.0
    unit: str = "m"
    note: str = ""


@dataclass(frozen=True)
class Scenario:
    """A task, its env options, its wrappers and its seeds.

    Attributes
    ----------
    name, description:
        Identifier and one line for reports.
    task:
        A trajectory (``sample(t) -> Reference``).
    duration_s:
        Episode length, s.
    initial_state:
        The env's ``initial_state`` (default ``"ground"``).
    wrappers:
        Applied in order (the first is innermost).
    seeds:
        Seeds to run (deterministic scenarios need one).
    events_s:
        Disturbance onsets, s (for the deviation and recovery metrics).
    eval_window_s:
        ``(start, end)`` in s for the window metrics (the lemniscate of the tracking cases).
    observer_on_after_s:
        When an observer enters the feedback, s (the paper's payload case: 10 s).
    paper_setup, paper_result:
        The paper's text for the case (docs/paper-notes.md#case-studies), empty for the harder cases.
    claims:
        The paper's numbers against which ours are judged in the report.
    sensing:
        Name of the :meth:`SensingModel.preset <hexa_gym.sensing.SensingModel.preset>` the
        scenario's ``SensorNoise`` applies (``None``: perfect sensing, or the wrapper's defaults).
    paper_case:
        For a ``realistic_*`` case, the ideal-sensing ``paper_*`` case it repeats.
    """

    name: str
    description: str
    task: Trajectory
    duration_s: float
    initial_state: str | dict[str, Any] = "ground"
    wrappers: tuple[WrapperSpec, ...] = ()
    seeds: tuple[int, ...] = (0,)
    events_s: tuple[float, ...] = ()
    eval_window_s: tuple[float, float] | None = None
    observer_on_after_s: float = 0.0
    paper_setup: str = ""
    paper_result: str = ""
    claims: tuple[PaperClaim, ...] = ()
    sensing: str | None = None
    paper_case: str | None = None

    def wrap(self, env: gym.Env) -> gym.Env:
        """Apply :attr:`wrappers` to ``env`` (innermost first)."""
        for spec in self.wrappers:
            env = spec.factory(env, **spec.kwargs)
        return env

    def describe(self) -> dict[str, Any]:
        """JSON-friendly summary of the set-up."""
        return {
            "description": self.description,
            "duration_s": self.duration_s,
            "initial_state": self.initial_state if isinstance(self.initial_state, str) else "custom",
            "task": repr(self.task),
            "wrappers": [w.describe() for w in self.wrappers],
            "seeds": list(self.seeds),
            "events_s": [round(t, 3) for t in self.events_s],
            "eval_window_s": None if self.eval_window_s is None else list(self.eval_window_s),
            "observer_on_after_s": self.observer_on_after_s,
            "sensing": self.sensing,
        }


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, (tuple, list)):
        return "(" + ", ".join(_fmt(x) for x in v) + ")"
    return repr(v)


def change_times(fn: Callable[[float], Array], start: float, end: float, dt: float = 1e-3) -> tuple[float, ...]:
    """Onsets of a force schedule ``fn(t)`` that acts on [start, end] s: ``start``, every time
    strictly inside where it jumps by more than 0.1 N (the switches of eq. 41), and ``end``."""
    t = np.arange(start + dt, end, dt)
    f = np.array([fn(float(x)) for x in t])
    jumps = np.flatnonzero(np.linalg.norm(np.diff(f, axis=0), axis=1) > 0.1) + 1
    return (float(start), *(round(float(t[j]), 3) for j in jumps), float(end))


def flyable_frequency(params: HexarotorParams | None = None, margin: float = FEASIBILITY_MARGIN) -> float:
    """Largest f_t on a 0.01 Hz grid whose lemniscate (a = 1.4 m) is feasible with ``margin``.

    Uses :meth:`Lemniscate.feasibility` (docs/paper-notes.md#e8): the peak horizontal acceleration must stay
    below ``margin`` times the weakest-direction authority (1.8 m/s^2 for the default airframe).
    """
    best = 0.01
    for f in np.arange(0.01, 0.51, 0.01):
        feas = Lemniscate(f_t=float(f)).feasibility(params)
        if feas.max_acceleration <= margin * feas.weakest_limit:
            best = round(float(f), 2)
    return best


def _builders() -> dict[str, Callable[[bool], Scenario]]:
    from hexa_gym.evaluation import cases

    return cases.BUILDERS


SCENARIO_NAMES: tuple[str, ...] = (
    "paper_tracking",
    "paper_tracking_stress",
    "paper_wind_shear",
    "paper_wind_blow",
    "paper_payload",
    "paper_smc_comparison",
    "realistic_tracking",
    "realistic_wind_shear",
    "realistic_wind_blow",
    "realistic_payload",
    "dryden",
    "sensor_noise",
    "model_mismatch",
    "motor_fault",
    "combined",
)
"""Every scenario, in report order."""
PAPER_SCENARIOS: tuple[str, ...] = tuple(n for n in SCENARIO_NAMES if n.startswith("paper_"))
REALISTIC_SCENARIOS: tuple[str, ...] = tuple(n for n in SCENARIO_NAMES if n.startswith("realistic_"))


def get_scenario(name: str, quick: bool = False) -> Scenario:
    """Build scenario ``name`` (``quick``: the short test version). Unknown names raise ``ValueError``."""
    builders = _builders()
    if name not in builders:
        raise ValueError(f"unknown scenario {name!r}; valid scenarios: {', '.join(SCENARIO_NAMES)}")
    return builders[name](quick)
