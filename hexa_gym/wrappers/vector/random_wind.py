"""Random wind and payload episodes on every vehicle: the batched :class:`~hexa_gym.wrappers.RandomWindAndPayload`."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from hexa_gym.wrappers.random_wind import WindPayloadEpisode, check_wind_payload, wind_payload_force
from hexa_gym.wrappers.vector.base import VectorDisturbance


class VectorRandomWindAndPayload(VectorDisturbance):
    """The batched :class:`~hexa_gym.wrappers.RandomWindAndPayload` (same arguments): each vehicle draws its own
    episode at its reset, from its own stream of this wrapper (:mod:`hexa_gym.wrappers.vector.base`), and feels
    :func:`~hexa_gym.wrappers.random_wind.wind_payload_force` at its own ``sim_time``, so vehicle ``i`` of
    ``reset(seed=s)`` feels what a single env reset with ``seed=s + i`` feels."""

    twin = "RandomWindAndPayload"
    requires = ("sim_time", "set_external_wrench")

    def __init__(
        self,
        env: Any,
        max_wind_n: float = 1.0,
        max_payload_n: float = 6.0,
        p: float = 0.7,
        horizon_s: float = 8.0,
        source: str | None = None,
    ) -> None:
        super().__init__(env, source)
        self.max_wind_n, self.max_payload_n, self.horizon_s, self.p = check_wind_payload(
            max_wind_n, max_payload_n, p, horizon_s
        )
        n = len(self.pending)
        self._episodes = [WindPayloadEpisode.draw(np.random.default_rng(0), 0.0, 0.0, 0.0, 1.0)] * n  # no force
        self._batch = WindPayloadEpisode.stack(self._episodes)

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        for i in ids.tolist():
            self._episodes[i] = WindPayloadEpisode.draw(
                self.rng(i), self.max_wind_n, self.max_payload_n, self.p, self.horizon_s
            )
        if len(ids):
            self._batch = WindPayloadEpisode.stack(self._episodes)

    def apply(self) -> None:
        self.set_wrench(wind_payload_force(np.asarray(self.base.sim_time, dtype=float), self._batch))
