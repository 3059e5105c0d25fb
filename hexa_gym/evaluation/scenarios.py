"""Evaluation scenarios: the paper's section 5 case studies and harder cases it never tried.

A :class:`Scenario` is env options (task, duration, initial state), a stack of wrappers, the
seeds, and what the metrics need (disturbance onsets, an evaluation window, when the observer
enters the feedback). :func:`get_scenario` builds one by name; ``quick=True`` gives a short
version of the same case for tests (every timing compressed, same wrappers).

==========================  ===================================================================
name                        set-up
==========================  ===================================================================
``paper_tracking``          take off, go to the start, one loop of eq. 40 at a flyable f_t
                            (picked with :meth:`Lemniscate.feasibility`, NOTES E8), hover
``paper_tracking_stress``   the same at the paper's f_t = 0.5 Hz (41 m/s^2: saturates, E8)
``paper_wind_shear``        take off to (1, 1, 2) m, eq. 41 (0.5 N square waves, 31-45 s)
``paper_wind_blow``         take off to (1, 1, 2) m, eq. 42 (0.5 N rotating, 22-32 s)
``paper_payload``           take off to 2 m with the observer out of the loop until 10 s,
                            then -5 N in z on 20-32 s
``paper_smc_comparison``    take off to (0, 0, 2) m with 10 deg yaw, 20 s
``dryden``                  hover at (1, 1, 2) m in light Dryden turbulence (15 kt at 20 ft)
``sensor_noise``            hover at (1, 1, 2) m, Gaussian noise on x1, x2 (SensorNoise defaults)
``model_mismatch``          hover at (1, 1, 2) m, true mass +20 %, true inertia +30 %
``motor_fault``             hover at (1, 1, 2) m, rotor 1 loses 30 % of its thrust at 10 s
``combined``                all four of the above at once
==========================  ===================================================================

Every flight starts on the ground (``initial_state="ground"``) and takes off along a
minimum-jerk set point, as in the paper.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import gymnasium as gym
import numpy as np

from hexa_gym.params import HexarotorParams
from hexa_gym.protocol import State
from hexa_gym.trajectories import Lemniscate, SetPoint, Trajectory, paper_flight
from hexa_gym.wrappers import DrydenWind, MotorFault, Payload, SensorNoise, WindBlow, WindShear
from hexa_gym.wrappers.base import Array, DisturbanceWrapper
from hexa_gym.wrappers.schedules import wind_blow_force, wind_shear_force

GROUND_Z_M = 0.1
"""Height of the centre of mass when the airframe rests on the ground, m (the env's)."""
FEASIBILITY_MARGIN = 0.6
"""Fraction of the weakest-direction lateral authority a flyable lemniscate may use (the rest is
left to feedback); with it the feasibility check picks f_t = 0.08 Hz (peak 1.05 m/s^2)."""
STRESS_F_T_HZ = 0.5
"""The paper's f_t (eq. 40), kept as a stress case (NOTES E8)."""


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
        The paper's text for the case (NOTES' case-study table), empty for the harder cases.
    claims:
        The paper's numbers against which ours are judged in the report.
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
        }


class ModelMismatch(DisturbanceWrapper, gym.utils.RecordConstructorArgs):
    """Fixed model mismatch: after every reset the true mass and inertia are scaled by the given
    factors (controllers keep the nominal params).

    Parameters
    ----------
    env:
        An env whose ``unwrapped`` implements :mod:`hexa_gym.protocol`.
    mass_factor:
        True mass / nominal mass (> 0), e.g. 1.2 for +20 %.
    inertia_factor:
        True inertia / nominal inertia, every axis (> 0), e.g. 1.3 for +30 %.
    """

    uses_state = False

    def __init__(self, env: gym.Env, mass_factor: float = 1.2, inertia_factor: float = 1.3, source: str | None = None):
        gym.utils.RecordConstructorArgs.__init__(self, mass_factor=mass_factor, inertia_factor=inertia_factor)
        DisturbanceWrapper.__init__(self, env, source)
        for name, v in (("mass_factor", mass_factor), ("inertia_factor", inertia_factor)):
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        nominal: HexarotorParams = self.base.true_params
        self.true_params = replace(
            nominal, mass=nominal.mass * mass_factor, inertia=tuple(i * inertia_factor for i in nominal.inertia)
        )

    def on_reset(self) -> dict[str, Any]:
        self.base.set_true_params(self.true_params)
        return {"true_mass_kg": self.true_params.mass}

    def apply(self, t: float, state: State | None) -> tuple[Array, Array, dict[str, Any]]:
        return np.zeros(3), np.zeros(3), {"true_mass_kg": self.true_params.mass}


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

    Uses :meth:`Lemniscate.feasibility` (NOTES E8): the peak horizontal acceleration must stay
    below ``margin`` times the weakest-direction authority (1.8 m/s^2 for the default airframe).
    """
    best = 0.01
    for f in np.arange(0.01, 0.51, 0.01):
        feas = Lemniscate(f_t=float(f)).feasibility(params)
        if feas.max_acceleration <= margin * feas.weakest_limit:
            best = round(float(f), 2)
    return best


# ----------------------------------------------------------------------------- the cases
def _takeoff(goal: tuple[float, ...], duration: float) -> SetPoint:
    start = (goal[0], goal[1], GROUND_Z_M) + (0.0, 0.0, 0.0)
    pose = tuple(goal) + (0.0,) * (6 - len(goal))
    return SetPoint(pose, start=start, duration=duration, t0=0.0)


def _tracking(quick: bool, stress: bool) -> Scenario:
    f_t = STRESS_F_T_HZ if stress else flyable_frequency()
    if quick:
        flight = paper_flight(f_t=f_t, takeoff_s=1.5, goto_s=1.5, ramp_s=0.5, hover_s=1.0)
        if not stress:  # 4x faster on a 16x smaller loop: the same peak acceleration, a short run
            flight = paper_flight(f_t=4 * f_t, a=1.4 / 16, takeoff_s=1.5, goto_s=1.5, ramp_s=0.5, hover_s=1.0)
    else:
        flight = paper_flight(f_t=f_t, loops=2 if stress else 1, hover_s=6.0)
    lem = flight.segments[2]
    window = (float(lem.t0), float(lem.t0 + lem.duration))
    peak = lem.max_acceleration()
    name = "paper_tracking_stress" if stress else "paper_tracking"
    claim_note = (
        "f_t = 0.5 Hz asks for 41 m/s^2 sideways where the airframe gives 1.8-3.6 m/s^2 (NOTES E8): "
        "the paper's claim cannot hold at this speed; saturation is reported, not hidden."
        if stress
        else f"flyable f_t = {f_t} Hz picked by the feasibility check (peak {peak:.2f} m/s^2)."
    )
    return Scenario(
        name=name,
        description=f"take off, go to the start, lemniscate eq. 40 at f_t = {f_t} Hz (peak {peak:.2f} m/s^2), hover",
        task=flight,
        duration_s=float(flight.total_duration),
        events_s=(),
        eval_window_s=window,
        paper_setup="take off, go to the start, fly the lemniscate (eq. 40, f_t = 0.5 Hz), then hover",
        paper_result="state-error norm below 3 cm in flight",
        claims=(
            PaperClaim("position error while flying the lemniscate (max)", "< 3 cm", 0.03,
                       "window_max_position_error_m", note=claim_note),
            PaperClaim("error in the final hover (last 5 s, RMS)", "decreases to 0", 0.005,
                       "steady_state_position_error_m", kind="zero"),
            PaperClaim("time with a rotor at a limit", "not reported", 0.0, "saturation_fraction",
                       kind="report", unit="%", scale=100.0),
        ),
    )  # fmt: skip


def _wind(quick: bool, shear: bool) -> Scenario:
    if shear:
        start, dur, total = (4.0, 4.0, 10.0) if quick else (31.0, 14.0, 55.0)
        fn, wrapper = wind_shear_force, WindShear
    else:
        start, dur, total = (4.0, 4.0, 10.0) if quick else (22.0, 10.0, 42.0)
        fn, wrapper = wind_blow_force, WindBlow
    events = (
        change_times(lambda t: fn(t, start=start, duration=dur), start, start + dur) if shear else (start, start + dur)
    )
    name = "paper_wind_shear" if shear else "paper_wind_blow"
    eq = "eq. 41, 0.5 N square waves" if shear else "eq. 42, 0.5 N rotating"
    claims: list[PaperClaim] = [
        PaperClaim("x, y deviation", "+/-15 cm" if shear else "+/-5 cm", 0.15 if shear else 0.05,
                   "max_lateral_deviation_m",
                   note="ideal sensing and no delay (NOTES E12): the paper's Gazebo set-up had unstated effects"),
    ]  # fmt: skip
    if shear:
        claims += [
            PaperClaim("SMESO x force amplitude", "0.5 N", 0.5, "events_on:mean_abs_estimate_force_n:0", kind="value",
                       tolerance=0.1, unit="N"),
            PaperClaim("SMESO y force amplitude", "0.5 N", 0.5, "events_on:mean_abs_estimate_force_n:1", kind="value",
                       tolerance=0.1, unit="N"),
            PaperClaim("SMESO z (weight, no gravity compensation)", "about 21 N", 20.6, "estimate_weight_n",
                       kind="value", tolerance=0.05, unit="N", scale=-1.0),
        ]  # fmt: skip
    return Scenario(
        name=name,
        description=f"take off to (1, 1, 2) m, {eq} on {start:g}-{start + dur:g} s",
        task=_takeoff((1.0, 1.0, 2.0), 2.0 if quick else 6.0),
        duration_s=total,
        wrappers=(WrapperSpec(wrapper, {"amplitude": 0.5, "start": start, "duration": dur}),),
        events_s=events,
        paper_setup=f"hover at (1, 1, 2) m, force {eq} on {start:g}-{start + dur:g} s",
        paper_result="x and y within +/-15 cm; SMESO shows 0.5 N and about 21 N" if shear else "x and y within +/-5 cm",
        claims=tuple(claims),
    )


def _payload(quick: bool) -> Scenario:
    on, start, dur, total = (2.0, 4.0, 3.0, 9.0) if quick else (10.0, 20.0, 12.0, 42.0)
    return Scenario(
        name="paper_payload",
        description=f"take off to (0, 0, 2) m, observer off until {on:g} s, -5 N in z on {start:g}-{start + dur:g} s",
        task=_takeoff((0.0, 0.0, 2.0), 1.5 if quick else 6.0),
        duration_s=total,
        wrappers=(WrapperSpec(Payload, {"start": start, "duration": dur, "force_z": -5.0}),),
        events_s=(start, start + dur),
        observer_on_after_s=on,
        paper_setup="take off to 2 m with the SMESO off, switch it on at 10 s, then -5 N in z for 12 s",
        paper_result="20 cm peaks when the load comes and goes; estimate -20.6 N, then -25.6 N",
        claims=(
            PaperClaim("error before the observer is switched on", "set point not reached, oscillations", 0.0,
                       "position_error_before_observer_m", kind="report",
                       note="no gravity compensation without the observer: offset g / kp_z (eq. 29)"),
            PaperClaim("peak deviation when the load comes and goes", "20 cm", 0.20, "max_deviation_m",
                       note="the same observer bandwidth on an ideal plant rejects the step faster (E12)"),
            PaperClaim("recovery time after the load comes and goes (worst)", "< 5 s (conclusion)", 5.0,
                       "recovery_time_s", unit="s", note="back within 2 cm of the pre-onset error"),
            PaperClaim("SMESO z estimate, hover", "-20.6 N", -20.6, "estimate_weight_n", kind="value",
                       tolerance=0.05, unit="N"),
            PaperClaim("SMESO z estimate, with payload", "-25.6 N", -25.6, "events_on:mean_estimate_force_n:2",
                       kind="value", tolerance=0.05, unit="N"),
        ),
    )  # fmt: skip


def _smc(quick: bool) -> Scenario:
    goal = (0.0, 0.0, 2.0, 0.0, 0.0, math.radians(10.0))
    claims = (
        PaperClaim("SMC steady-state position error", "5 cm", 0.05, "steady_state_position_error_m", policy="smc",
                   kind="value", tolerance=0.3,
                   note="the boundary layer sat(s/phi) leaves g phi / (K_z Lambda_z) = 4.9 cm in z (NOTES E10)"),
        PaperClaim("ADRC steady-state position error", "about 0", 0.005, "steady_state_position_error_m",
                   kind="zero"),
    )  # fmt: skip
    return Scenario(
        name="paper_smc_comparison",
        description="take off to (0, 0, 2) m with 10 deg yaw, hold",
        task=SetPoint(goal, start=(0.0, 0.0, GROUND_Z_M, 0.0, 0.0, 0.0), duration=1.5 if quick else 5.0),
        duration_s=7.0 if quick else 20.0,
        paper_setup="set point (0, 0, 2) m with 10 deg yaw, 20 s",
        paper_result="SMC leaves 5 cm of steady-state error; ADRC about 0",
        claims=claims,
    )


def _dryden() -> WrapperSpec:
    return WrapperSpec(DrydenWind, {"w20": 15.0 * 0.514444, "altitude": 2.0})


def _fault(start: float) -> WrapperSpec:
    return WrapperSpec(MotorFault, {"rotor": 0, "fraction": 0.3, "start": start})


def _hard(name: str, quick: bool) -> Scenario:
    onset, total = (3.0, 7.0) if quick else (10.0, 30.0)
    noise = WrapperSpec(SensorNoise, {})
    mismatch = WrapperSpec(ModelMismatch, {"mass_factor": 1.2, "inertia_factor": 1.3})
    table: dict[str, tuple[str, tuple[WrapperSpec, ...], tuple[int, ...], tuple[float, ...]]] = {
        "dryden": ("light Dryden turbulence, 15 kt at 20 ft (drag on the airframe)", (_dryden(),), (0, 1, 2), ()),
        "sensor_noise": ("Gaussian noise on position, attitude and rates (SensorNoise defaults)", (noise,),
                         (0, 1, 2), ()),
        "model_mismatch": ("true mass +20 %, true inertia +30 % (controllers keep the nominal model)", (mismatch,),
                           (0,), ()),
        "motor_fault": (f"rotor 1 loses 30 % of its thrust at {onset:g} s", (_fault(onset),), (0,), (onset,)),
        "combined": (f"Dryden + mass/inertia mismatch + rotor fault at {onset:g} s + sensor noise",
                     (mismatch, _dryden(), _fault(onset), noise), (0, 1, 2), (onset,)),
    }  # fmt: skip
    desc, wrappers, seeds, events = table[name]
    return Scenario(
        name=name,
        description=f"hover at (1, 1, 2) m; {desc}",
        task=_takeoff((1.0, 1.0, 2.0), 2.0 if quick else 6.0),
        duration_s=total,
        wrappers=wrappers,
        seeds=seeds,
        events_s=events,
    )


_BUILDERS: dict[str, Callable[[bool], Scenario]] = {
    "paper_tracking": lambda q: _tracking(q, stress=False),
    "paper_tracking_stress": lambda q: _tracking(q, stress=True),
    "paper_wind_shear": lambda q: _wind(q, shear=True),
    "paper_wind_blow": lambda q: _wind(q, shear=False),
    "paper_payload": _payload,
    "paper_smc_comparison": _smc,
    "dryden": lambda q: _hard("dryden", q),
    "sensor_noise": lambda q: _hard("sensor_noise", q),
    "model_mismatch": lambda q: _hard("model_mismatch", q),
    "motor_fault": lambda q: _hard("motor_fault", q),
    "combined": lambda q: _hard("combined", q),
}

SCENARIO_NAMES: tuple[str, ...] = tuple(_BUILDERS)
"""Every scenario, in report order."""
PAPER_SCENARIOS: tuple[str, ...] = tuple(n for n in SCENARIO_NAMES if n.startswith("paper_"))


def get_scenario(name: str, quick: bool = False) -> Scenario:
    """Build scenario ``name`` (``quick``: the short test version). Unknown names raise ``ValueError``."""
    if name not in _BUILDERS:
        raise ValueError(f"unknown scenario {name!r}; valid scenarios: {', '.join(SCENARIO_NAMES)}")
    return _BUILDERS[name](quick)
