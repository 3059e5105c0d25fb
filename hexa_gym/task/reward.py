"""The reward of ``TiltedHexarotor-v0``: tracking error and control effort, per control step."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from hexa_gym.model.kinematics import wrap_angle
from hexa_gym.task.observation import REF_POSE, REF_VEL, VELOCITY, X1
from hexa_gym.validation import real

MAX_WEIGHT = 1e6
"""Largest reward weight: beyond it a tracking error of a flight's size no longer gives a finite reward in the
float32 buffers of RL libraries (3.4e38), and the weight is almost surely a units mistake."""


@dataclass(frozen=True)
class RewardWeights:
    """Weights of :func:`tracking_reward`, each in ``[0, MAX_WEIGHT]``. Units: per metre, per rad, per m/s."""

    alive: float = 1.0
    position: float = 1.0  # 1/m
    attitude: float = 0.3  # 1/rad
    velocity: float = 0.05  # s/m
    effort: float = 0.1
    crash: float = 10.0

    def __post_init__(self) -> None:
        for f in fields(self):
            what = f"a number in [0, {MAX_WEIGHT:g}]"
            value = real(f"RewardWeights.{f.name}", getattr(self, f.name), what)
            if not 0.0 <= value <= MAX_WEIGHT:
                raise ValueError(f"RewardWeights.{f.name} must be {what}, got {value!r}")
            object.__setattr__(self, f.name, value)

    @classmethod
    def coerce(cls, weights: RewardWeights | Mapping[str, Any] | None, name: str = "reward_weights") -> RewardWeights:
        """``weights`` as a :class:`RewardWeights`: None gives the defaults, a mapping overrides them by name."""
        if weights is None:
            return cls()
        if isinstance(weights, cls):
            return weights
        if isinstance(weights, Mapping):
            allowed = [f.name for f in fields(cls)]
            unknown = sorted(str(k) for k in weights if k not in allowed)
            if unknown:
                raise ValueError(f"{name} has unknown keys {unknown}; allowed: {allowed}")
            try:
                return cls(**weights)
            except (TypeError, ValueError) as exc:
                raise type(exc)(f"{name}: {exc}") from None
        raise TypeError(f"{name} must be a RewardWeights or a mapping of its fields, got {type(weights).__name__}")


def _hypot3(a, b, c):
    """Euclidean norm of arrays (a, b, c) without overflowing the squares (``math.hypot`` serves floats)."""
    return np.hypot(np.hypot(a, b), c)


def tracking_reward(
    obs: list[float], speeds: list[float], hover_speed: float, omega_max: float, weights: RewardWeights, crashed: bool
) -> float:
    """``alive - position |e_p| - attitude |e_eta| - velocity |e_v| - effort mean(u^2)``, minus ``crash``.

    Parameters
    ----------
    obs:
        The observation as a list of 30 floats (:mod:`hexa_gym.task.observation`); errors are reference minus
        state, the angle errors wrapped to (-pi, pi] (:func:`hexa_gym.model.kinematics.wrap_angle`). For a batch of N, an array of shape (30, N).
    speeds:
        Actual rotor speeds in rad/s; ``u = (w - hover_speed) / omega_max``. For a batch, shape (n, N).
    crashed:
        Subtract ``weights.crash`` (the step that terminates the episode); a bool array for a batch.

    One formula for one env (plain floats, the PyBullet env's hot path) and a batch (arrays,
    :mod:`hexa_gym.vector`, where each error is one operation on the rows of ``obs``); ``hover_speed`` may be an
    (N,) array. The norms do not overflow the squares (``hypot``).
    """
    if isinstance(obs[0], float):  # one vehicle: plain floats
        x, y, z, phi, theta, psi = obs[X1]
        rx, ry, rz, rphi, rtheta, rpsi = obs[REF_POSE]
        vx, vy, vz = obs[VELOCITY]
        rvx, rvy, rvz = obs[REF_VEL][:3]
        hypot, wrap = math.hypot, wrap_angle  # the one wrap, (-pi, pi]: plain floats through math
        position = hypot(rx - x, ry - y, rz - z)
        attitude = hypot(wrap(rphi - phi), wrap(rtheta - theta), wrap(rpsi - psi))
        velocity = hypot(rvx - vx, rvy - vy, rvz - vz)
        effort = sum([((w - hover_speed) / omega_max) ** 2 for w in speeds]) / len(speeds)
    else:  # a batch: (k, N) rows, each difference and the wrap one array operation (the same numbers per entry)
        e = obs[REF_POSE] - obs[X1]
        e_eta = wrap_angle(e[3:])
        e_v = obs[REF_VEL][:3] - obs[VELOCITY]
        position = _hypot3(e[0], e[1], e[2])
        attitude = _hypot3(e_eta[0], e_eta[1], e_eta[2])
        velocity = _hypot3(e_v[0], e_v[1], e_v[2])
        u = (speeds - hover_speed) / omega_max
        effort = (u * u).sum(axis=0) / len(u)
    r = (
        weights.alive
        - weights.position * position
        - weights.attitude * attitude
        - weights.velocity * velocity
        - weights.effort * effort
    )
    return r - weights.crash * crashed
