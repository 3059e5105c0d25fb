"""The paper's case studies (section 5) as scenarios, with the numbers it reports, and their realistic-sensing twins.

Each function returns one full-length :class:`~hexa_gym.evaluation.scenario.Scenario` (the paper's
timings; :meth:`~hexa_gym.evaluation.scenario.Scenario.scaled` gives the short versions).
:func:`realistic` repeats a case with ``SensorNoise(preset="rotors")`` (RotorS odometry: 1 cm,
0.017 rad, 0.01 m/s, 0.01 rad/s, 100 Hz; :mod:`hexa_gym.disturbances.sensing`) outermost.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from hexa_gym.disturbances.schedules import wind_shear_force
from hexa_gym.evaluation.claims import PaperClaim
from hexa_gym.evaluation.flight import STRESS_F_T_HZ, PaperFlight, flyable_frequency
from hexa_gym.evaluation.scenario import Scenario, WrapperSpec
from hexa_gym.model.params import GROUND_CLEARANCE
from hexa_gym.task.trajectories import SetPoint
from hexa_gym.wrappers import Payload, SensorNoise, WindBlow, WindShear
from hexa_gym.wrappers.base import Array

REALISTIC_PRESET = "rotors"
"""The sensing preset of the realistic-sensing cases."""


def takeoff(goal: tuple[float, ...], duration_s: float) -> SetPoint:
    """A minimum-jerk take-off from the ground below ``goal`` (x, y, z in m, optionally angles in rad)."""
    start = (goal[0], goal[1], GROUND_CLEARANCE) + (0.0, 0.0, 0.0)
    pose = tuple(goal) + (0.0,) * (6 - len(goal))
    return SetPoint(pose, start=start, duration=duration_s, t0=0.0)


def change_times(fn: Callable[[Array], Array], start: float, end: float, dt: float = 1e-3) -> tuple[float, ...]:
    """Onsets of a force schedule ``fn(t)`` (``t`` an array of times in s) that acts on [start, end] s:
    ``start``, every time strictly inside where it jumps by more than 0.1 N (the switches of eq. 41), and ``end``."""
    t = np.arange(start + dt, end, dt)
    f = np.asarray(fn(t))
    jumps = np.flatnonzero(np.linalg.norm(np.diff(f, axis=0), axis=1) > 0.1) + 1
    return (float(start), *(round(float(t[j]), 3) for j in jumps), float(end))


def tracking(stress: bool = False) -> Scenario:
    """Take off, go to the start, one loop of eq. 40 at the flyable f_t (``stress``: two at the paper's 0.5 Hz), hover."""
    f_t = STRESS_F_T_HZ if stress else flyable_frequency()
    flight = PaperFlight(f_t=f_t, loops=2 if stress else 1, hover_s=6.0)
    lem = flight.lemniscate
    peak = lem.max_acceleration()
    claim_note = (
        "f_t = 0.5 Hz asks for 41 m/s^2 sideways where the airframe gives 1.8-3.6 m/s^2 (docs/paper-notes.md#e8): "
        "the paper's claim cannot hold at this speed; saturation is reported, not hidden."
        if stress
        else f"flyable f_t = {f_t} Hz picked by the feasibility check (peak {peak:.2f} m/s^2)."
    )
    return Scenario(
        name="paper_tracking_stress" if stress else "paper_tracking",
        description=f"take off, go to the start, lemniscate eq. 40 at f_t = {f_t} Hz (peak {peak:.2f} m/s^2), hover",
        task=flight,
        duration_s=float(flight.total_duration),
        eval_window_s=(float(lem.t0), float(lem.t0 + lem.duration)),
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


_DEVIATION_NOTE = "ideal sensing and no delay (docs/paper-notes.md#e12): the paper's Gazebo set-up had unstated effects"


def wind_shear() -> Scenario:
    """Take off to (1, 1, 2) m; eq. 41 (0.5 N square waves in x and y) on 31-45 s; 55 s."""
    start, dur = 31.0, 14.0
    eq = "eq. 41, 0.5 N square waves"
    return Scenario(
        name="paper_wind_shear",
        description=f"take off to (1, 1, 2) m, {eq} on {start:g}-{start + dur:g} s",
        task=takeoff((1.0, 1.0, 2.0), 6.0),
        duration_s=55.0,
        wrappers=(WrapperSpec(WindShear, {"amplitude": 0.5, "start": start, "duration": dur}),),
        events_s=change_times(lambda t: wind_shear_force(t, start=start, duration=dur), start, start + dur),
        paper_setup=f"hover at (1, 1, 2) m, force {eq} on {start:g}-{start + dur:g} s",
        paper_result="x and y within +/-15 cm; SMESO shows 0.5 N and about 21 N",
        claims=(
            PaperClaim("x, y deviation", "+/-15 cm", 0.15, "max_lateral_deviation_m", note=_DEVIATION_NOTE),
            PaperClaim("SMESO x force amplitude", "0.5 N", 0.5, "events_on:mean_abs_estimate_force_n:0", kind="value",
                       tolerance=0.1, unit="N"),
            PaperClaim("SMESO y force amplitude", "0.5 N", 0.5, "events_on:mean_abs_estimate_force_n:1", kind="value",
                       tolerance=0.1, unit="N"),
            PaperClaim("SMESO z (weight, no gravity compensation)", "about 21 N", 20.6, "estimate_weight_n",
                       kind="value", tolerance=0.05, unit="N", scale=-1.0),
        ),
    )  # fmt: skip


def wind_blow() -> Scenario:
    """Take off to (1, 1, 2) m; eq. 42 (0.5 N rotating) on 22-32 s; 42 s."""
    start, dur = 22.0, 10.0
    eq = "eq. 42, 0.5 N rotating"
    return Scenario(
        name="paper_wind_blow",
        description=f"take off to (1, 1, 2) m, {eq} on {start:g}-{start + dur:g} s",
        task=takeoff((1.0, 1.0, 2.0), 6.0),
        duration_s=42.0,
        wrappers=(WrapperSpec(WindBlow, {"amplitude": 0.5, "start": start, "duration": dur}),),
        events_s=(start, start + dur),
        paper_setup=f"hover at (1, 1, 2) m, force {eq} on {start:g}-{start + dur:g} s",
        paper_result="x and y within +/-5 cm",
        claims=(PaperClaim("x, y deviation", "+/-5 cm", 0.05, "max_lateral_deviation_m", note=_DEVIATION_NOTE),),
    )


def payload() -> Scenario:
    """Take off to (0, 0, 2) m with the observer out of the loop until 10 s; -5 N in z on 20-32 s; 42 s."""
    on, start, dur = 10.0, 20.0, 12.0
    return Scenario(
        name="paper_payload",
        description=f"take off to (0, 0, 2) m, observer off until {on:g} s, -5 N in z on {start:g}-{start + dur:g} s",
        task=takeoff((0.0, 0.0, 2.0), 6.0),
        duration_s=42.0,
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


def smc_comparison() -> Scenario:
    """Take off to (0, 0, 2) m with 10 deg yaw over 5 s and hold; 20 s."""
    goal = (0.0, 0.0, 2.0, 0.0, 0.0, math.radians(10.0))
    return Scenario(
        name="paper_smc_comparison",
        description="take off to (0, 0, 2) m with 10 deg yaw, hold",
        task=takeoff(goal, 5.0),
        duration_s=20.0,
        paper_setup="set point (0, 0, 2) m with 10 deg yaw, 20 s",
        paper_result="SMC leaves 5 cm of steady-state error; ADRC about 0",
        claims=(
            PaperClaim("SMC steady-state position error", "5 cm", 0.05, "steady_state_position_error_m", policy="smc",
                       kind="value", tolerance=0.3,
                       note="the boundary layer sat(s/phi) leaves g phi / (K_z Lambda_z) = 4.9 cm in z (docs/paper-notes.md#e10)"),
            PaperClaim("ADRC steady-state position error", "about 0", 0.005, "steady_state_position_error_m",
                       kind="zero"),
        ),
    )  # fmt: skip


def realistic(paper: Scenario) -> Scenario:
    """``paper`` (a ``paper_*`` case) with RotorS-like sensing outermost (what the policy sees), same claims."""
    noise = WrapperSpec(SensorNoise, {"preset": REALISTIC_PRESET})
    return replace(
        paper,
        name=paper.name.replace("paper_", "realistic_"),
        description=f"{paper.description}; RotorS-like odometry noise ({REALISTIC_PRESET!r} preset, 100 Hz)",
        wrappers=(*paper.wrappers, noise),
        seeds=(0, 1, 2),
        sensing=REALISTIC_PRESET,
        paper_case=paper.name,
    )
