"""The pure motor and termination kernels shared by both engines: one state (floats) and a batch (arrays)."""

from __future__ import annotations

import math

import numpy as np
from numpy.testing import assert_allclose

from hexa_gym.model.motor import motor_decays, rotor_speed_step, rotor_thrust
from hexa_gym.task.termination import REASONS, crash_codes, crash_flags, crash_reason

BOUNDS = [[-10.0, 10.0], [-10.0, 10.0], [-1.0, 20.0]]


def test_motor_lag_is_the_exact_first_order_response():
    """n steps of dt under a held command give c + (w0 - c) exp(-n dt / tau), rising and falling."""
    up, down = motor_decays(1e-3, 0.0125, 0.025)
    w_up, w_down = 0.0, 1000.0
    for _ in range(25):
        w_up = rotor_speed_step(w_up, 800.0, up, down)
        w_down = rotor_speed_step(w_down, 200.0, up, down)
    assert_allclose(w_up, 800.0 * (1 - math.exp(-0.025 / 0.0125)), rtol=1e-12)
    assert_allclose(w_down, 200.0 + 800.0 * math.exp(-0.025 / 0.025), rtol=1e-12)
    batch = rotor_speed_step(np.array([0.0, 1000.0]), np.array([800.0, 200.0]), up, down)
    assert_allclose(batch, [rotor_speed_step(0.0, 800.0, up, down), rotor_speed_step(1000.0, 200.0, up, down)])
    assert rotor_thrust(2e-6, 500.0) == 2e-6 * 500.0**2


def test_crash_rule_for_one_state_and_a_batch():
    cases = [  # x, y, z, phi, theta, took_off -> reason, took_off_now
        ((0, 0, 1.0, 0.0, 0.0, True), None, True),
        ((0, 0, 1.0, 1.2, 0.0, True), "tilt", True),
        ((11, 0, 1.0, 0.0, 0.0, True), "out_of_bounds", True),
        ((0, 0, 0.11, 0.0, 0.0, True), "ground_impact", True),
        ((0, 0, 0.11, 0.0, 0.0, False), None, False),
        ((0, 0, 0.25, 0.0, 0.0, False), None, True),
    ]
    max_tilt = math.radians(60)
    for (x, y, z, phi, theta, took), reason, took_now in cases:
        t, o, i, now = crash_flags(float(x), float(y), z, phi, theta, BOUNDS, max_tilt, took)
        assert crash_reason(t, o, i) == reason and now is took_now
    cols = np.array([c[0] for c in cases], dtype=float).T
    t, o, i, now = crash_flags(*cols[:5], BOUNDS, max_tilt, cols[5].astype(bool))
    assert [REASONS[c] for c in crash_codes(t, o, i)] == [c[1] for c in cases]
    assert now.tolist() == [c[2] for c in cases]
