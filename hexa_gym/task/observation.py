"""Layout of the ``TiltedHexarotor-v0`` observation, with named accessors.

The observation is a flat float64 vector of length 30:

============  =======  ====================================================  ==========
slice         length   content                                               unit
============  =======  ====================================================  ==========
``X1``        6        state x1: position (x, y, z), Euler (phi, theta, psi)  m, rad
``X2``        6        state x2: their time derivatives                        m/s, rad/s
``REF_POSE``  6        reference pose x1d                                      m, rad
``REF_VEL``   6        reference velocity x2d                                  m/s, rad/s
``REF_ACC``   6        reference acceleration x2d-dot                          m/s^2, rad/s^2
============  =======  ====================================================  ==========

Use :func:`split_observation` (or the slices below) rather than bare indices::

    o = split_observation(obs)
    position_error = o.ref_pose[:3] - o.position
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

OBS_SIZE = 30
X1 = slice(0, 6)
X2 = slice(6, 12)
REF_POSE = slice(12, 18)
REF_VEL = slice(18, 24)
REF_ACC = slice(24, 30)
POSITION = slice(0, 3)
EULER = slice(3, 6)
VELOCITY = slice(6, 9)
EULER_RATES = slice(9, 12)

FIELD_NAMES: tuple[str, ...] = tuple(
    [f"{q}" for q in ("x", "y", "z", "phi", "theta", "psi")]
    + [f"d{q}" for q in ("x", "y", "z", "phi", "theta", "psi")]
    + [f"ref_{q}" for q in ("x", "y", "z", "phi", "theta", "psi")]
    + [f"ref_d{q}" for q in ("x", "y", "z", "phi", "theta", "psi")]
    + [f"ref_dd{q}" for q in ("x", "y", "z", "phi", "theta", "psi")]
)
"""Name of each observation entry, in order."""


@dataclass(frozen=True)
class Observation:
    """A split observation (views into the flat vector, no copies).

    Attributes
    ----------
    x1, x2:
        State (pose, pose rates), shape (6,) each.
    ref_pose, ref_vel, ref_acc:
        Reference pose, velocity, acceleration, shape (6,) each.
    """

    x1: Array
    x2: Array
    ref_pose: Array
    ref_vel: Array
    ref_acc: Array

    @property
    def position(self) -> Array:
        return self.x1[:3]

    @property
    def euler(self) -> Array:
        return self.x1[3:]

    @property
    def velocity(self) -> Array:
        return self.x2[:3]

    @property
    def euler_rates(self) -> Array:
        return self.x2[3:]


def split_observation(obs: ArrayLike) -> Observation:
    """Split a flat observation of shape (30,) into named parts.

    Raises ``ValueError`` for the wrong shape or a non-finite entry.
    """
    o = np.asarray(obs, dtype=float)
    if o.shape != (OBS_SIZE,):
        raise ValueError(f"observation must have shape ({OBS_SIZE},), got {o.shape}")
    if not np.all(np.isfinite(o)):
        bad = [FIELD_NAMES[i] for i in np.flatnonzero(~np.isfinite(o))]
        raise ValueError(f"observation has non-finite entries: {', '.join(bad)}")
    return Observation(o[X1], o[X2], o[REF_POSE], o[REF_VEL], o[REF_ACC])


def build_observation(
    x1: ArrayLike, x2: ArrayLike, ref_pose: ArrayLike, ref_vel: ArrayLike, ref_acc: ArrayLike
) -> Array:
    """Inverse of :func:`split_observation`: concatenate the parts into shape (30,)."""
    return np.concatenate([x1, x2, ref_pose, ref_vel, ref_acc]).astype(np.float64)
