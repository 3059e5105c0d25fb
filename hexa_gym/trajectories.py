"""Reference trajectories: any object with ``sample(t) -> Reference``.

A :class:`Reference` holds the desired pose, velocity and acceleration, each of shape (6,) in the
order (x, y, z, phi, theta, psi) and their derivatives (m, rad and per second). The env samples the
task's trajectory at every control step and puts the result in the observation.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Reference:
    """Desired pose (m, rad), velocity (m/s, rad/s), acceleration (m/s^2, rad/s^2), shape (6,) each."""

    pose: Array
    velocity: Array = field(default_factory=lambda: np.zeros(6))
    acceleration: Array = field(default_factory=lambda: np.zeros(6))


@runtime_checkable
class Trajectory(Protocol):
    """Anything that gives a :class:`Reference` at time ``t`` (s)."""

    def sample(self, t: float) -> Reference: ...


def _pose6(pose: ArrayLike, name: str = "pose") -> Array:
    arr = np.asarray(pose, dtype=float).reshape(-1)
    if arr.shape == (3,):
        arr = np.concatenate([arr, np.zeros(3)])
    if arr.shape != (6,) or not np.all(np.isfinite(arr)):
        raise ValueError(
            f"{name} must be 3 finite numbers (x, y, z in m) or 6 (plus phi, theta, psi in rad), got {pose!r}"
        )
    return arr


class Hover:
    """Hold one pose forever: zero velocity and acceleration.

    Parameters
    ----------
    pose:
        (x, y, z) in m, or (x, y, z, phi, theta, psi) with angles in rad.
    """

    def __init__(self, pose: ArrayLike = (0.0, 0.0, 1.0)) -> None:
        self.pose = _pose6(pose)
        self._reference = Reference(self.pose.copy(), np.zeros(6), np.zeros(6))

    def sample(self, t: float) -> Reference:
        return self._reference

    def __repr__(self) -> str:
        return f"Hover(pose={self.pose.tolist()})"
