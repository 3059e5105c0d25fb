"""A short demo flight: hover at the hover speeds, take a 1 N push, report the drift.

Usage: ``python experiments/demo_flight.py``
"""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np

import hexa_gym  # noqa: F401
from hexa_gym.observation import split_observation


def main() -> None:
    env = gym.make("TiltedHexarotor-v0", duration=4.0)
    obs, info = env.reset(seed=0)
    hover = np.full(6, env.unwrapped.params.hover_speed)
    t0 = time.perf_counter()
    done = False
    while not done:
        if env.unwrapped.sim_time >= 2.0:
            env.unwrapped.set_external_wrench("demo_push", force_world=[1.0, 0.0, 0.0])
        obs, reward, term, trunc, info = env.step(hover)
        done = term or trunc
    wall = time.perf_counter() - t0
    o = split_observation(obs)
    print(f"open-loop hover, 1 N push along x from t = 2 s: after {info['sim_time']:.1f} s")
    print(f"  position {np.round(o.position, 4)} m (expected x = F t^2 / 2m = {1.0 * 2.0**2 / (2 * 2.1):.4f} m)")
    print(f"  {info['sim_time'] / wall:.0f} simulated s per wall s")
    env.close()


if __name__ == "__main__":
    main()
