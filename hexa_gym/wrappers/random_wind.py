"""Random wind and payload episodes as a wrapper: a shell over
:class:`hexa_gym.disturbances.random_wind.RandomWindAndPayloadModel` (each episode drawn at every reset from the
wrapper's own stream; the batched twin is :class:`hexa_gym.wrappers.vector.VectorRandomWindAndPayload`)."""

from __future__ import annotations

import gymnasium as gym

from hexa_gym.disturbances.random_wind import RandomWindAndPayloadModel, WindPayloadEpisode
from hexa_gym.wrappers.base import ModelWrapper

_DEFAULT = RandomWindAndPayloadModel()


class RandomWindAndPayload(ModelWrapper, gym.utils.RecordConstructorArgs):
    """Wind shear (eq. 41 shape), wind blow (eq. 42 shape) and a payload force, each with a random
    amplitude, phase and time window drawn at every reset (each present with probability ``p``).

    Parameters
    ----------
    env:
        Any env with ``sim_time`` and ``set_external_wrench`` (:mod:`hexa_gym.protocol`).
    max_wind_n:
        Largest horizontal amplitude per axis of shear and blow, N.
    max_payload_n:
        Largest downward payload force, N.
    p:
        Probability that each of the three disturbances is present in an episode.
    horizon_s:
        Windows are drawn inside [0, horizon_s] (>= 1 s).

    Examples
    --------
    >>> import gymnasium as gym
    >>> import hexa_gym
    >>> from hexa_gym.wrappers import RandomWindAndPayload
    >>> env = RandomWindAndPayload(gym.make("TiltedHexarotor-v0"), max_wind_n=1.0, p=1.0)
    >>> obs, info = env.reset(seed=0)   # the same seed draws the same episode
    """

    def __init__(
        self,
        env: gym.Env,
        max_wind_n: float = _DEFAULT.max_wind_n,
        max_payload_n: float = _DEFAULT.max_payload_n,
        p: float = _DEFAULT.p,
        horizon_s: float = _DEFAULT.horizon_s,
        source: str | None = None,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, max_wind_n=max_wind_n, max_payload_n=max_payload_n, p=p, horizon_s=horizon_s, source=source
        )
        ModelWrapper.__init__(self, env, RandomWindAndPayloadModel(max_wind_n, max_payload_n, p, horizon_s), source)

    @property
    def episode(self) -> WindPayloadEpisode | None:
        """This episode's draw (None before the first reset)."""
        return self.state
