"""The action of ``TiltedHexarotor-v0``: its space, the check every ``step`` runs on it, and the rotor commands.

``action_mode="speeds"``: rotor speed commands in rad/s, ``Box(0, omega_max, (n,))``.
``action_mode="wrench"``: a body force (N) and torque (N m), ``Box(-w_max, w_max, (6,))`` with
``w_max`` the force ``n * max_thrust`` and the torque ``n * max_thrust * (L + sigma)``.

:func:`rotor_commands` turns a checked action into the rotor speed commands the motors get, and says which
rotors are saturated (a command at 0 or ``omega_max``, whoever clipped it).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from hexa_gym.model.allocation import Allocator
from hexa_gym.model.params import HexarotorParams


def action_space(params: HexarotorParams, mode: str) -> spaces.Box:
    """The float32 action box of ``mode`` for the nominal ``params``."""
    n = params.n_rotors
    if mode == "speeds":
        return spaces.Box(0.0, params.omega_max, (n,), np.float32)
    f_max = n * params.max_thrust
    t_max = f_max * (params.arm_length + params.sigma)
    high = np.array([f_max] * 3 + [t_max] * 3, dtype=np.float32)
    return spaces.Box(-high, high, dtype=np.float32)


def check_action(action: Any, size: int, mode: str) -> list[float]:
    """``action`` as ``size`` plain floats (the hot path: no copy beyond ``tolist``).

    ``TypeError`` for entries that are not real numbers (complex, bool, str, None), ``ValueError``
    for the wrong shape or a NaN/inf entry. Huge finite entries pass (the env clips them).
    """
    try:
        a = np.asarray(action)
    except ValueError as exc:  # ragged nesting
        raise ValueError(f"action must be {size} numbers, got {action!r} ({exc})") from None
    if a.dtype.kind not in "fiu":
        raise TypeError(f"action must hold real numbers, got dtype {a.dtype}: {action!r}")
    if a.shape != (size,):
        what = "rotor speeds in rad/s" if mode == "speeds" else "a body force (N) and torque (N m)"
        raise ValueError(f"action must have shape ({size},), {what}; got shape {a.shape}")
    values = a.tolist()
    if a.dtype.kind != "f":  # ints: the same floats a float64 array would give
        values = [float(v) for v in values]
    if not math.isfinite(sum(values)):  # fast path; the sum also overflows for huge finite entries
        bad = [i for i, v in enumerate(values) if not math.isfinite(v)]
        if bad:
            raise ValueError(f"action must be finite; entries {bad} are NaN or inf: {values}")
    return values


def rotor_commands(
    action: list[float], mode: str, omega_max: float, wrench_box: list[tuple[float, float]], allocator: Allocator
) -> tuple[list[float], int, NDArray[np.bool_] | None]:
    """``(commands, n_clipped, saturated)`` for an action checked by :func:`check_action`.

    ``"speeds"``: the commands are the action clipped to ``[0, omega_max]`` rad/s, ``n_clipped`` the entries
    changed. ``"wrench"``: the wrench is clipped to ``wrench_box`` (per axis ``(low, high)``, N and N m) and
    allocated by ``allocator`` (prioritised, saturation-aware; :mod:`hexa_gym.model.allocation`); ``n_clipped`` counts
    the rotors at a limit. ``saturated`` is the bool mask of rotors whose command sits at 0 or ``omega_max``,
    or None when none does (the common case: no array is built).
    """
    if mode == "speeds":
        commands = [0.0 if v < 0.0 else (omega_max if v > omega_max else v) for v in action]
        n_clipped = 0 if commands == action else sum(c != v for c, v in zip(commands, action))
    else:
        box = [lo if v < lo else (hi if v > hi else v) for v, (lo, hi) in zip(action, wrench_box)]  # no overflow
        commands = allocator.wrench_to_speeds(np.array(box)).speeds.tolist()
        n_clipped = sum(1 for v in commands if v <= 0.0 or v >= omega_max)
    if min(commands) > 0.0 and max(commands) < omega_max:
        return commands, n_clipped, None
    return commands, n_clipped, np.array([v <= 0.0 or v >= omega_max for v in commands])


def check_actions(actions: Any, num_envs: int, size: int) -> NDArray[np.float64]:
    """A batch of actions as a float64 array of shape ``(num_envs, size)``; the rules of :func:`check_action`.

    ``TypeError`` for entries that are not real numbers (complex, bool, str, None), ``ValueError`` for the wrong
    shape or a NaN/inf entry (naming the first ten as ``(env, entry)``).
    """
    try:
        raw = np.asarray(actions)
    except ValueError as exc:  # ragged nesting
        raise ValueError(f"actions must have shape ({num_envs}, {size}), got {actions!r:.200} ({exc})") from None
    if raw.dtype.kind not in "fiu":
        raise TypeError(f"actions must hold real numbers, got dtype {raw.dtype}")
    if raw.shape != (num_envs, size):
        raise ValueError(f"actions must have shape ({num_envs}, {size}), got {raw.shape}")
    a = raw.astype(np.float64, copy=False)
    if not np.isfinite(a.sum()) and not np.isfinite(a).all():  # a finite sum: every entry is finite
        bad = np.argwhere(~np.isfinite(a)).tolist()
        raise ValueError(f"actions must be finite; entries (env, entry) {bad[:10]} are NaN or inf")
    return a


def batch_rotor_commands(
    actions: NDArray[np.float64], mode: str, omega_max: float, box: spaces.Box, allocator: Allocator
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.bool_]]:
    """:func:`rotor_commands` for a batch checked by :func:`check_actions`: ``(commands (n, N), n_clipped (N,),
    saturated (N, n))``, vehicle by vehicle the same numbers (the speeds clipped, or the wrench clipped to ``box``
    and then allocated)."""
    if mode == "speeds":
        commands = np.clip(actions.T, 0.0, omega_max)  # (n, N)
        n_clipped = np.count_nonzero(commands != actions.T, axis=0)
    else:
        wrench = np.clip(actions, box.low.astype(np.float64), box.high.astype(np.float64))
        commands = allocator.wrench_to_speeds(wrench).speeds.T.copy()
    saturated = (commands <= 0.0) | (commands >= omega_max)  # (n, N)
    if mode != "speeds":
        n_clipped = np.count_nonzero(saturated, axis=0)
    return commands, n_clipped, saturated.T
