"""The reward of ``TiltedHexarotor-v0``: tracking error and control effort, per control step."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class RewardWeights:
    """Weights of :func:`tracking_reward`. Units: per metre, per rad, per m/s."""

    alive: float = 1.0
    position: float = 1.0  # 1/m
    attitude: float = 0.3  # 1/rad
    velocity: float = 0.05  # s/m
    effort: float = 0.1
    crash: float = 10.0


def tracking_reward(
    obs: list[float], speeds: list[float], hover_speed: float, omega_max: float, weights: RewardWeights, crashed: bool
) -> float:
    """``alive - position |e_p| - attitude |e_eta| - velocity |e_v| - effort mean(u^2)``, minus ``crash``.

    Parameters
    ----------
    obs:
        The observation as a list of 30 floats (:mod:`hexa_gym.observation`); errors are reference minus
        state, the yaw error wrapped to [-pi, pi). For a batch of N, an array of shape (30, N).
    speeds:
        Actual rotor speeds in rad/s; ``u = (w - hover_speed) / omega_max``. For a batch, shape (n, N).
    crashed:
        Subtract ``weights.crash`` (the step that terminates the episode); a bool array for a batch.

    One formula for one env (plain floats, the PyBullet env's hot path) and a batch (arrays,
    :mod:`hexa_gym.vector`); ``hover_speed`` may be an (N,) array.
    """
    o = obs
    ex, ey, ez = o[12] - o[0], o[13] - o[1], o[14] - o[2]
    ea = [(o[15 + i] - o[3 + i] + math.pi) % (2 * math.pi) - math.pi for i in range(3)]
    evx, evy, evz = o[18] - o[6], o[19] - o[7], o[20] - o[8]
    effort = sum(((w - hover_speed) / omega_max) ** 2 for w in speeds) / len(speeds)
    r = (
        weights.alive
        - weights.position * (ex * ex + ey * ey + ez * ez) ** 0.5
        - weights.attitude * (ea[0] ** 2 + ea[1] ** 2 + ea[2] ** 2) ** 0.5
        - weights.velocity * (evx * evx + evy * evy + evz * evz) ** 0.5
        - weights.effort * effort
    )
    return r - weights.crash * crashed
