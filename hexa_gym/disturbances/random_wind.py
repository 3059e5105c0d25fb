"""Random wind and payload episodes: eq. 41's shear, eq. 42's blow and a payload force, each drawn at every reset.

The residual's training distribution (:mod:`hexa_gym.rl.training`), and a disturbance of its own: each episode
draws, for each of the three disturbances, whether it is present, its amplitude, its phase and its time window
(:class:`WindPayloadEpisode`), and the force is :func:`wind_payload_force`, a sum of
:func:`~hexa_gym.disturbances.schedules.wind_shear_force`, :func:`~hexa_gym.disturbances.schedules.wind_blow_force`
and :func:`~hexa_gym.disturbances.schedules.payload_force`. The draws come from the wrapper's own stream.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from hexa_gym.disturbances.base import Array, Step, set_fields, zero_wrench
from hexa_gym.disturbances.schedules import payload_force, wind_blow_force, wind_shear_force
from hexa_gym.validation import MAX_FORCE_N, check_range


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


@dataclass(frozen=True)
class RandomWindAndPayloadModel:
    """Eq. 41's shear, eq. 42's blow and a payload force, each present with probability ``p`` and drawn at every
    reset: amplitudes up to ``max_wind_n`` N per horizontal axis and ``max_payload_n`` N downwards, windows
    inside [0, ``horizon_s``] s (>= 1 s). Arguments, defaults and checks of ``RandomWindAndPayload`` and its twin.
    """

    max_wind_n: float = 1.0
    max_payload_n: float = 6.0
    p: float = 0.7
    horizon_s: float = 8.0
    name: ClassVar[str] = "RandomWindAndPayload"
    uses_state: ClassVar[bool] = False

    def __post_init__(self) -> None:
        set_fields(
            self,
            max_wind_n=check_range("max_wind_n", self.max_wind_n, 0.0, MAX_FORCE_N, "N"),
            max_payload_n=check_range("max_payload_n", self.max_payload_n, 0.0, MAX_FORCE_N, "N"),
            p=check_range("p", self.p, 0.0, 1.0),
            horizon_s=check_range("horizon_s", self.horizon_s, 1.0, 1e6, "s"),  # windows last at least 1 s
        )

    def draw(self, rng: np.random.Generator) -> WindPayloadEpisode:
        """One vehicle's episode from its generator."""
        return WindPayloadEpisode.draw(rng, self.max_wind_n, self.max_payload_n, self.p, self.horizon_s)

    def init(self, rng: Any, n: int | None = None) -> WindPayloadEpisode:
        """The episode of one vehicle (``rng`` a generator), or of n (``rng(i)``: vehicle i's), stacked."""
        if n is None:
            return self.draw(rng)
        return WindPayloadEpisode.stack([self.draw(rng(i)) for i in range(n)])

    def step(self, state: WindPayloadEpisode, t: ArrayLike, true_state: Any = None) -> Step:
        """The episode's force at ``t`` s (one time, or one per vehicle of a stacked episode)."""
        return state, wind_payload_force(t, state), zero_wrench(t), {}
