"""The rotor model (hexa_gym.model.motor): the exact first-order lag, and one kernel for one vehicle and a batch."""

from __future__ import annotations

import math

import numpy as np
from numpy.testing import assert_allclose, assert_array_equal

from hexa_gym.model.motor import held_command_thrusts, motor_decays, rotor_speed_step, rotor_thrust


def test_held_command_follows_the_exponential_of_its_time_constant():
    """Under a held command the speed is c + (w0 - c) exp(-t / tau): tau_up rising, tau_down falling."""
    dt, tau_up, tau_down, steps = 1e-3, 0.0125, 0.025, 40
    up, down = motor_decays(dt, tau_up, tau_down)
    w0, c = [100.0, 900.0], [800.0, 200.0]
    thrusts, final = held_command_thrusts(w0, c, up, down, [2e-6, 3e-6], steps)
    t = steps * dt
    expected = [c[0] + (w0[0] - c[0]) * math.exp(-t / tau_up), c[1] + (w0[1] - c[1]) * math.exp(-t / tau_down)]
    assert_allclose(final, expected, rtol=1e-12)
    assert_allclose(thrusts[-1], [2e-6 * expected[0] ** 2, 3e-6 * expected[1] ** 2], rtol=1e-12)
    assert len(thrusts) == steps


def test_plain_float_path_gives_the_numbers_of_the_array_kernels():
    """The list path spells lag_decay, first_order_lag and rotor_thrust out; it must not drift from them."""
    rng = np.random.default_rng(12)
    for steps in (1, 4, 7):
        w = rng.uniform(0.0, 1500.0, (6, 50))
        c = rng.uniform(0.0, 1500.0, (6, 50))
        c[0, :5] = w[0, :5]  # a command equal to the speed (neither rising nor falling)
        gain = rng.uniform(1e-6, 1e-5, (6, 50))
        up, down = (float(v) for v in rng.uniform(0.5, 0.99, 2))
        arrays, speed = held_command_thrusts(w, c, up, down, gain, steps)
        for i in range(50):
            lists, final = held_command_thrusts(
                w[:, i].tolist(), c[:, i].tolist(), up, down, gain[:, i].tolist(), steps
            )
            assert_array_equal(final, speed[:, i])
            assert_array_equal(lists, [a[:, i] for a in arrays])
        # and the array path is the per-rotor kernels, step by step (the speed moves monotonically towards the
        # command, so rotor_speed_step, which picks the decay anew each step, picks the same one)
        step = w
        for k in range(steps):
            step = rotor_speed_step(step, c, up, down)
            assert_array_equal(arrays[k], rotor_thrust(gain, step))
