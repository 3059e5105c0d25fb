"""The scenario registry, the paper's tracking flight, and the one time-scale rule of the short versions."""

from __future__ import annotations

import inspect
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from hexa_gym.disturbances.schedules import DEFAULT_PERIOD_S
from hexa_gym.evaluation.flight import FEASIBILITY_MARGIN, PaperFlight
from hexa_gym.evaluation.scenario import QUICK_TIME_SCALE, TIME_ARGUMENTS, Scenario, scale_task
from hexa_gym.evaluation.scenarios import (
    HARDER_SCENARIOS,
    PAPER_SCENARIOS,
    REALISTIC_SCENARIOS,
    SCENARIO_NAMES,
    SCENARIOS,
    get_scenario,
    realistic_twin,
)
from hexa_gym.task.trajectories import Hover, Lemniscate, SetPoint

K = QUICK_TIME_SCALE


def test_groups_come_from_the_scenarios_fields():
    assert PAPER_SCENARIOS == ("paper_tracking", "paper_tracking_stress", "paper_wind_shear", "paper_wind_blow",
                               "paper_payload", "paper_smc_comparison")  # fmt: skip
    assert HARDER_SCENARIOS == ("dryden", "sensor_noise", "model_mismatch", "motor_fault", "combined")
    assert set(PAPER_SCENARIOS) | set(REALISTIC_SCENARIOS) | set(HARDER_SCENARIOS) == set(SCENARIO_NAMES)
    for s in SCENARIOS:
        assert s.group == ("realistic" if s.paper_case else "paper" if s.paper_setup else "harder")
        assert s.time_scale == 1.0
    for name in REALISTIC_SCENARIOS:
        paper = get_scenario(name).paper_case
        assert paper in PAPER_SCENARIOS and realistic_twin(paper) == name
    assert realistic_twin("paper_smc_comparison") is None and realistic_twin("dryden") is None
    # a scenario built elsewhere (the RL evaluation's) is a harder case unless it says otherwise
    assert Scenario("x", "", Hover(), 1.0).group == "harder"


def _wrapper_times(spec) -> dict[str, float]:
    """The spec's time arguments, given or at the factory's default."""
    params = inspect.signature(spec.factory).parameters
    out = {n: params[n].default for n in TIME_ARGUMENTS if n in params and params[n].default is not inspect._empty}
    return {**out, **{n: v for n, v in spec.kwargs.items() if n in TIME_ARGUMENTS}}


@pytest.mark.parametrize("name", SCENARIO_NAMES)
def test_one_time_scale_multiplies_every_time(name):
    full, short = get_scenario(name), get_scenario(name, quick=True)
    assert short.time_scale == K and get_scenario(name, K).describe() == short.describe()
    assert short.duration_s == pytest.approx(K * full.duration_s)
    assert short.events_s == pytest.approx([K * t for t in full.events_s])
    assert short.observer_on_after_s == pytest.approx(K * full.observer_on_after_s)
    assert short.steady_window_s == pytest.approx(K * full.steady_window_s)
    if full.eval_window_s is not None:
        assert short.eval_window_s == pytest.approx([K * t for t in full.eval_window_s])
    assert (short.seeds, short.claims, short.sensing, short.group) == (
        full.seeds,
        full.claims,
        full.sensing,
        full.group,
    )
    assert len(short.wrappers) == len(full.wrappers)
    for a, b in zip(full.wrappers, short.wrappers):
        assert b.factory is a.factory
        times_a, times_b = _wrapper_times(a), _wrapper_times(b)
        assert set(times_a) == set(times_b)
        for arg, t in times_a.items():
            assert times_b[arg] == pytest.approx(K * t), arg
        assert {n: v for n, v in b.kwargs.items() if n not in TIME_ARGUMENTS} == {
            n: v for n, v in a.kwargs.items() if n not in TIME_ARGUMENTS
        }
    if isinstance(full.task, SetPoint):  # the take-off: the same poses, sooner
        assert_allclose(short.task.pose, full.task.pose)
        assert_allclose(short.task.start, full.task.start)
        assert short.task.duration == pytest.approx(K * full.task.duration)


def test_scaled_wind_shear_switches_where_eq41_does():
    """Eq. 41, sign(cos(t/2)) and sign(sin(t/2)), switches every pi s; scaled by k: every pi k s."""
    short = get_scenario("paper_wind_shear", quick=True)
    start, end = K * 31.0, K * 45.0
    n = np.arange(math.ceil(start / (math.pi * K)), math.floor(end / (math.pi * K)) + 1)
    assert_allclose(short.events_s, [start, *(math.pi * K * n), end], atol=1e-3)
    assert _wrapper_times(short.wrappers[0])["period"] == pytest.approx(K * DEFAULT_PERIOD_S)


def test_the_tracking_rule_keeps_the_lemniscates_peak_acceleration():
    """A lemniscate flown 1/k times faster on the same path needs 1/k^2 its peak acceleration ~ a (2 pi f)^2
    (docs/paper-notes.md#e8); the short version also shrinks it by k^2, so the peak stays flyable."""
    full, short = get_scenario("paper_tracking").task, get_scenario("paper_tracking", quick=True).task
    lem, fast = full.lemniscate, short.lemniscate
    assert (fast.f_t, fast.a) == pytest.approx((lem.f_t / K, lem.a * K**2))
    assert fast.max_acceleration() == pytest.approx(lem.max_acceleration(), rel=1e-9)
    feas = fast.feasibility()
    assert feas.max_acceleration <= FEASIBILITY_MARGIN * feas.weakest_limit
    uniform = Lemniscate(a=lem.a, f_t=lem.f_t / K)  # the same path, only faster: 25x, not flyable
    assert uniform.max_acceleration() == pytest.approx(lem.max_acceleration() / K**2, rel=1e-9)
    assert not uniform.feasibility().feasible
    assert short.total_duration == pytest.approx(K * full.total_duration)
    # minimum-jerk take-off of 0.9 m in 0.8 s: peak 10/sqrt(3) 0.9 / 0.8^2 = 8.1 m/s^2, 0.033 m/s per 4 ms step
    _check_continuous(short, max_dv=0.04)
    stress = get_scenario("paper_tracking_stress", quick=True).task.lemniscate
    assert stress.f_t == pytest.approx(0.5 / K) and stress.max_acceleration() == pytest.approx(41.45, abs=0.01)


@pytest.mark.parametrize(
    ("call", "error", "match"),
    [
        (lambda: get_scenario("paper_payload", True), TypeError, "quick=True"),
        (lambda: get_scenario("paper_payload", 0.0), ValueError, r"time_scale must be a number in \[0.05, 1\]"),
        (lambda: get_scenario("paper_payload", 1.5), ValueError, r"time_scale must be a number in \[0.05, 1\]"),
        (lambda: get_scenario("paper_payload", math.nan), ValueError, "time_scale must be"),
        (lambda: get_scenario("paper_payload", "0.2"), TypeError, "time_scale must be a number"),
        (lambda: get_scenario("paper_payload", 0.5, quick=True), ValueError, "not both"),
        (lambda: get_scenario("nope", quick=True), ValueError, "valid scenarios: paper_tracking"),
        (lambda: scale_task(Lemniscate(f_t=0.08), 0.5), TypeError, "cannot time-scale a task of type Lemniscate"),
    ],
    ids=["bool", "zero", "above-one", "nan", "str", "both", "name", "task"],
)
def test_bad_time_scales_are_named(call, error, match):
    with pytest.raises(error, match=match):
        call()


def test_scales_compose_and_one_is_the_full_case():
    full = get_scenario("motor_fault")
    assert full.scaled(1.0) is full and get_scenario("motor_fault", 1) is full
    twice = full.scaled(0.5).scaled(0.4)
    once = full.scaled(0.2)
    assert twice.time_scale == pytest.approx(0.2)
    assert (twice.duration_s, twice.events_s, twice.wrappers) == (once.duration_s, once.events_s, once.wrappers)
    flight = get_scenario("paper_tracking").task
    assert_allclose(flight.scaled(0.5).scaled(0.4).lemniscate.a, flight.scaled(0.2).lemniscate.a)


# ----------------------------------------------------------------------------- the paper's flight
def _check_continuous(flight: PaperFlight, max_dv: float = 0.01, dt: float = 0.004) -> None:
    t = np.arange(0.0, flight.total_duration, dt)
    poses = np.array([flight.sample(s).pose for s in t])
    vel = np.array([flight.sample(s).velocity for s in t])
    assert np.max(np.abs(np.diff(poses, axis=0))) < 0.01  # no jumps in pose
    assert np.max(np.abs(np.diff(vel, axis=0))) < max_dv  # nor in velocity
    assert_allclose(vel[-1], 0.0, atol=1e-12)


def test_paper_flight_is_continuous() -> None:
    flight = PaperFlight(f_t=0.08)
    assert flight.total_duration == pytest.approx(4 + 4 + 1 / 0.08 + 2 + 5)
    _check_continuous(flight)
    assert_allclose(flight.sample(0.0).pose, [0, 0, 0.1, 0, 0, 0])
    assert_allclose(flight.sample(8.0).pose, [1.4, 0, 1.0, 0, 0, 0], atol=1e-12)  # start of eq. 40


@pytest.mark.parametrize(
    ("factory", "error", "match"),
    [
        (lambda: PaperFlight(loops=True), TypeError, "^loops must be an integer"),
        (lambda: PaperFlight(origin_xy=(0, 0, 0)), ValueError, r"^origin_xy must have shape \(2,\)"),
        (lambda: PaperFlight(f_t=0.0), ValueError, "^f_t must be a finite number > 0 Hz"),
        (lambda: PaperFlight(takeoff_s=-1.0), ValueError, "^takeoff_s must be a finite number > 0 s"),
        (lambda: PaperFlight(hover_s="5"), TypeError, "hover_s"),
    ],
    ids=["loops-bool", "origin-shape", "f_t-zero", "takeoff-negative", "hover-str"],
)
def test_paper_flight_names_bad_input(factory, error, match: str) -> None:
    with pytest.raises(error, match=match):
        factory()


def test_paper_flight_takes_numpy_scalars() -> None:
    assert PaperFlight(loops=np.int64(2)).total_duration == pytest.approx(4 + 4 + 2 / 0.08 + 2 + 5)
