"""SMESO (eq. 30, docs/paper-notes.md#e1) and linear ESO on a synthetic double integrator, plus gain validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from hexa_gym.controllers import SMESO, LinearESO, ObserverGains

DT = 1.0 / 250.0
EPS = 0.03
RAMP_RATE = 1.0  # disturbance slope, (m/s^2)/s


def disturbance(t: float) -> float:
    """0 until 0.5 s, then a constant 0.5 m/s^2, then from 3 s a ramp of 1 m/s^2 per s."""
    if t < 0.5:
        return 0.0
    if t < 3.0:
        return 0.5
    return 0.5 + RAMP_RATE * (t - 3.0)


def simulate(observer: SMESO, duration: float = 5.0, fine: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """Six identical channels x_ddot = u + d(t) under u = -4 x - 4 x_dot - x3_hat, sampled at DT.

    Returns times and the estimation error ``x3_hat - d`` of channel 0 at each sample.
    """
    x, v = np.full(6, 0.2), np.zeros(6)
    u = np.zeros(6)
    observer.reset(x1=x.copy(), x2=v.copy())
    times, errors = [], []
    h = DT / fine
    for k in range(int(round(duration / DT))):
        t = k * DT
        if k > 0:
            observer.update(x.copy(), u)
        times.append(t)
        errors.append(observer.x3_hat[0] - disturbance(t))
        u = -4.0 * x - 4.0 * v - observer.x3_hat
        for j in range(fine):  # exact for the held u, midpoint for d(t)
            a = u + disturbance(t + (j + 0.5) * h)
            x = x + v * h + 0.5 * a * h * h
            v = v + a * h
    return np.array(times), np.array(errors)


@pytest.mark.parametrize("kind", [SMESO, LinearESO], ids=["smeso", "linear"])
def test_constant_then_ramp_disturbance(kind: type[SMESO]) -> None:
    """Constant: error < 1e-3 m/s^2 within 0.5 s. Ramp: lag 3 eps r (linear theory) within 15 % after 1 s."""
    t, err = simulate(kind(ObserverGains(eps=EPS), DT))
    settled_const = (t >= 1.0) & (t < 3.0)
    assert np.max(np.abs(err[settled_const])) < 1e-3
    settled_ramp = t >= 4.0
    lag = 3.0 * EPS * RAMP_RATE  # steady x3 error for a ramp: beta2 / beta3 * r
    assert_allclose(-err[settled_ramp], lag, rtol=0.15)


def test_discrete_poles_are_stable_at_any_rate() -> None:
    for eps in (1e-3, 0.01, 0.03, 1.0):
        for dt in (1e-3, 4e-3, 0.05):
            obs = LinearESO(ObserverGains(eps=eps, k=(1e-4, 2e-4, 3e-4)), dt)
            assert_allclose(np.abs(obs.discrete_poles()), math.exp(-dt / eps), rtol=1e-3, atol=1e-4)
            assert np.all(np.abs(obs.discrete_poles()) < 1.0)


def test_default_gains_triple_pole() -> None:
    g = ObserverGains()
    assert g.beta == pytest.approx((3 / EPS, 3 / EPS**2, 1 / EPS**3))
    assert_allclose(g.poles(), -1.0 / EPS, rtol=1e-3)
    assert ObserverGains(coefficients=(6.0, 11.0, 6.0), eps=0.1).poles().real.max() < 0.0  # user coefficients


def test_yaw_wrap_does_not_kick_the_estimate() -> None:
    obs = SMESO(dt=DT)
    yaw = math.pi - 0.01
    obs.reset(x1=[0, 0, 0, 0, 0, yaw], x2=[0, 0, 0, 0, 0, 1.0])
    for _ in range(10):  # turning at 1 rad/s through +-pi
        yaw = (yaw + DT + math.pi) % (2 * math.pi) - math.pi
        obs.update([0, 0, 0, 0, 0, yaw], np.zeros(6))
    assert abs(obs.x2_hat[5] - 1.0) < 1e-6
    assert abs(obs.x3_hat[5]) < 1e-3
    assert -math.pi <= obs.x1_hat[5] < math.pi


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"eps": 0.0}, "eps must be"),
        ({"eps": -0.1}, "eps must be"),
        ({"eps": float("nan")}, "eps must be"),
        ({"k": (0.2, 0.1, 0.3)}, "k1 < k2 < k3"),
        ({"k": (0.1, 0.1, 0.3)}, "k1 < k2 < k3"),
        ({"k": (0.0, 0.1, 0.3)}, "k1 < k2 < k3"),
        ({"k": (1.0, 2.0, 50.0)}, "k3 < 1/eps"),
        ({"coefficients": (1.0, 1.0, 1.0)}, "non-Hurwitz"),  # the paper's eps^-j (docs/paper-notes.md#e1)
        ({"coefficients": (3.0, -3.0, 1.0)}, "non-Hurwitz"),
        ({"substeps": 0}, "substeps"),
        ({"boundary_layer": -1.0}, "boundary_layer"),
    ],
    ids=lambda v: str(v),
)
def test_bad_gains_raise(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        ObserverGains(**kwargs)


def test_too_thin_boundary_layer_raises() -> None:
    with pytest.raises(ValueError, match="too thin"):
        SMESO(ObserverGains(k=(1.0, 2.0, 3.0), boundary_layer=1e-3), dt=DT)
    SMESO(ObserverGains(k=(1.0, 2.0, 3.0), boundary_layer=1e-3, substeps=8), dt=DT)  # finer steps fix it
    with pytest.raises(ValueError, match="dt must be"):
        SMESO(dt=0.0)
