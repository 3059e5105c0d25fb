"""The scenarios themselves: the paper's case studies, the same under realistic sensing, and harder cases.

Each builder returns a :class:`~hexa_gym.evaluation.scenarios.Scenario`; ``quick=True`` gives a
short version of the same case for tests (every timing compressed, same wrappers). A
``realistic_*`` case is its ``paper_*`` case with ``SensorNoise(preset="rotors")`` (RotorS
odometry: 1 cm, 0.017 rad, 0.01 m/s, 0.01 rad/s, 100 Hz; :mod:`hexa_gym.sensing`) outermost.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

from hexa_gym.evaluation.scenarios import (
    FEASIBILITY_MARGIN,
    STRESS_F_T_HZ,
    PaperClaim,
    Scenario,
    WrapperSpec,
    change_times,
    flyable_frequency,
)
from hexa_gym.params import GROUND_CLEARANCE
from hexa_gym.trajectories import SetPoint, paper_flight
from hexa_gym.wrappers import DrydenWind, ModelMismatch, MotorFault, Payload, SensorNoise, WindBlow, WindShear
from hexa_gym.wrappers.dryden import KNOT
from hexa_gym.wrappers.schedules import wind_blow_force, wind_shear_force

__all__ = ["BUILDERS", "FEASIBILITY_MARGIN"]

REALISTIC_PRESET = "rotors"
"""The sensing preset of the ``realistic_*`` cases."""


# ----------------------------------------------------------------------------- the cases
def _takeoff(goal: tuple[float, ...], duration: float) -> SetPoint:
    start = (goal[0], goal[1], GROUND_CLEARANCE) + (0.0, 0.0, 0.0)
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
        "f_t = 0.5 Hz asks for 41 m/s^2 sideways where the airframe gives 1.8-3.6 m/s^2 (docs/paper-notes.md#e8): "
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
                   note="ideal sensing and no delay (docs/paper-notes.md#e12): the paper's Gazebo set-up had unstated effects"),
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
                       note="the same observer bandwidth on an ideal plant rejects the step faster (docs/paper-notes.md#e12)"),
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
                   note="the boundary layer sat(s/phi) leaves g phi / (K_z Lambda_z) = 4.9 cm in z (docs/paper-notes.md#e10)"),
        PaperClaim("ADRC steady-state position error", "about 0", 0.005, "steady_state_position_error_m",
                   kind="zero"),
    )  # fmt: skip
    return Scenario(
        name="paper_smc_comparison",
        description="take off to (0, 0, 2) m with 10 deg yaw, hold",
        task=SetPoint(goal, start=(0.0, 0.0, GROUND_CLEARANCE, 0.0, 0.0, 0.0), duration=1.5 if quick else 5.0),
        duration_s=7.0 if quick else 20.0,
        paper_setup="set point (0, 0, 2) m with 10 deg yaw, 20 s",
        paper_result="SMC leaves 5 cm of steady-state error; ADRC about 0",
        claims=claims,
    )


def _dryden() -> WrapperSpec:
    return WrapperSpec(DrydenWind, {"w20": 15.0 * KNOT, "altitude": 2.0})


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


def _realistic(paper: Scenario) -> Scenario:
    """``paper`` with RotorS-like sensing outermost (what the policy sees), same claims."""
    name = paper.name.replace("paper_", "realistic_")
    noise = WrapperSpec(SensorNoise, {"preset": REALISTIC_PRESET})
    return replace(
        paper,
        name=name,
        description=f"{paper.description}; RotorS-like odometry noise ({REALISTIC_PRESET!r} preset, 100 Hz)",
        wrappers=(*paper.wrappers, noise),
        seeds=(0, 1, 2),
        sensing=REALISTIC_PRESET,
        paper_case=paper.name,
    )


BUILDERS: dict[str, Callable[[bool], Scenario]] = {
    "paper_tracking": lambda q: _tracking(q, stress=False),
    "paper_tracking_stress": lambda q: _tracking(q, stress=True),
    "paper_wind_shear": lambda q: _wind(q, shear=True),
    "paper_wind_blow": lambda q: _wind(q, shear=False),
    "paper_payload": _payload,
    "paper_smc_comparison": _smc,
    "realistic_tracking": lambda q: _realistic(_tracking(q, stress=False)),
    "realistic_wind_shear": lambda q: _realistic(_wind(q, shear=True)),
    "realistic_wind_blow": lambda q: _realistic(_wind(q, shear=False)),
    "realistic_payload": lambda q: _realistic(_payload(q)),
    "dryden": lambda q: _hard("dryden", q),
    "sensor_noise": lambda q: _hard("sensor_noise", q),
    "model_mismatch": lambda q: _hard("model_mismatch", q),
    "motor_fault": lambda q: _hard("motor_fault", q),
    "combined": lambda q: _hard("combined", q),
}
