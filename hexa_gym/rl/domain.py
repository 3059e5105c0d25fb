"""Domain randomization for training the residual: random set points and random wind/payload episodes.

Everything is drawn from the env's ``np_random`` at reset, so a seed fixes the whole episode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from hexa_gym.protocol import State
from hexa_gym.trajectories import Hover
from hexa_gym.wrappers.base import WrenchWrapper

Array = NDArray[np.float64]


class RandomHoverTask(gym.Wrapper):
    """At each reset, pick a hover pose uniformly in a box (position m, yaw rad) and start there.

    The start is offset from the set point by up to ``start_offset_m`` so that the policy also
    sees transients.
    """

    def __init__(
        self,
        env: gym.Env,
        low: tuple[float, ...] = (-1.0, -1.0, 1.0),
        high: tuple[float, ...] = (1.0, 1.0, 3.0),
        max_yaw_rad: float = math.pi / 4,
        start_offset_m: float = 0.3,
    ) -> None:
        super().__init__(env)
        self.low, self.high = np.asarray(low, float), np.asarray(high, float)
        if self.low.shape != (3,) or self.high.shape != (3,) or np.any(self.low > self.high):
            raise ValueError(f"low and high must be 3 numbers each with low <= high, got {low!r}, {high!r}")
        self.max_yaw_rad = float(max_yaw_rad)
        self.start_offset_m = float(start_offset_m)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        self.env.reset(seed=seed)  # seeds np_random
        rng = self.env.unwrapped.np_random
        pos = rng.uniform(self.low, self.high)
        yaw = rng.uniform(-self.max_yaw_rad, self.max_yaw_rad)
        start = pos + rng.uniform(-1, 1, 3) * self.start_offset_m
        task = Hover([*pos, 0.0, 0.0, yaw])
        initial = {"position": start.tolist(), "euler": [0.0, 0.0, float(rng.uniform(-0.2, 0.2)) + yaw]}
        opts = dict(options or {}, task=task, initial_state=initial)
        return self.env.reset(options=opts)


@dataclass
class _Episode:
    shear_amp: Array
    shear_phase: float
    shear_window: tuple[float, float]
    blow_amp: Array
    blow_phase: float
    blow_window: tuple[float, float]
    payload_n: float
    payload_window: tuple[float, float]


class RandomWindAndPayload(WrenchWrapper):
    """Wind shear (eq. 41 shape), wind blow (eq. 42 shape) and a payload force, each with a random
    amplitude, phase and time window drawn at every reset (each present with probability ``p``).

    Parameters
    ----------
    env:
        Any env with the :mod:`hexa_gym.protocol`.
    max_wind_n:
        Largest horizontal amplitude per axis of shear and blow, N.
    max_payload_n:
        Largest downward payload force, N.
    p:
        Probability that each of the three disturbances is present in an episode.
    horizon_s:
        Windows are drawn inside [0, horizon_s].
    """

    uses_state = False

    def __init__(
        self,
        env: gym.Env,
        max_wind_n: float = 1.0,
        max_payload_n: float = 6.0,
        p: float = 0.7,
        horizon_s: float = 8.0,
        source: str | None = None,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, max_wind_n=max_wind_n, max_payload_n=max_payload_n, p=p, horizon_s=horizon_s, source=source
        )
        WrenchWrapper.__init__(self, env, source)
        for name, v in (("max_wind_n", max_wind_n), ("max_payload_n", max_payload_n), ("horizon_s", horizon_s)):
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        if not 0.0 <= p <= 1.0:
            raise ValueError(f"p must be in [0, 1], got {p!r}")
        self.max_wind_n, self.max_payload_n, self.p, self.horizon_s = max_wind_n, max_payload_n, p, horizon_s
        self._ep: _Episode | None = None

    def _window(self, rng: np.random.Generator) -> tuple[float, float]:
        start = rng.uniform(0.0, 0.7 * self.horizon_s)
        return start, start + rng.uniform(1.0, self.horizon_s)

    def on_reset(self) -> dict[str, Any]:
        rng = self.base.np_random
        on = rng.uniform(size=3) < self.p
        self._ep = _Episode(
            shear_amp=rng.uniform(-self.max_wind_n, self.max_wind_n, 2) * on[0],
            shear_phase=float(rng.uniform(0, 2 * math.pi)),
            shear_window=self._window(rng),
            blow_amp=rng.uniform(-self.max_wind_n, self.max_wind_n, 2) * on[1],
            blow_phase=float(rng.uniform(0, 2 * math.pi)),
            blow_window=self._window(rng),
            payload_n=-float(rng.uniform(0, self.max_payload_n)) * on[2],
            payload_window=self._window(rng),
        )
        return {}

    def wrench(self, t: float, state: State | None) -> tuple[Array, Array]:
        ep = self._ep
        force = np.zeros(3)
        if ep is None:
            return force, np.zeros(3)
        if ep.shear_window[0] <= t <= ep.shear_window[1]:
            s = t / 2 + ep.shear_phase
            force[:2] += ep.shear_amp * np.sign([math.cos(s), math.sin(s)])
        if ep.blow_window[0] <= t <= ep.blow_window[1]:
            s = t / 2 + ep.blow_phase
            force[:2] += ep.blow_amp * np.array([math.cos(s), math.sin(s)])
        if ep.payload_window[0] <= t <= ep.payload_window[1]:
            force[2] += ep.payload_n
        return force, np.zeros(3)
