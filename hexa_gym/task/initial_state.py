"""How an episode of ``TiltedHexarotor-v0`` starts: ``"air"``, ``"ground"`` or an explicit dict."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hexa_gym.model.params import GROUND_CLEARANCE, HexarotorParams
from hexa_gym.task.trajectories import Hover, Reference, sample_reference
from hexa_gym.validation import positive, real_array

Array = NDArray[np.float64]

DICT_KEYS = ("position", "euler", "velocity", "euler_rates", "rotor_speeds")


@dataclass(frozen=True)
class InitialState:
    """Position (m), Euler angles (rad), velocity (m/s), Euler rates (rad/s), shape (3,) each, and
    rotor speeds (rad/s), shape (n,)."""

    position: Array
    euler: Array
    velocity: Array
    euler_rates: Array
    rotor_speeds: Array


def check_spec(spec: Any) -> None:
    """Raise ``ValueError`` / ``TypeError`` unless ``spec`` is ``"air"``, ``"ground"`` or a dict of known keys.

    The values of a dict are checked by :func:`resolve`, which the env calls at construction.
    """
    if isinstance(spec, str):
        if spec not in ("air", "ground"):
            raise ValueError(f"initial_state must be 'air', 'ground' or a dict, got {spec!r}")
    elif isinstance(spec, dict):
        unknown = set(spec) - set(DICT_KEYS)
        if unknown:
            raise ValueError(
                f"initial_state has unknown keys {sorted(map(str, unknown))}; allowed: {sorted(DICT_KEYS)}"
            )
    else:
        raise TypeError(f"initial_state must be 'air', 'ground' or a dict, got {type(spec).__name__}")


def _above_ground(position: Array, what: str) -> Array:
    if position[2] < GROUND_CLEARANCE:
        raise ValueError(
            f"initial_state {what} starts at z = {float(position[2])!r} m, below the ground: the centre of mass rests at "
            f"z = {GROUND_CLEARANCE} m on the landing gear (use z >= {GROUND_CLEARANCE} or initial_state='ground')"
        )
    return position


def resolve(
    spec: str | dict[str, Any], ref: Reference, hover_speed: float, n_rotors: int, omega_max: float
) -> InitialState:
    """The concrete start for ``spec`` given the task's reference at t = 0.

    - ``"air"``: at the reference pose, at rest, rotors at ``hover_speed``;
    - ``"ground"``: on the ground below the reference position, level with the reference yaw, rotors stopped;
    - a dict: ``position``, ``euler``, ``velocity``, ``euler_rates`` (3 finite numbers each; defaults: the
      reference pose and rest) and ``rotor_speeds`` (``"hover"`` (default), ``"zero"`` or ``n_rotors`` speeds
      >= 0, clipped to ``omega_max``).

    Raises ``ValueError`` / ``TypeError`` naming the key for a bad value, and ``ValueError`` for a start
    below the ground (``z < GROUND_CLEARANCE``).
    """
    hover = np.full(n_rotors, hover_speed)
    zero3 = np.zeros(3)
    if spec == "air":
        position = _above_ground(ref.pose[:3].astype(float), "'air' (the task's position at t = 0)")
        return InitialState(position, ref.pose[3:].astype(float), zero3, zero3, hover)
    if spec == "ground":
        pos = np.array([ref.pose[0], ref.pose[1], GROUND_CLEARANCE])
        return InitialState(pos, np.array([0.0, 0.0, ref.pose[5]]), zero3, zero3, np.zeros(n_rotors))
    check_spec(spec)
    assert isinstance(spec, dict)
    parts = []
    for key, default in (
        ("position", ref.pose[:3]),
        ("euler", ref.pose[3:]),
        ("velocity", zero3),
        ("euler_rates", zero3),
    ):
        parts.append(real_array(f"initial_state[{key!r}] (3 finite numbers)", spec.get(key, default), (3,)))
    _above_ground(parts[0], "position")
    speeds = spec.get("rotor_speeds", "hover")
    if isinstance(speeds, str):
        if speeds not in ("hover", "zero"):
            raise ValueError(
                f"initial_state['rotor_speeds'] must be 'hover', 'zero' or {n_rotors} speeds, got {speeds!r}"
            )
        speeds_arr = hover if speeds == "hover" else np.zeros(n_rotors)
    else:
        speeds_arr = real_array(f"initial_state['rotor_speeds'] ({n_rotors} speeds >= 0 rad/s)", speeds, (n_rotors,))
        if np.any(speeds_arr < 0):
            raise ValueError(
                f"initial_state['rotor_speeds'] must be {n_rotors} finite speeds >= 0 rad/s, got {speeds!r}"
            )
        speeds_arr = np.minimum(speeds_arr, omega_max)
    return InitialState(*parts, rotor_speeds=speeds_arr)


def check_episode(
    task: Any, duration: Any, spec: Any, params: HexarotorParams, bounds: list[list[float]]
) -> tuple[Any, float]:
    """``(task, duration in s)`` after checking the task, the duration and the start ``spec``.

    ``task`` None is ``Hover((0, 0, 1))``; its reference at t = 0 must be finite, and the start it gives
    with ``spec`` must lie above the ground and inside ``bounds`` (m). Errors name the argument.
    """
    if task is None:
        task = Hover((0.0, 0.0, 1.0))
    if not callable(getattr(task, "sample", None)):
        raise TypeError(f"task must have a sample(t) -> Reference method, got {type(task).__name__}")
    seconds = positive("duration", duration, "s")
    check_spec(spec)
    init = resolve(spec, sample_reference(task, 0.0), params.hover_speed, params.n_rotors, params.omega_max)
    (x0, x1), (y0, y1), (z0, z1) = bounds
    x, y, z = init.position.tolist()
    if not (x0 <= x <= x1 and y0 <= y <= y1 and z0 <= z <= z1):
        raise ValueError(f"initial_state starts at {init.position.tolist()} m, outside bounds {bounds}")
    return task, seconds


def perturb(init: InitialState, noise: Array, rng: np.random.Generator) -> InitialState:
    """``init`` with uniform noise of half-widths ``noise = (m, rad)`` on position and Euler angles.

    Draws 3 uniforms from ``rng`` per non-zero half-width; the height never goes below the ground.
    """
    if not (noise[0] > 0 or noise[1] > 0):
        return init
    position, euler = init.position, init.euler
    if noise[0] > 0:
        position = position + rng.uniform(-1, 1, 3) * noise[0]
        position[2] = max(position[2], GROUND_CLEARANCE)
    if noise[1] > 0:
        euler = euler + rng.uniform(-1, 1, 3) * noise[1]
    return replace(init, position=position, euler=euler)
