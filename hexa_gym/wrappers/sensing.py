"""Sensor noise on the measured state of the observation (never on the reference)."""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike

from hexa_gym.observation import X1, X2
from hexa_gym.wrappers.base import Array, DisturbanceMixin, add_disturbance_info

DEFAULT_STD_X1 = (0.01, 0.01, 0.01, 0.005, 0.005, 0.005)
"""Default noise std of x1 = (position m, Euler angles rad)."""
DEFAULT_STD_X2 = (0.05, 0.05, 0.05, 0.02, 0.02, 0.02)
"""Default noise std of x2 = (velocity m/s, Euler rates rad/s)."""


def _check6(name: str, value: ArrayLike, unit: str, nonnegative: bool) -> Array:
    v = np.asarray(value, dtype=float)
    if v.ndim == 0:
        v = np.full(6, float(v))
    if v.shape != (6,):
        raise ValueError(f"{name} must be a scalar or have shape (6,) ({unit}), got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite ({unit}), got {v.tolist()}")
    if nonnegative and np.any(v < 0):
        raise ValueError(f"{name} must be in [0, inf) ({unit}), got {v.tolist()}")
    return v


class SensorNoise(DisturbanceMixin, gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Gaussian noise and an optional constant bias on the measured x1 and x2 of the observation.

    Only the entries ``observation.X1`` (position m, Euler angles rad) and ``observation.X2``
    (velocity m/s, Euler rates rad/s) change; the reference part is never touched. The noise is
    drawn from ``env.unwrapped.np_random``, so the same seed gives the same noise.

    Parameters
    ----------
    env:
        An env whose ``unwrapped`` implements :mod:`hexa_gym.protocol` and whose observation
        follows :mod:`hexa_gym.observation` (at least its first 12 entries: x1, x2).
    std_x1, std_x2:
        Noise standard deviations, scalar or shape (6,), in the units above (>= 0).
    bias_x1, bias_x2:
        Constant offsets added to every measurement, scalar or shape (6,), same units.
    source:
        Key of this wrapper in ``info["disturbance"]["sources"]`` (default ``"SensorNoise"``),
        where ``"noise"`` (12,) is the total offset (noise + bias) added to x1, x2 this step.

    Example
    -------
    >>> import gymnasium as gym, hexa_gym
    >>> from hexa_gym.wrappers import SensorNoise
    >>> env = SensorNoise(gym.make("TiltedHexarotor-v0"), std_x1=0.005, std_x2=0.02, bias_x1=(0, 0, 0.01, 0, 0, 0))
    >>> obs, info = env.reset(seed=0)
    """

    def __init__(
        self,
        env: gym.Env,
        std_x1: ArrayLike = DEFAULT_STD_X1,
        std_x2: ArrayLike = DEFAULT_STD_X2,
        bias_x1: ArrayLike = 0.0,
        bias_x2: ArrayLike = 0.0,
        source: str | None = None,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, std_x1=std_x1, std_x2=std_x2, bias_x1=bias_x1, bias_x2=bias_x2, source=source
        )
        gym.ObservationWrapper.__init__(self, env)
        self._init_disturbance(env, source)
        shape = getattr(env.observation_space, "shape", None)
        if shape is None or len(shape) != 1 or shape[0] < X2.stop:
            raise ValueError(
                f"SensorNoise needs a flat observation with x1, x2 in its first {X2.stop} entries "
                f"(hexa_gym.observation layout), got shape {shape}"
            )
        self._std = np.concatenate(
            [_check6("std_x1", std_x1, "m, rad", True), _check6("std_x2", std_x2, "m/s, rad/s", True)]
        )
        self._bias = np.concatenate(
            [_check6("bias_x1", bias_x1, "m, rad", False), _check6("bias_x2", bias_x2, "m/s, rad/s", False)]
        )
        self._last = np.zeros(X2.stop)

    def observation(self, observation: Any) -> Any:
        """Return a copy of ``observation`` with noise and bias added to x1 and x2."""
        out = np.array(observation, dtype=np.float64, copy=True)
        offset = self._bias + self._std * self.base.np_random.standard_normal(X2.stop)
        out[X1] += offset[X1]
        out[X2] += offset[X2]
        self._last = offset
        return out.astype(np.asarray(observation).dtype, copy=False)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        obs = self.observation(obs)
        return obs, add_disturbance_info(info, self.source, noise=self._last.copy())

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        obs = self.observation(obs)
        return obs, reward, terminated, truncated, add_disturbance_info(info, self.source, noise=self._last.copy())
