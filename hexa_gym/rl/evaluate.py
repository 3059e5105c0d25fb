"""A small, fixed evaluation of the residual against its base alone and against ADRC.

Two of the paper's disturbance cases, shortened to 20 s (the disturbance starts at 5 s), plus held-out
episodes of the training distribution. The full comparison is ``experiments/compare.py``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv
from hexa_gym.trajectories import Hover


def _wind_shear_env() -> gym.Env:
    from hexa_gym.wrappers import WindShear

    return WindShear(TiltedHexarotorEnv(task=Hover((1.0, 1.0, 2.0)), duration=20.0), start=5.0, duration=14.0)


def _payload_env() -> gym.Env:
    from hexa_gym.wrappers import Payload

    return Payload(TiltedHexarotorEnv(task=Hover((0.0, 0.0, 2.0)), duration=20.0), start=5.0, duration=12.0)


SCENARIOS: dict[str, Callable[[], gym.Env]] = {"wind_shear_20s": _wind_shear_env, "payload_20s": _payload_env}


def rollout(env: gym.Env, policy: Any, seed: int = 0) -> dict[str, float]:
    """Run one episode; return RMS and max position error (m), and whether it crashed."""
    obs, _ = env.reset(seed=seed)
    if hasattr(policy, "reset"):
        policy.reset()
    errors = []
    crashed = False
    while True:
        action, _ = policy.predict(obs, deterministic=True)
        obs, _, term, trunc, _ = env.step(action)
        errors.append(float(np.linalg.norm(obs[12:15] - obs[0:3])))
        if term or trunc:
            crashed = bool(term)
            break
    e = np.asarray(errors)
    return {
        "rms_position_error_m": float(np.sqrt(np.mean(e**2))),
        "max_position_error_m": float(e.max()),
        "crashed": crashed,
    }


def compare_residual(residual: Any, seeds: int = 30) -> dict[str, dict[str, dict[str, float]]]:
    """Residual vs its base alone vs ADRC on :data:`SCENARIOS` and on ``seeds`` held-out episodes of the
    training distribution (seeds from 10000; training uses 0-1999 and validation 5000). For the held-out
    set, the RMS error is the mean over episodes, the max the worst, and ``crashed`` counts episodes."""
    from hexa_gym.controllers import ADRCPolicy
    from hexa_gym.rl.training import make_randomized_env

    policies = {"rl_residual": residual, "base_alone": residual.base, "adrc": ADRCPolicy()}
    out: dict[str, dict[str, dict[str, float]]] = {}
    for name, make in SCENARIOS.items():
        out[name] = {}
        for pname, pol in policies.items():
            env = make()
            out[name][pname] = rollout(env, pol)
            env.close()
    key = f"randomized_heldout_{seeds}"
    out[key] = {}
    for pname, pol in policies.items():
        runs = [rollout(make_randomized_env(), pol, seed=10_000 + s) for s in range(seeds)]
        out[key][pname] = {
            "rms_position_error_m": float(np.mean([r["rms_position_error_m"] for r in runs])),
            "max_position_error_m": float(np.max([r["max_position_error_m"] for r in runs])),
            "crashed": int(sum(r["crashed"] for r in runs)),
        }
    return out


def format_table(results: dict[str, dict[str, dict[str, float]]]) -> str:
    """Markdown table of RMS / max position error per scenario and policy."""
    lines = [
        "| scenario | policy | RMS position error (m) | max position error (m) | crashed (episodes) |",
        "|---|---|---|---|---|",
    ]
    for scen, rows in results.items():
        for pol, m in rows.items():
            lines.append(
                f"| {scen} | {pol} | {m['rms_position_error_m']:.4f} | {m['max_position_error_m']:.4f} | {int(m['crashed'])} |"
            )
    return "\n".join(lines)
