"""The paper's force schedules as wrappers: wind shear (eq. 41), wind blow (eq. 42) and the payload force
(section 5.2). Shells over :mod:`hexa_gym.disturbances.schedules`, which holds the equations, the arguments,
their defaults and their checks; the general schedule of any wrench is
:class:`~hexa_gym.wrappers.wrench_schedule.WrenchSchedule`."""

from __future__ import annotations

import gymnasium as gym

from hexa_gym.disturbances.schedules import PayloadModel, WindBlowModel, WindShearModel
from hexa_gym.wrappers.base import ModelWrapper

_SHEAR, _BLOW = WindShearModel(), WindBlowModel()  # the defaults, read by the signatures below


class WindShear(ModelWrapper, gym.utils.RecordConstructorArgs):
    """Square-wave wind shear of eq. 41 as an external force in the world frame.

    Parameters
    ----------
    env:
        An env with ``sim_time`` and ``set_external_wrench`` (:mod:`hexa_gym.protocol`).
    amplitude:
        Force amplitude ``A`` in N, within +-1e6 N. Default 0.5 N, the paper's, sized for its
        2.1 kg hexarotor (2.4 % of its weight): scale it to your airframe.
    start, duration:
        The force acts on ``start <= t <= start + duration`` (s); default 31 s and 14 s.
    period:
        Period of the square waves in s (default 4 pi s, i.e. sign(cos(t/2))).
    source:
        Name of this wrapper's external-wrench source (default ``"WindShear"``).

    Example
    -------
    >>> import gymnasium as gym, hexa_gym
    >>> from hexa_gym.wrappers import WindShear
    >>> env = WindShear(gym.make("TiltedHexarotor-v0"))            # the paper's case
    >>> env = WindShear(env, amplitude=1.0, start=5.0, duration=3.0)  # stacks: forces add
    """

    def __init__(
        self,
        env: gym.Env,
        amplitude: float = _SHEAR.amplitude,
        start: float = _SHEAR.start,
        duration: float = _SHEAR.duration,
        period: float = _SHEAR.period,
        source: str | None = None,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, amplitude=amplitude, start=start, duration=duration, period=period, source=source
        )
        ModelWrapper.__init__(self, env, WindShearModel(amplitude, start, duration, period), source)


class WindBlow(ModelWrapper, gym.utils.RecordConstructorArgs):
    """Rotating wind blow of eq. 42 as an external force in the world frame.

    Parameters are those of :class:`WindShear`; the defaults are the paper's 0.5 N (sized for its
    2.1 kg hexarotor) on 22-32 s (``start=22``, ``duration=10``) with period 4 pi s.

    Example
    -------
    >>> import gymnasium as gym, hexa_gym
    >>> from hexa_gym.wrappers import WindBlow
    >>> env = WindBlow(gym.make("TiltedHexarotor-v0"), amplitude=0.5)
    >>> obs, info = env.reset(seed=0)
    >>> # after each env.step: info["disturbance"]["force_world"] is the summed force in N
    """

    def __init__(
        self,
        env: gym.Env,
        amplitude: float = _BLOW.amplitude,
        start: float = _BLOW.start,
        duration: float = _BLOW.duration,
        period: float = _BLOW.period,
        source: str | None = None,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, amplitude=amplitude, start=start, duration=duration, period=period, source=source
        )
        ModelWrapper.__init__(self, env, WindBlowModel(amplitude, start, duration, period), source)


class Payload(ModelWrapper, gym.utils.RecordConstructorArgs):
    """The paper's payload (section 5.2): a vertical force, by default -5 N for 12 s.

    This is a pure force in the world frame; :class:`~hexa_gym.wrappers.PayloadMass` instead
    changes the simulated mass (and optionally the centre of mass).

    Parameters
    ----------
    env:
        An env with ``sim_time`` and ``set_external_wrench`` (:mod:`hexa_gym.protocol`).
    start:
        Time the load is picked up, s.
    duration:
        How long it is carried, s (>= 0; default 12 s).
    force_z:
        Vertical force in N, world z, within +-1e6 N (default -5 N, i.e. downwards: the paper's
        load for its 2.1 kg hexarotor, a quarter of its weight; scale it to your airframe).
    source:
        Name of this wrapper's external-wrench source (default ``"Payload"``).

    Example
    -------
    >>> import gymnasium as gym, hexa_gym
    >>> from hexa_gym.wrappers import Payload
    >>> env = Payload(gym.make("TiltedHexarotor-v0"), start=15.0)   # -5 N on 15-27 s
    """

    def __init__(
        self,
        env: gym.Env,
        start: float,
        duration: float = PayloadModel.duration,
        force_z: float = PayloadModel.force_z,
        source: str | None = None,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, start=start, duration=duration, force_z=force_z, source=source)
        ModelWrapper.__init__(self, env, PayloadModel(start, duration, force_z), source)
