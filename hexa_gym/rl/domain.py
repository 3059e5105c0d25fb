"""Domain randomization for training the residual: random set points and training tasks.

The tasks are drawn from the env's ``np_random`` at reset, so a seed fixes them. The batched twin for the vector
engine is :func:`draw_hover_task` as the sampler of :class:`~hexa_gym.vector.tasks.HoverSetPointsVectorEnv`. The
random wind and payload episodes of the training distribution are a disturbance wrapper like the others:
:class:`hexa_gym.wrappers.RandomWindAndPayload` and :class:`hexa_gym.wrappers.vector.VectorRandomWindAndPayload`
(re-exported here).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from hexa_gym.disturbances.random_wind import WindPayloadEpisode, wind_payload_force
from hexa_gym.model.params import GROUND_CLEARANCE
from hexa_gym.task.trajectories import Hover, Lemniscate, SetPoint
from hexa_gym.validation import check_range, check_vector3
from hexa_gym.wrappers.random_wind import RandomWindAndPayload
from hexa_gym.wrappers.vector.random_wind import VectorRandomWindAndPayload

Array = NDArray[np.float64]

__all__ = [
    "RandomHoverTask",
    "RandomWindAndPayload",
    "VectorRandomWindAndPayload",
    "WindPayloadEpisode",
    "draw_hover_task",
    "draw_training_task",
    "wind_payload_force",
]

HOVER_LOW_M, HOVER_HIGH_M = np.array([-1.0, -1.0, 1.0]), np.array([1.0, 1.0, 3.0])
"""The box the set points are drawn in, m (that of :class:`RandomHoverTask`)."""


MAX_BOX_M = 1e3
"""Largest coordinate and start offset, m, of a random hover box (beyond it, a units mistake)."""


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
        self.low = check_vector3("low", low, "m", bound=MAX_BOX_M)
        self.high = check_vector3("high", high, "m", bound=MAX_BOX_M)
        if np.any(self.low > self.high):
            raise ValueError(f"low and high must be 3 numbers each with low <= high, got {low!r}, {high!r}")
        self.max_yaw_rad = check_range("max_yaw_rad", max_yaw_rad, 0.0, math.pi, "rad")
        self.start_offset_m = check_range("start_offset_m", start_offset_m, 0.0, MAX_BOX_M, "m")
        # every start must be a legal start of the env: inside its bounds and above the ground
        bounds = np.asarray(getattr(self.env.unwrapped, "bounds", np.full((3, 2), (-np.inf, np.inf))), float)
        lo, hi = self.low - self.start_offset_m, self.high + self.start_offset_m
        if np.any(lo < bounds[:, 0]) or np.any(hi > bounds[:, 1]) or lo[2] < GROUND_CLEARANCE:
            raise ValueError(
                f"low, high and start_offset_m put starts in [{lo.tolist()}, {hi.tolist()}] m, outside the env's "
                f"bounds {bounds.tolist()} or below the ground ({GROUND_CLEARANCE} m)"
            )

    def draw(self, rng: np.random.Generator) -> tuple[Array, Array, Array]:
        """One episode's set point and start from ``rng``: see :func:`draw_hover_task`."""
        return draw_hover_task(rng, self.low, self.high, self.max_yaw_rad, self.start_offset_m)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        self.env.reset(seed=seed)  # seeds np_random
        pose, position, euler = self.draw(self.env.unwrapped.np_random)
        initial = {"position": position.tolist(), "euler": euler.tolist()}
        opts = dict(options or {}, task=Hover(pose), initial_state=initial)
        return self.env.reset(options=opts)


def draw_hover_task(
    rng: np.random.Generator, low: Array, high: Array, max_yaw_rad: float, start_offset_m: float
) -> tuple[Array, Array, Array]:
    """A random hover task: the set point pose (6,) (position uniform in ``[low, high]`` m, level, yaw uniform in
    ``+-max_yaw_rad``), the start position (3,) (up to ``start_offset_m`` m per axis away) and the start Euler
    angles (3,) (level, yaw within 0.2 rad of the set point's). Four draws from ``rng``, in this order."""
    pos = rng.uniform(low, high)
    yaw = rng.uniform(-max_yaw_rad, max_yaw_rad)
    start = pos + rng.uniform(-1, 1, 3) * start_offset_m
    euler = np.array([0.0, 0.0, float(rng.uniform(-0.2, 0.2)) + yaw])
    return np.array([*pos, 0.0, 0.0, yaw]), start, euler


TASK_MIX = {"hover": 0.5, "takeoff": 0.25, "lemniscate": 0.25}
"""Share of each kind of task in :func:`draw_training_task`."""

_LEMNISCATE_UNIT_PEAK = Lemniscate(a=1.0, f_t=1.0 / (2.0 * math.pi)).max_acceleration()
"""Peak horizontal acceleration of eq. 40 per metre of ``a`` at 1 rad/s, m/s^2 (it scales with ``a omega^2``)."""


def draw_training_task(rng: np.random.Generator) -> tuple[Any, str | dict[str, Any]]:
    """One training episode's task and start (``initial_state`` spec), for the vector engine's per-vehicle tasks.

    The kind is drawn by :data:`TASK_MIX`:

    - ``hover``: :func:`draw_hover_task` (a set point, a start up to 0.3 m away);
    - ``takeoff``: from the ground below a random set point, a minimum-jerk climb
      (:class:`~hexa_gym.task.trajectories.SetPoint`) of 3-6 s starting at 0-1 s, as the paper's cases take off;
    - ``lemniscate``: eq. 40 (:class:`~hexa_gym.task.trajectories.Lemniscate`) with half-width 0.3-1.4 m, a peak
      acceleration of 0.2-1.2 m/s^2 (flyable, NOTES E8), climb -0.1..0.2 m/s, a 0.5-2 s smooth start, from the
      air at its start point.
    """
    kind = rng.uniform()
    yaw = float(rng.uniform(-math.pi / 4, math.pi / 4))
    if kind < TASK_MIX["hover"]:
        pose, position, euler = draw_hover_task(rng, HOVER_LOW_M, HOVER_HIGH_M, math.pi / 4, 0.3)
        return Hover(pose), {"position": position.tolist(), "euler": euler.tolist()}
    if kind < TASK_MIX["hover"] + TASK_MIX["takeoff"]:
        goal = rng.uniform(HOVER_LOW_M, HOVER_HIGH_M)
        ground = (goal[0], goal[1], GROUND_CLEARANCE, 0.0, 0.0, yaw)
        task = SetPoint((*goal, 0.0, 0.0, yaw), start=ground, duration=rng.uniform(3.0, 6.0), t0=rng.uniform(0.0, 1.0))
        return task, "ground"
    a = float(rng.uniform(0.3, 1.4))
    peak = float(rng.uniform(0.2, 1.2))
    f_t = math.sqrt(peak / (a * _LEMNISCATE_UNIT_PEAK)) / (2.0 * math.pi)
    origin = (*rng.uniform(-1.0, 1.0, 2), rng.uniform(1.5, 2.5))
    task = Lemniscate(
        a=a, b=float(rng.uniform(-0.1, 0.2)), f_t=f_t, origin=origin, ramp=float(rng.uniform(0.5, 2.0)), yaw=yaw
    )
    return task, "air"
