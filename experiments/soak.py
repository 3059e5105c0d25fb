"""Soak the vector engine: N vehicles with ADRC, Dryden wind and sensor noise for a while, watching for
non-finite values and memory growth.

    python experiments/soak.py --vehicles 1024 --minutes 5

Prints, once a minute and at the end, the steps done, whether any observation, reward or info array held a
NaN or inf, and the process's resident memory (MB); exits 1 on a non-finite value. Ctrl-C stops it cleanly
with the figures so far.
"""

from __future__ import annotations

import argparse
import resource
import sys
import time

import numpy as np

from hexa_gym.controllers import ADRCPolicy
from hexa_gym.vector import TiltedHexarotorVectorEnv
from hexa_gym.wrappers.vector import VectorDrydenWind, VectorSensorNoise


def rss_mb() -> float:
    """The resident memory of this process now, MB (from /proc; the peak on systems without it)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * resource.getpagesize() / 2**20
    except OSError:  # pragma: no cover - not Linux
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--vehicles", type=int, default=1024, help="vehicles in the batch (>= 1)")
    parser.add_argument("--minutes", type=float, default=5.0, help="wall-clock minutes to run (> 0)")
    args = parser.parse_args(argv)
    if args.vehicles < 1 or not args.minutes > 0:
        parser.error("--vehicles must be >= 1 and --minutes > 0")
    envs = TiltedHexarotorVectorEnv(args.vehicles, duration=20.0)
    envs = VectorSensorNoise(VectorDrydenWind(envs), preset="rotors")
    policy = ADRCPolicy.for_sensing("rotors", control_hz=250)
    obs, _ = envs.reset(seed=0)
    state, starts = None, np.ones(args.vehicles, dtype=bool)
    steps, bad, t0, next_print = 0, 0, time.perf_counter(), 60.0
    print(f"soak: {args.vehicles} vehicles, ADRC tuned for 'rotors', Dryden wind, 'rotors' sensor noise")
    try:
        while (elapsed := time.perf_counter() - t0) < 60.0 * args.minutes:
            action, state = policy.predict(obs, state=state, episode_start=starts)
            obs, reward, terminated, truncated, info = envs.step(action)
            starts = terminated | truncated
            steps += 1
            arrays = [obs, reward, info["rotor_speeds"], info["disturbance"]["force_world"]]
            bad += sum(int(not np.isfinite(a).all()) for a in arrays)
            if elapsed >= next_print:
                print(f"  {elapsed / 60:4.1f} min: {steps} steps, non-finite arrays {bad}, RSS {rss_mb():.0f} MB")
                next_print += 60.0
    except KeyboardInterrupt:
        print("  interrupted")
    print(f"done: {steps} steps x {args.vehicles} vehicles, non-finite arrays {bad}, RSS {rss_mb():.0f} MB")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
