"""The built-in policies the evaluation compares, registered by name (:mod:`hexa_gym.evaluation.registry`).

==================  ==========================================================================
name                policy
==================  ==========================================================================
``adrc``            ADRC + SMESO with the default gains (stable at the env's 250 Hz, docs/paper-notes.md#e9)
``adrc_paper_gains`` ADRC + SMESO with Table 1's gains, run at 1 kHz (unstable at 250 Hz, docs/paper-notes.md#e9)
``smc``             SMC of eq. 43, attitude gains scaled to the airframe's authority (docs/paper-notes.md#e11), sat
``pd``              PD with gravity/Coriolis compensation, the ADRC's feedback gains, no observer
``rl_residual``     the shipped PPO residual on its base controller (skipped if unavailable)
==================  ==========================================================================

The first four register here, when this module is imported; ``rl_residual`` is registered by
:mod:`hexa_gym.rl.registration` through the ``hexa_gym.policies`` entry point, so the evaluation never imports
:mod:`hexa_gym.rl`.

Knowledge of the sensor: where the scenario's env has a ``SensorNoise`` wrapper, every policy is
told its :class:`~hexa_gym.disturbances.sensing.SensingModel` (as a datasheet would), never the disturbance:
:meth:`ADRCPolicy.from_env` and :meth:`SMCPolicy.from_env` read it off the wrapper chain
(:func:`sensing_model_of`, which lives in :mod:`hexa_gym.wrappers.sensing`) and tune eps / the boundary
layer for it, the same code path a user gets; PD has no noise-relevant parameter (its gains are the
ADRC's). With perfect sensing every policy keeps its defaults. :func:`describe_policy` reports the choice
(``tuned_for_sensing``: the model, the value, why, and the predicted figures).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from hexa_gym.evaluation.registry import register_policy
from hexa_gym.model.params import DEFAULT_PHYSICS_HZ
from hexa_gym.wrappers.sensing import sensing_model_of

PHYSICS_HZ = DEFAULT_PHYSICS_HZ
"""Physics rate of every run, Hz: the env's default (:data:`hexa_gym.model.params.DEFAULT_PHYSICS_HZ`)."""

__all__ = ["PHYSICS_HZ", "describe_policy", "sensing_model_of"]


def _adrc(gains: str) -> Callable[[Any, float], Any]:
    def build(env: Any, observer_on_after_s: float) -> Any:
        import warnings

        from hexa_gym.controllers import ADRCPolicy

        with warnings.catch_warnings():  # Table 1's gains warn about 250 Hz; these runs are at 1 kHz
            warnings.simplefilter("ignore", RuntimeWarning)
            return ADRCPolicy.from_env(env, gains=gains, observer_on_after_s=observer_on_after_s)  # reads the sensor

    return build


def _smc(env: Any, observer_on_after_s: float) -> Any:
    from hexa_gym.controllers import SMCPolicy

    return SMCPolicy.from_env(env)  # tunes phi for a SensorNoise in the chain


def _pd(env: Any, observer_on_after_s: float) -> Any:
    from hexa_gym.controllers import PDPolicy

    return PDPolicy.from_env(env)


register_policy(
    "adrc", _adrc("default"), description="ADRC + SMESO, default gains (hexa_gym.controllers.gains)", batched=True
)
register_policy(
    "adrc_paper_gains",
    _adrc("paper"),
    description="ADRC + SMESO, Table 1 gains as printed, at 1 kHz (docs/paper-notes.md#e9)",
    control_hz=1000,
    batched=True,
)
register_policy(
    "smc",
    _smc,
    description="SMC eq. 43, Table 1 translational gains, attitude scaled to authority (docs/paper-notes.md#e11)",
    batched=True,
)
register_policy(
    "pd", _pd, description="PD + gravity/Coriolis compensation, ADRC's default feedback gains", batched=True
)


def _tuple(v: Any) -> list[float]:
    return [round(float(x), 6) for x in np.asarray(v, dtype=float).reshape(-1)]


def describe_policy(policy: Any) -> dict[str, Any]:
    """Gains, observer settings and rate of a built policy, JSON-friendly (for the report)."""
    out: dict[str, Any] = {"class": type(policy).__name__}
    base = getattr(policy, "base", None)
    if base is not None and hasattr(policy, "config"):  # a ResidualPolicy
        cfg = policy.config.to_dict() if hasattr(policy.config, "to_dict") else {}
        out["residual"] = {k: v for k, v in cfg.items() if isinstance(v, (int, float, str, list, tuple))}
        out["base"] = describe_policy(base)
        return out
    if hasattr(policy, "control_dt"):
        out["control_hz"] = round(1.0 / float(policy.control_dt), 6)
    gains = getattr(policy, "gains", None)
    for field in ("kp", "kd", "lam", "phi"):
        if gains is not None and hasattr(gains, field):
            out[field] = _tuple(getattr(gains, field))
    if gains is not None and hasattr(gains, "switching"):
        out["switching"] = gains.switching
    og = getattr(policy, "observer_gains", None)
    if og is not None:
        out["observer"] = {
            "kind": getattr(policy, "observer_kind", "smeso"),
            "eps_s": og.eps,
            "channel_eps_s": None if og.channel_eps is None else list(og.channel_eps),
            "k": list(og.k),
            "coefficients": list(og.coefficients),
            "on_after_s": getattr(policy, "observer_on_after_s", 0.0),
        }
    tuning = getattr(policy, "tuning", None)
    if tuning is not None:
        out["tuned_for_sensing"] = {
            k: (round(v, 6) if isinstance(v, float) else v) for k, v in tuning.describe().items()
        }
    return out
