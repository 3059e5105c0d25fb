"""Median ``predict`` time per classical policy (allocation included); not a test.

Usage::

    python experiments/benchmark_policies.py [--calls 20000] [--repeats 5]

Each policy is fed a fixed list of realistic observations (a short hover with a small offset,
recorded from a pure-numpy model, so PyBullet is not needed) and timed call by call with
``time.perf_counter_ns``. The figure of merit is the median over all calls; the issue's target is
ADRC + SMESO <= 30 us per call. The last line printed is a JSON object with every figure.
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import numpy as np

from hexa_gym.controllers import ADRCPolicy, PDPolicy, SMCPolicy
from hexa_gym.observation import build_observation

TARGET_US = {"adrc_smeso": 30.0}


def observations(n: int, seed: int = 0) -> list[np.ndarray]:
    """``n`` observations near a hover at (0, 0, 2) with small, varied errors."""
    rng = np.random.default_rng(seed)
    out = []
    ref = np.array([0.0, 0.0, 2.0, 0.0, 0.0, np.radians(10.0)])
    for _ in range(n):
        x1 = ref + rng.normal(0.0, [0.01, 0.01, 0.01, 0.01, 0.01, 0.01])
        x2 = rng.normal(0.0, 0.02, 6)
        out.append(build_observation(x1, x2, ref, np.zeros(6), np.zeros(6)))
    return out


def time_policy(policy, obs: list[np.ndarray], repeats: int) -> dict[str, float]:
    """Per-call timings in microseconds: median, p10, p90 over ``repeats`` passes."""
    policy.predict(obs[0], episode_start=True)
    samples = np.empty(len(obs) * repeats)
    k = 0
    clock = time.perf_counter_ns
    for _ in range(repeats):
        policy.reset()
        for o in obs:
            t0 = clock()
            policy.predict(o)
            samples[k] = clock() - t0
            k += 1
    us = samples / 1000.0
    return {
        "median_us": float(np.median(us)),
        "p10_us": float(np.percentile(us, 10)),
        "p90_us": float(np.percentile(us, 90)),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=20000, help="observations per pass")
    parser.add_argument("--repeats", type=int, default=5, help="passes per policy")
    args = parser.parse_args()
    obs = observations(args.calls)
    policies = {
        "adrc_smeso": ADRCPolicy(),
        "adrc_linear_eso": ADRCPolicy(observer="linear"),
        "smc": SMCPolicy(),
        "pd": PDPolicy(),
    }
    results = {}
    for name, policy in policies.items():
        results[name] = time_policy(policy, obs, args.repeats)
        r = results[name]
        target = TARGET_US.get(name)
        verdict = (
            "" if target is None else f"  (target <= {target:.0f} us: {'ok' if r['median_us'] <= target else 'MISSED'})"
        )
        print(f"{name:16s} median {r['median_us']:6.1f} us  p10 {r['p10_us']:6.1f}  p90 {r['p90_us']:6.1f}{verdict}")
    summary = {
        "benchmark": "predict_time",
        "calls": args.calls,
        "repeats": args.repeats,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "machine": platform.machine(),
        "results": results,
        "target_us": TARGET_US,
        "adrc_smeso_within_target": results["adrc_smeso"]["median_us"] <= TARGET_US["adrc_smeso"],
    }
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
