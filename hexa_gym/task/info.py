"""The ``info`` of ``TiltedHexarotor-v0``: one schema for both engines.

Every ``reset`` and ``step`` returns these keys (:data:`INFO_KEYS`), the truth that no controller may read:

=========================  ==================  ===========================================================
key                        one vehicle         meaning
=========================  ==================  ===========================================================
``sim_time``               float               s since the last reset
``external_force_world``   (3,)                the wrappers' summed external force, N, world frame
``external_torque_body``   (3,)                the wrappers' summed external torque, N m, body frame
``rotor_speeds``           (n,)                actual rotor speeds, rad/s
``rotor_commands``         (n,)                the commands the motors got, rad/s
``thrusts``                (n,)                rotor thrusts of the last physics sub-step, N
``saturated``              (n,) bool           rotors whose command sits at 0 or ``omega_max``
``n_clipped``              int                 speeds mode: entries the box changed; wrench mode: rotors at a limit
``crashed``                bool                the step ended the episode in a crash
``crash_reason``           str or None         :data:`hexa_gym.task.termination.REASONS`
=========================  ==================  ===========================================================

The vector engine returns the same keys with a leading axis of N, in Gymnasium's vector-info form: beside each
key ``k`` a bool mask ``_k`` of shape (N,) (every vehicle has every key, so the masks are all True).
"""

from __future__ import annotations

from typing import Any

import numpy as np

INFO_KEYS = (
    "sim_time",
    "external_force_world",
    "external_torque_body",
    "rotor_speeds",
    "rotor_commands",
    "thrusts",
    "saturated",
    "n_clipped",
    "crashed",
    "crash_reason",
)
"""The keys of every ``info``, in order."""


def step_info(
    sim_time: Any,
    external_force_world: Any,
    external_torque_body: Any,
    rotor_speeds: Any,
    rotor_commands: Any,
    thrusts: Any,
    saturated: Any,
    n_clipped: Any,
    crashed: Any,
    crash_reason: Any,
) -> dict[str, Any]:
    """The ``info`` dict of :data:`INFO_KEYS` from its values (one vehicle's, or a batch's with a leading N)."""
    return {
        "sim_time": sim_time,
        "external_force_world": external_force_world,
        "external_torque_body": external_torque_body,
        "rotor_speeds": rotor_speeds,
        "rotor_commands": rotor_commands,
        "thrusts": thrusts,
        "saturated": saturated,
        "n_clipped": n_clipped,
        "crashed": crashed,
        "crash_reason": crash_reason,
    }


def vector_info(num_envs: int, **values: Any) -> dict[str, Any]:
    """:func:`step_info` of a batch in Gymnasium's vector-info form: each key ``k`` with its mask ``_k`` (all True)."""
    info = step_info(**values)
    everyone = np.ones(num_envs, dtype=bool)
    info.update({f"_{k}": everyone for k in INFO_KEYS})
    return info
