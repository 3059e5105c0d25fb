"""``GravityFeedforward``: the rotor speeds of the hover wrench at the measured attitude, the end-to-end policy's
action zero (:mod:`hexa_gym.rl.end_to_end`). Its own module so that :func:`hexa_gym.rl.policy.make_base` builds it
without importing the end-to-end policy.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexa_gym.controllers.policy_io import observation_batch
from hexa_gym.model.allocation import Allocator
from hexa_gym.model.params import DEFAULT_CONTROL_HZ, HexarotorParams
from hexa_gym.rl.features import world_to_body
from hexa_gym.task.observation import EULER, OBS_SIZE

Array = NDArray[np.float64]


class GravityFeedforward:
    """Rotor speeds of the hover wrench ``(R_b(eta)^T m g e_z, 0)`` at the measured attitude: the end-to-end
    policy's action zero. Not a controller: it reads no tracking error. SB3 ``predict`` signature.

    Parameters
    ----------
    params:
        Nominal airframe (mass, allocation); default :class:`HexarotorParams`.
    control_dt:
        Control period in s (kept for the residual machinery's integral and repeat).
    """

    name = "feedforward"

    def __init__(self, params: HexarotorParams | None = None, control_dt: float | None = None) -> None:
        self.params = params or HexarotorParams()
        self.control_dt = float(control_dt) if control_dt is not None else 1.0 / DEFAULT_CONTROL_HZ
        self.allocator = Allocator(self.params)
        self._weight = float(self.params.mass * self.params.g)

    @classmethod
    def from_env(cls, env: Any, **kwargs: Any) -> GravityFeedforward:
        """Matched to ``env.unwrapped``'s nominal params and control period."""
        base = env.unwrapped if hasattr(env, "unwrapped") else env
        kwargs.setdefault("params", getattr(base, "params", None))
        kwargs.setdefault("control_dt", float(base.control_dt))
        return cls(**kwargs)

    def reset(self) -> None:
        """Nothing to clear (no internal state)."""

    def predict(
        self,
        observation: ArrayLike,
        state: Any = None,
        episode_start: ArrayLike | None = None,
        deterministic: bool = True,
    ) -> tuple[Array, Any]:
        """Rotor speeds (rad/s) of the hover wrench for observations (30,) or (N, 30)."""
        batch, _, single = observation_batch(observation, episode_start)
        speeds = self.allocator.wrench_to_speeds(self.body_wrench(batch)).speeds
        return (speeds[0] if single else speeds), state

    def body_wrench(self, observation: ArrayLike) -> Array:
        """The hover wrench in body axes, (N, 6) for observations (N, 30): ``(R_b(eta)^T m g e_z, 0)`` (N, N m)."""
        batch = np.asarray(observation, dtype=np.float64).reshape(-1, OBS_SIZE)
        force = np.zeros((batch.shape[0], 3))
        force[:, 2] = self._weight
        wrench = np.zeros((batch.shape[0], 6))
        wrench[:, :3] = world_to_body(force, batch[:, EULER])
        return wrench
