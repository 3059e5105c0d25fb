"""A small, fixed evaluation of the residual against its base alone and against ADRC.

Two of the paper's disturbance cases, shortened to 20 s (the disturbance starts at 5 s), plus held-out
episodes of the training distribution. The full comparison is ``experiments/compare.py``.

Every episode is flown by the evaluation's own loop (:func:`hexa_gym.evaluation.fly`, through
:func:`hexa_gym.evaluation.make_env`), so it is scored as every other run: on the true state, read
inside the wrappers, not on the observation after sensor noise.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hexa_gym.evaluation import RunLog, Scenario, fly, make_env
from hexa_gym.evaluation.scenarios import WrapperSpec
from hexa_gym.model.params import DEFAULT_CONTROL_HZ
from hexa_gym.task.trajectories import Hover

HELDOUT_SEED0 = 10_000
"""First seed of the held-out episodes (training uses 0-1999, validation 5000 on)."""


def _scenarios() -> dict[str, Scenario]:
    from hexa_gym.wrappers import Payload, WindShear

    return {
        "wind_shear_20s": Scenario(
            "wind_shear_20s", "hover at (1, 1, 2) m, eq. 41 from 5 s for 14 s", Hover((1.0, 1.0, 2.0)), 20.0,
            initial_state="air", wrappers=(WrapperSpec(WindShear, {"start": 5.0, "duration": 14.0}),),
        ),
        "payload_20s": Scenario(
            "payload_20s", "hover at (0, 0, 2) m, payload from 5 s for 12 s", Hover((0.0, 0.0, 2.0)), 20.0,
            initial_state="air", wrappers=(WrapperSpec(Payload, {"start": 5.0, "duration": 12.0}),),
        ),
    }  # fmt: skip


def randomized_scenario() -> Scenario:
    """The training distribution (:func:`hexa_gym.rl.training.make_randomized_env`) as a scenario.

    The same wrappers with the same settings, innermost first, so that the evaluation's truth tap sits
    inside them; ``tests/test_rl.py`` checks that the two stacks agree.
    """
    from hexa_gym.rl.domain import RandomHoverTask
    from hexa_gym.rl.training import EPISODE_S
    from hexa_gym.wrappers import DrydenWind, ParameterRandomization, RandomWindAndPayload, SensorNoise

    wrappers = (
        WrapperSpec(RandomHoverTask),
        WrapperSpec(
            ParameterRandomization, {"mass": 0.15, "inertia": 0.2, "k_f": 0.05, "sigma": 0.2, "motor_tau": 0.2}
        ),
        WrapperSpec(DrydenWind, {"w20": 3.0}),
        WrapperSpec(RandomWindAndPayload, {"horizon_s": EPISODE_S}),
        WrapperSpec(SensorNoise),
    )
    return Scenario("randomized", "the residual's training distribution", Hover(), EPISODE_S, "air", wrappers)


def control_hz_of(policy: Any) -> int:
    """The control rate in Hz a policy was built for (its ``control_dt``, or its base's), else the env's default."""
    for p in (policy, getattr(policy, "base", None)):
        dt = getattr(p, "control_dt", None)
        if dt:
            return int(round(1.0 / float(dt)))
    return DEFAULT_CONTROL_HZ


def position_errors(log: RunLog) -> dict[str, float]:
    """RMS and max true position error (m) of a flight, and whether it crashed."""
    e = np.linalg.norm(log.ref_pose[:, :3] - log.x1[:, :3], axis=1)
    return {
        "rms_position_error_m": float(np.sqrt(np.mean(e**2))) if e.size else float("nan"),
        "max_position_error_m": float(e.max()) if e.size else float("nan"),
        "crashed": bool(log.crashed),
    }


def rollout(scenario: Scenario, policy: Any, seed: int = 0) -> dict[str, float]:
    """Fly ``scenario`` once with :func:`hexa_gym.evaluation.fly`; return :func:`position_errors`.

    A crash, a divergence (position error above 5 m) or an exception ends the episode and counts as crashed.
    """
    env, tap = make_env(scenario, control_hz_of(policy))
    try:
        return position_errors(fly(env, tap, policy, seed))
    finally:
        env.close()


def compare_residual(residual: Any, seeds: int = 30) -> dict[str, dict[str, dict[str, float]]]:
    """Residual vs its base alone vs ADRC on two disturbance cases and on ``seeds`` held-out episodes of the
    training distribution (seeds from :data:`HELDOUT_SEED0`). For the held-out set, the RMS error is the mean
    over episodes, the max the worst, and ``crashed`` counts episodes."""
    from hexa_gym.controllers import ADRCPolicy

    policies = {"rl_residual": residual, "base_alone": residual.base, "adrc": ADRCPolicy()}
    out: dict[str, dict[str, dict[str, float]]] = {}
    for name, scenario in _scenarios().items():
        out[name] = {pname: rollout(scenario, pol) for pname, pol in policies.items()}
    key = f"randomized_heldout_{seeds}"
    heldout = randomized_scenario()
    out[key] = {}
    for pname, pol in policies.items():
        runs = [rollout(heldout, pol, seed=HELDOUT_SEED0 + s) for s in range(seeds)]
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
