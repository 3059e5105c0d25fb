"""What every disturbance of :mod:`hexa_gym.disturbances` is made of, engine-free.

A disturbance is a frozen parameter dataclass (``WindShearModel``, ``DrydenWindModel``...): the one place
where its arguments, their defaults and their checks live. The single-env wrapper (:mod:`hexa_gym.wrappers`)
and its vector twin (:mod:`hexa_gym.wrappers.vector`) both build it from their arguments, so the two cannot
drift. A disturbance that sets an external wrench has two methods:

``init(rng, n) -> state``
    the state of a fresh episode. ``n`` is ``None`` for one vehicle without a batch axis (``rng`` then is
    the wrapper's generator) or the number of vehicles (``rng(i)`` then is vehicle ``i``'s generator);
    draws come only from these streams, each vehicle's in the order one vehicle draws them.
``step(state, t, true_state) -> (state, force, torque, detail)``
    the wrench for the control step starting at ``t`` (s; a number, or (n,) times), given the true state
    (a :class:`~hexa_gym.protocol.State`, batched for ``n`` vehicles; ``None`` when ``uses_state`` is
    False). ``force`` (N, world) and ``torque`` (N m, body) have the shape of ``t`` plus (3,); ``detail``
    holds the entries the wrapper reports under ``info["disturbance"]["sources"][source]``.

The airframe disturbances (payload mass, motor fault, parameter randomization, model mismatch) change the
params or the rotor effectiveness instead of setting a wrench; their dataclasses hold the arguments and
checks, and pure functions compute the change (:mod:`hexa_gym.disturbances.airframe`). Sensing is an
observation transform (:mod:`hexa_gym.disturbances.sensor_noise`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]
Step = tuple[Any, Array, Array, dict[str, Any]]
"""What ``step`` returns: ``(state, force_world (..., 3) N, torque_body (..., 3) N m, detail)``."""

ZERO3: Array = np.zeros(3)
ZERO3.setflags(write=False)


def is_scalar(t: Any) -> bool:
    """True for one time (a float or a 0-d value), False for an array of times."""
    return type(t) is float or np.ndim(t) == 0


def zero_wrench(t: ArrayLike) -> Array:
    """Zeros of shape ``t.shape + (3,)``: (3,) (read-only) for one time, (n, 3) for n times."""
    return ZERO3 if is_scalar(t) else np.zeros(np.shape(t) + (3,))


def set_fields(obj: Any, **values: Any) -> None:
    """Store checked values on a frozen dataclass from its ``__post_init__``."""
    for name, value in values.items():
        object.__setattr__(obj, name, value)
