"""Trajectories: analytic derivatives against finite differences, set points, eq. 40, feasibility (docs/paper-notes.md#e8)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from hexa_gym.task.trajectories import (
    Hover,
    Lemniscate,
    Piecewise,
    Reference,
    SetPoint,
    Trajectory,
    YawSetPoint,
    minimum_jerk,
)


def _check_derivatives(traj: Trajectory, times: np.ndarray, h: float = 1e-5, atol: float = 1e-5) -> None:
    for t in times:
        r, rp, rm = traj.sample(t), traj.sample(t + h), traj.sample(t - h)
        assert_allclose(r.velocity, (rp.pose - rm.pose) / (2 * h), atol=atol, err_msg=f"velocity at t={t}")
        assert_allclose(
            r.acceleration, (rp.velocity - rm.velocity) / (2 * h), atol=atol, err_msg=f"acceleration at t={t}"
        )


LEMNISCATES = {
    "paper": Lemniscate(),
    "flyable-ramped": Lemniscate(a=1.4, b=0.2, f_t=0.08, origin=(1.0, -1.0, 1.0), t0=2.0, duration=15.0, ramp=3.0),
    "no-climb": Lemniscate(a=2.0, b=0.0, f_t=0.2, ramp=1.0),
}


@pytest.mark.parametrize("name", LEMNISCATES)
def test_lemniscate_derivatives_match_finite_differences(name: str) -> None:
    traj = LEMNISCATES[name]
    times = np.linspace(0.013, 19.7, 61)
    _check_derivatives(traj, times, atol=2e-4 if name == "paper" else 2e-5)


def test_lemniscate_is_eq40() -> None:
    traj = Lemniscate(a=1.4, b=0.2, f_t=0.5)
    for t in (0.0, 0.3, 1.1, 2.7):
        th = 2 * math.pi * 0.5 * t
        d = 1 + math.sin(th) ** 2
        expected = [1.4 * math.cos(th) / d, 1.4 * math.sin(th) * math.cos(th) / d, 0.2 * t]
        assert_allclose(traj.sample(t).pose[:3], expected, atol=1e-12)
    assert_allclose(traj.start_pose[:3], [1.4, 0.0, 0.0], atol=1e-12)  # eq. 40 starts at (a, 0, 0)


def test_ramped_lemniscate_starts_and_ends_at_rest() -> None:
    traj = LEMNISCATES["flyable-ramped"]
    for t in (0.0, 2.0, 17.0, 30.0):
        assert_allclose(traj.sample(t).velocity, 0.0, atol=1e-12)
        assert_allclose(traj.sample(t).acceleration, 0.0, atol=1e-12)
    assert_allclose(traj.sample(0.0).pose[:3], [2.4, -1.0, 1.0], atol=1e-12)


def test_feasibility_e8() -> None:
    """docs/paper-notes.md#e8. Eq. 40 is r(theta) = a (cos, sin cos) / (1 + sin^2) with theta = w t,
    w = 2 pi f_t. Near the tips (theta = 0) x = a (1 - 3 theta^2 / 2) + O(theta^4) and y = a theta + O(theta^3),
    so |dr/dtheta| = a and |d2r/dtheta2| = 3 a there, the maxima over the loop (at the crossing both
    are smaller: a / sqrt(2) and 0). Peak speed sqrt((a w)^2 + b^2), peak horizontal acceleration 3 a w^2."""
    paper = Lemniscate()  # a = 1.4 m, b = 0.2 m/s, f_t = 0.5 Hz
    w = 2 * math.pi * 0.5
    assert_allclose(paper.max_acceleration(), 3 * 1.4 * w**2, rtol=1e-6)  # 41.5 m/s^2
    assert_allclose(paper.max_speed(), math.hypot(1.4 * w, 0.2), rtol=1e-6)  # 4.4 m/s
    report = paper.feasibility()
    assert not report.feasible
    assert_allclose(report.tan_alpha_limit, 9.81 * math.tan(math.radians(20)))
    with pytest.raises(ValueError, match="weakest direction"):
        paper.check_feasible()
    slow = Lemniscate(f_t=0.08)
    assert_allclose(slow.max_acceleration(), 3 * 1.4 * (2 * math.pi * 0.08) ** 2, rtol=1e-6)  # 1.06 m/s^2
    assert slow.feasibility().feasible
    slow.check_feasible()


def test_set_point_minimum_jerk() -> None:
    traj = SetPoint((1.0, 2.0, 3.0, 0.0, 0.0, 3.0), start=(0.0, 0.0, 1.0, 0.0, 0.0, -3.0), duration=4.0, t0=1.0)
    assert_allclose(traj.sample(0.5).pose, [0, 0, 1, 0, 0, -3])
    assert_allclose(traj.sample(5.0).pose, [1, 2, 3, 0, 0, 3])
    mid = traj.sample(3.0).pose
    assert_allclose(mid[:3], [0.5, 1.0, 2.0])
    assert abs(abs(mid[5]) - math.pi) < 1e-9  # yaw goes the short way, through +-pi
    _check_derivatives(traj, np.linspace(1.01, 4.99, 23))
    assert traj.sample(10.0) is traj.sample(11.0)  # constant Reference object: the env caches it
    assert minimum_jerk(0.5) == (0.5, 1.875, 0.0)


def test_yaw_set_point_and_hover() -> None:
    traj = YawSetPoint((0.0, 0.0, 2.0), math.radians(10.0))
    assert_allclose(traj.sample(3.0).pose, [0, 0, 2, 0, 0, math.radians(10.0)])
    assert isinstance(traj, Trajectory) and isinstance(Hover(), Trajectory)
    assert isinstance(traj.sample(0.0), Reference)


@pytest.mark.parametrize(
    ("factory", "match"),
    [
        (lambda: Lemniscate(f_t=0.0), "f_t"),
        (lambda: Lemniscate(a=-1.0), "a must"),
        (lambda: Lemniscate(duration=1.0, ramp=1.0), "twice the ramp"),
        (lambda: SetPoint((0, 0)), "pose"),
        (lambda: SetPoint((0, 0, 1), start=(0, 0, 0), duration=-1.0), "duration"),
        (lambda: Piecewise([(1.0, Hover())]), "begin at 0"),
    ],
    ids=["f_t", "a", "ramp", "pose", "duration", "piecewise"],
)
def test_bad_input(factory, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        factory()


@pytest.mark.parametrize(
    ("factory", "error", "match"),
    [
        (lambda: Lemniscate(a="x"), TypeError, "^a must be a finite number > 0 m"),
        (lambda: Lemniscate(yaw=1j), TypeError, "^yaw must be"),
        (lambda: SetPoint("abc"), TypeError, "^pose must hold real numbers"),
        (lambda: SetPoint((0, 0, math.nan)), ValueError, "^pose must be 3 finite numbers"),
        (lambda: SetPoint((0, 0, 1), duration="2"), TypeError, "^duration must be a finite number >= 0 s"),
    ],
    ids=["a-str", "yaw-complex", "pose-str", "pose-nan", "duration-str"],
)
def test_non_numbers_are_named(factory, error, match: str) -> None:
    with pytest.raises(error, match=match):
        factory()


def test_numpy_scalars_are_numbers() -> None:
    lem = Lemniscate(a=np.float32(1.4), f_t=np.float64(0.08), duration=np.int64(20))
    assert (lem.a, lem.duration) == (pytest.approx(1.4), 20.0)
