"""Median ``predict`` time per classical policy (allocation included), one env and a batch; not a test.

Usage::

    python experiments/benchmark_policies.py [--calls 5000] [--repeats 3] [--batch 1024] [--batch-calls 200]

**One env.** Each policy is fed a fixed list of observations near a hover at (0, 0, 2) m with
small, varied errors (a smooth sequence, so the observer sees a plausible flight; built with
:func:`hexa_gym.task.observation.build_observation`, no PyBullet) and timed call by call with
``time.perf_counter_ns``. Calls are split by whether the rotors could give the requested wrench
(``policy.saturated``): the unsaturated median is the figure for ADRC + SMESO's <= 30 us target,
the saturated one (the prioritised box-constrained allocation, :mod:`hexa_gym.model.allocation`) for
the <= 100 us target. A second, harsher list (random errors of 1 cm / 0.01 rad, 0.02 m/s per
sample) saturates about half the calls.

**A batch.** ``predict`` on ``(N, 30)`` observations (N = ``--batch``, default 1024) drawn from the
smooth list: array code, one call for every env; the figure is the median per call divided by N
(target <= 2 us per env). The same from the harsh list is printed beside it. For SMC even the smooth
list is mostly saturated (about 85 % of the rows, 40 % asking for no thrust at all): eq. 43 has no
gravity term, so at the set point it asks for little thrust (in flight it hovers 4.9 cm low,
docs/paper-notes.md#e10, where none of these rows would saturate); its figure is that of the
constrained allocation (:mod:`hexa_gym.model.box_qp`).

The last line printed is a JSON object with every figure.
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import numpy as np

from hexa_gym.controllers import ADRCPolicy, PDPolicy, SMCPolicy
from hexa_gym.task.observation import build_observation

TARGET_US = {"single_unsaturated_adrc_smeso": 30.0, "single_saturated_adrc_smeso": 100.0, "batch_per_env": 2.0}


def smooth_observations(n: int, seed: int = 0) -> list[np.ndarray]:
    """``n`` observations of a gentle hover wobble (1-2 cm, 0.5 deg) around (0, 0, 2) m, 10 deg yaw."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.004
    ref = np.array([0.0, 0.0, 2.0, 0.0, 0.0, np.radians(10.0)])
    amp = np.array([0.02, 0.02, 0.01, 0.01, 0.01, 0.01])
    w = rng.uniform(1.0, 3.0, 6)
    ph = rng.uniform(0, 2 * np.pi, 6)
    return [
        build_observation(ref + amp * np.sin(w * s + ph), amp * w * np.cos(w * s + ph), ref, np.zeros(6), np.zeros(6))
        for s in t
    ]


def random_observations(n: int, seed: int = 0) -> list[np.ndarray]:
    """``n`` independent observations near hover: errors of 1 cm / 0.01 rad and rates of 0.02 per sample."""
    rng = np.random.default_rng(seed)
    ref = np.array([0.0, 0.0, 2.0, 0.0, 0.0, np.radians(10.0)])
    return [
        build_observation(ref + rng.normal(0.0, 0.01, 6), rng.normal(0.0, 0.02, 6), ref, np.zeros(6), np.zeros(6))
        for _ in range(n)
    ]


def time_single(policy, obs: list[np.ndarray], repeats: int) -> dict[str, float]:
    """Per-call timings (us): medians of all, unsaturated and saturated calls, and the saturated share."""
    samples, sat = [], []
    clock = time.perf_counter_ns
    for _ in range(repeats):
        policy.reset()
        policy.predict(obs[0], episode_start=True)
        for o in obs:
            t0 = clock()
            policy.predict(o)
            samples.append(clock() - t0)
            sat.append(policy.saturated)
    us, sat = np.array(samples) / 1000.0, np.array(sat)
    med = lambda x: float(np.median(x)) if x.size else None  # noqa: E731
    return {"median_us": med(us), "unsaturated_median_us": med(us[~sat]), "saturated_median_us": med(us[sat]),
            "saturated_share": float(sat.mean()), "p90_us": float(np.percentile(us, 90))}  # fmt: skip


def time_batch(policy, obs: list[np.ndarray], n: int, calls: int) -> dict[str, float]:
    """Median time per batched call of ``n`` envs, and per env (us)."""
    rng = np.random.default_rng(1)
    stack = np.stack(obs)
    batches = [stack[rng.integers(0, len(obs), n)] for _ in range(8)]
    policy.predict(batches[0], episode_start=np.ones(n, bool))
    samples = []
    for k in range(calls):
        t0 = time.perf_counter_ns()
        policy.predict(batches[k % len(batches)])
        samples.append(time.perf_counter_ns() - t0)
    call = float(np.median(samples)) / 1000.0
    return {"n_envs": n, "call_median_us": call, "per_env_us": call / n}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=5000, help="observations per pass (one env)")
    parser.add_argument("--repeats", type=int, default=3, help="passes per policy (one env)")
    parser.add_argument("--batch", type=int, default=1024, help="envs per batched call")
    parser.add_argument("--batch-calls", type=int, default=200, help="batched calls timed")
    args = parser.parse_args()
    smooth, harsh = smooth_observations(args.calls), random_observations(args.calls)
    factories = {
        "adrc_smeso": ADRCPolicy,
        "adrc_linear_eso": lambda: ADRCPolicy(observer="linear"),
        "smc": SMCPolicy,
        "pd": PDPolicy,
    }
    results: dict[str, dict[str, object]] = {}
    fmt = lambda v: "   -  " if v is None else f"{v:6.1f}"  # noqa: E731
    for name, make in factories.items():
        r = {"smooth": time_single(make(), smooth, args.repeats), "harsh": time_single(make(), harsh, args.repeats),
             "batch": time_batch(make(), smooth, args.batch, args.batch_calls),
             "batch_harsh": time_batch(make(), harsh, args.batch, max(20, args.batch_calls // 5))}  # fmt: skip
        results[name] = r
        s, h, b = r["smooth"], r["harsh"], r["batch"]
        print(f"{name:16s} one env: unsaturated {fmt(s['unsaturated_median_us'])} us, saturated "
              f"{fmt(h['saturated_median_us'])} us ({100 * h['saturated_share']:.0f} % of harsh calls) | "
              f"batch of {b['n_envs']}: {b['call_median_us']:8.1f} us/call = {b['per_env_us']:.2f} us/env "
              f"(harsh: {r['batch_harsh']['per_env_us']:.2f} us/env)")  # fmt: skip
    a = results["adrc_smeso"]
    checks = {
        "single_unsaturated_adrc_smeso": a["smooth"]["unsaturated_median_us"],
        "single_saturated_adrc_smeso": a["harsh"]["saturated_median_us"],
        "batch_per_env": max(r["batch"]["per_env_us"] for r in results.values()),
    }
    for k, v in checks.items():
        ok = v is not None and v <= TARGET_US[k]
        print(f"target {k}: {fmt(v)} us (<= {TARGET_US[k]:g}): {'ok' if ok else 'MISSED'}")
    summary = {
        "benchmark": "predict_time",
        "calls": args.calls,
        "repeats": args.repeats,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "machine": platform.machine(),
        "results": results,
        "target_us": TARGET_US,
        "figures_us": checks,
        "within_targets": {k: v is not None and v <= TARGET_US[k] for k, v in checks.items()},
    }
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
