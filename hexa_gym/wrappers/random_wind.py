"""Random wind and payload episodes: eq. 41's shear, eq. 42's blow and a payload force, each drawn at every reset.

The residual's training distribution (:mod:`hexa_gym.rl.training`), and a reusable wrapper of its own: each episode
draws, for each of the three disturbances, whether it is present, its amplitude, its phase and its time window
(:class:`WindPayloadEpisode`), and the force is :func:`wind_payload_force`, a sum of the schedules' own
:func:`~hexa_gym.wrappers.schedules.wind_shear_force`, :func:`~hexa_gym.wrappers.schedules.wind_blow_force` and
:func:`~hexa_gym.wrappers.schedules.payload_force`. The draws come from the wrapper's own stream
(:mod:`hexa_gym.wrappers.base`); the batched twin is :class:`hexa_gym.wrappers.vector.VectorRandomWindAndPayload`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexa_gym.protocol import State
from hexa_gym.validation import MAX_FORCE_N, check_range
from hexa_gym.wrappers.base import ZERO3, WrenchWrapper
from hexa_gym.wrappers.schedules import payload_force, wind_blow_force, wind_shear_force

Array = NDArray[np.float64]


@dataclass
class WindPayloadEpisode:
    """One episode of :class:`RandomWindAndPayload` (one vehicle: the shapes below; N vehicles: a leading N axis).

    Amplitudes in N (``shear_amp``, ``blow_amp`` (2,): x, y; ``payload_n`` (): downward, <= 0), phases in rad,
    window starts and durations in s (()).
    """

    shear_amp: Array
    shear_phase: Array
    shear_start: Array
    shear_duration: Array
    blow_amp: Array
    blow_phase: Array
    blow_start: Array
    blow_duration: Array
    payload_n: Array
    payload_start: Array
    payload_duration: Array

    @classmethod
    def draw(
        cls, rng: np.random.Generator, max_wind_n: float, max_payload_n: float, p: float, horizon_s: float
    ) -> WindPayloadEpisode:
        """Each disturbance present with probability ``p``; amplitudes, phases and windows uniform (a window
        starts in [0, 0.7 horizon_s] and lasts [1, horizon_s] s)."""

        def window() -> tuple[Array, Array]:
            start = rng.uniform(0.0, 0.7 * horizon_s)
            return np.asarray(start), np.asarray(rng.uniform(1.0, horizon_s))

        on = rng.uniform(size=3) < p
        shear_amp = rng.uniform(-max_wind_n, max_wind_n, 2) * on[0]
        shear_phase = np.asarray(rng.uniform(0, 2 * math.pi))
        shear_start, shear_duration = window()
        blow_amp = rng.uniform(-max_wind_n, max_wind_n, 2) * on[1]
        blow_phase = np.asarray(rng.uniform(0, 2 * math.pi))
        blow_start, blow_duration = window()
        payload_n = np.asarray(-rng.uniform(0, max_payload_n) * on[2])
        payload_start, payload_duration = window()
        return cls(
            shear_amp, shear_phase, shear_start, shear_duration, blow_amp, blow_phase, blow_start, blow_duration,
            payload_n, payload_start, payload_duration,
        )  # fmt: skip

    @classmethod
    def stack(cls, episodes: list[WindPayloadEpisode]) -> WindPayloadEpisode:
        """N vehicles' episodes as one with a leading N axis."""
        return cls(**{f.name: np.stack([getattr(e, f.name) for e in episodes]) for f in fields(cls)})


def wind_payload_force(t: ArrayLike, ep: WindPayloadEpisode) -> Array:
    """World force in N at time ``t`` s: eq. 41's shear and eq. 42's blow at their own amplitude, phase and window,
    plus the payload in its window. ``t`` () with ``ep`` of one vehicle gives (3,); ``t`` (N,) with ``ep`` of N
    vehicles gives (N, 3)."""
    shear = wind_shear_force(t, ep.shear_amp, ep.shear_start, ep.shear_duration, phase=ep.shear_phase)
    blow = wind_blow_force(t, ep.blow_amp, ep.blow_start, ep.blow_duration, phase=ep.blow_phase)
    return shear + blow + payload_force(t, ep.payload_start, ep.payload_duration, ep.payload_n)


def check_wind_payload(max_wind_n: Any, max_payload_n: Any, p: Any, horizon_s: Any) -> tuple[float, ...]:
    """The checked ``(max_wind_n, max_payload_n, horizon_s, p)`` of :class:`RandomWindAndPayload` and its twin."""
    return (
        check_range("max_wind_n", max_wind_n, 0.0, MAX_FORCE_N, "N"),
        check_range("max_payload_n", max_payload_n, 0.0, MAX_FORCE_N, "N"),
        check_range("horizon_s", horizon_s, 1.0, 1e6, "s"),  # windows last at least 1 s
        check_range("p", p, 0.0, 1.0),
    )


class RandomWindAndPayload(WrenchWrapper, gym.utils.RecordConstructorArgs):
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

    Examples
    --------
    >>> import gymnasium as gym
    >>> import hexa_gym
    >>> from hexa_gym.wrappers import RandomWindAndPayload
    >>> env = RandomWindAndPayload(gym.make("TiltedHexarotor-v0"), max_wind_n=1.0, p=1.0)
    >>> obs, info = env.reset(seed=0)   # the same seed draws the same episode
    """

    uses_state = False
    requires = ("sim_time", "set_external_wrench")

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
        self.max_wind_n, self.max_payload_n, self.horizon_s, self.p = check_wind_payload(
            max_wind_n, max_payload_n, p, horizon_s
        )
        self.episode: WindPayloadEpisode | None = None
        """This episode's draw (None before the first reset)."""

    def on_reset(self) -> dict[str, Any]:
        self.episode = WindPayloadEpisode.draw(self.rng, self.max_wind_n, self.max_payload_n, self.p, self.horizon_s)
        return {}

    def wrench(self, t: float, state: State | None) -> tuple[Array, Array]:
        if self.episode is None:
            return np.zeros(3), ZERO3
        return wind_payload_force(t, self.episode), ZERO3
