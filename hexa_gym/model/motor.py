"""The rotor model of ``TiltedHexarotor-v0``: a first-order speed lag and a quadratic thrust.

Each rotor's speed ``w`` (rad/s) follows its command ``c`` with the time constant ``tau_up`` while rising
and ``tau_down`` while falling. For a command held over a physics step ``dt`` the exact solution is

.. math::  w \\leftarrow c + (w - c)\\, e^{-dt / \\tau}

and the rotor gives the thrust ``k_f e w^2`` (N) along its tilted axis, ``e`` in [0, 1] being its
effectiveness (1 healthy, 0 dead). Both engines (the PyBullet env and :mod:`hexa_gym.vector`) call these
functions, with plain floats per rotor or with arrays of any shape.

:func:`held_command_thrusts` runs the whole held-command response of one control step. For one vehicle's
rotors as lists of floats it spells the three formulas out in one plain-float loop (the PyBullet env's hot
path: it buys a fifth of an env step against the array code, ``experiments/fastpath_check.py``); for arrays it
calls them. ``tests/test_motor.py`` asserts that both paths give identical numbers.
"""

from __future__ import annotations

import math

import numpy as np


def motor_decays(physics_dt: float, tau_up, tau_down) -> tuple:
    """``(exp(-dt / tau_up), exp(-dt / tau_down))``: the per-step decay factors (floats or arrays, s)."""
    if isinstance(tau_up, (float, int)) and isinstance(tau_down, (float, int)):
        return math.exp(-physics_dt / tau_up), math.exp(-physics_dt / tau_down)
    return np.exp(-physics_dt / np.asarray(tau_up, float)), np.exp(-physics_dt / np.asarray(tau_down, float))


def lag_decay(speed, command, decay_up, decay_down):
    """The decay factor that applies: ``decay_up`` where the command is above the speed, else ``decay_down``.

    Under a held command the speed moves monotonically towards it, so the factor stays the same for every
    physics step of a control step. Floats give a float; arrays broadcast.
    """
    rising = command > speed
    if rising is True or rising is False:
        return decay_up if rising else decay_down
    return np.where(rising, decay_up, decay_down)


def first_order_lag(speed, command, decay):
    """``c + (w - c) decay``: the speed (rad/s) one physics step later, exact for a held command."""
    return command + (speed - command) * decay


def rotor_speed_step(speed, command, decay_up, decay_down):
    """Rotor speed (rad/s) one physics step after ``speed`` under a held ``command``: the exact first-order lag.

    ``decay_up`` / ``decay_down`` come from :func:`motor_decays`. Floats give a float; arrays broadcast.
    """
    return first_order_lag(speed, command, lag_decay(speed, command, decay_up, decay_down))


def rotor_thrust(gain, speed):
    """Thrust in N of a rotor at ``speed`` rad/s: ``gain w^2`` with ``gain = k_f * effectiveness`` (N s^2)."""
    return gain * speed * speed


def held_command_thrusts(speed, command, decay_up, decay_down, gain, steps: int) -> tuple[list, object]:
    """The rotor thrusts (N) at each of ``steps`` physics steps under a held ``command``, and the final speeds.

    Each step is :func:`rotor_speed_step` (the decay of :func:`lag_decay`, fixed over the held command) followed
    by :func:`rotor_thrust`. Returns ``(thrusts, speed)``: ``thrusts[k]`` is the thrust after step ``k + 1``.

    ``speed``, ``command`` and ``gain`` are lists of floats for one vehicle's rotors (a list per step comes
    back), or arrays that broadcast (an array per step). ``decay_up`` / ``decay_down`` are floats for lists.
    """
    if isinstance(speed, list):  # plain floats: the formulas below, spelled out without a call per rotor
        thrusts: list = [[] for _ in range(steps)]
        final = []
        for w, c, g in zip(speed, command, gain):
            d = decay_up if c > w else decay_down  # lag_decay
            for row in thrusts:
                w = c + (w - c) * d  # first_order_lag
                row.append(g * w * w)  # rotor_thrust
            final.append(w)
        return thrusts, final
    decay = lag_decay(speed, command, decay_up, decay_down)
    thrusts = []
    for _ in range(steps):
        speed = first_order_lag(speed, command, decay)
        thrusts.append(rotor_thrust(gain, speed))
    return thrusts, speed
