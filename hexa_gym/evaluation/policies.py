"""The policies the evaluation compares, by name, with the rates and gains each one uses.

==================  ==========================================================================
name                policy
==================  ==========================================================================
``adrc``            ADRC + SMESO with the default gains (stable at the env's 250 Hz, docs/paper-notes.md#e9)
``adrc_paper_gains`` ADRC + SMESO with Table 1's gains, run at 1 kHz (unstable at 250 Hz, docs/paper-notes.md#e9)
``smc``             SMC of eq. 43, attitude gains scaled to the airframe's authority (docs/paper-notes.md#e11), sat
``pd``              PD with gravity/Coriolis compensation, the ADRC's feedback gains, no observer
``rl_residual``     the shipped PPO residual on its base controller (skipped if unavailable)
==================  ==========================================================================

Knowledge of the sensor: where the scenario's env has a ``SensorNoise`` wrapper, every policy is
told its :class:`~hexa_gym.disturbances.sensing.SensingModel` (as a datasheet would), never the disturbance:
the ADRCs get eps from :meth:`ADRCPolicy.from_env_for_sensing`, SMC its boundary layer from
:meth:`SMCPolicy.from_env_for_sensing`; PD has no noise-relevant parameter (its gains are the
ADRC's). With perfect sensing every policy keeps its defaults.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from hexa_gym.model.params import DEFAULT_PHYSICS_HZ

PHYSICS_HZ = DEFAULT_PHYSICS_HZ
"""Physics rate of every run, Hz: the env's default (:data:`hexa_gym.model.params.DEFAULT_PHYSICS_HZ`)."""


@dataclass(frozen=True)
class PolicySpec:
    """How to build one policy for an env.

    Attributes
    ----------
    name, description:
        Identifier and one line for reports.
    control_hz:
        Control rate of the env it runs in, Hz.
    build:
        ``build(env, observer_on_after_s) -> policy`` (SB3 ``predict`` signature).
    """

    name: str
    description: str
    control_hz: int
    build: Callable[[Any, float], Any]


class PolicyUnavailable(RuntimeError):
    """A policy that cannot be built here (e.g. no RL checkpoint); the sweep skips it."""


def sensing_model_of(env: Any) -> Any:
    """The :class:`~hexa_gym.disturbances.sensing.SensingModel` of the outermost ``SensorNoise`` in ``env``'s
    wrapper chain, or ``None`` when there is none or it is ideal."""
    from hexa_gym.wrappers import SensorNoise

    e = env
    while e is not None:
        if isinstance(e, SensorNoise):
            model = e.model
            return None if model.is_ideal else model
        e = getattr(e, "env", None)
    return None


def _adrc(gains: str) -> Callable[[Any, float], Any]:
    def build(env: Any, observer_on_after_s: float) -> Any:
        import warnings

        from hexa_gym.controllers import ADRCPolicy

        model = sensing_model_of(env)
        with warnings.catch_warnings():  # Table 1's gains warn about 250 Hz; these runs are at 1 kHz
            warnings.simplefilter("ignore", RuntimeWarning)
            if model is not None:
                return ADRCPolicy.from_env_for_sensing(env, model, gains=gains, observer_on_after_s=observer_on_after_s)
            return ADRCPolicy.from_env(env, gains=gains, observer_on_after_s=observer_on_after_s)

    return build


def _smc(env: Any, observer_on_after_s: float) -> Any:
    from hexa_gym.controllers import SMCPolicy

    model = sensing_model_of(env)
    if model is not None:
        return SMCPolicy.from_env_for_sensing(env, model)
    return SMCPolicy.from_env(env)


def _pd(env: Any, observer_on_after_s: float) -> Any:
    from hexa_gym.controllers import PDPolicy

    return PDPolicy.from_env(env)


def _rl(env: Any, observer_on_after_s: float) -> Any:
    try:
        from hexa_gym.rl import ResidualPolicy

        policy = ResidualPolicy.load(env=env)
    except (ImportError, FileNotFoundError) as exc:
        raise PolicyUnavailable(f"rl_residual skipped: {type(exc).__name__}: {exc}") from exc
    import torch

    torch.set_num_threads(1)  # one process per core already
    return policy


POLICIES: dict[str, PolicySpec] = {
    "adrc": PolicySpec("adrc", "ADRC + SMESO, default gains (hexa_gym.controllers.gains)", 250, _adrc("default")),
    "adrc_paper_gains": PolicySpec(
        "adrc_paper_gains",
        "ADRC + SMESO, Table 1 gains as printed, at 1 kHz (docs/paper-notes.md#e9)",
        1000,
        _adrc("paper"),
    ),
    "smc": PolicySpec(
        "smc",
        "SMC eq. 43, Table 1 translational gains, attitude scaled to authority (docs/paper-notes.md#e11)",
        250,
        _smc,
    ),
    "pd": PolicySpec("pd", "PD + gravity/Coriolis compensation, ADRC's default feedback gains", 250, _pd),
    "rl_residual": PolicySpec(
        "rl_residual", "PPO residual wrench on its base controller (shipped checkpoint)", 250, _rl
    ),
}
POLICY_NAMES: tuple[str, ...] = tuple(POLICIES)


def check_available(name: str) -> str | None:
    """``None`` if policy ``name`` can be built here, else the reason (a visible skip message)."""
    if name != "rl_residual":
        return None
    try:
        from hexa_gym.rl import SHIPPED_CHECKPOINT
    except ImportError as exc:
        return f"rl_residual skipped: cannot import hexa_gym.rl ({exc})"
    for path in (SHIPPED_CHECKPOINT, SHIPPED_CHECKPOINT.with_suffix(".json")):
        if not path.is_file():
            return f"rl_residual skipped: checkpoint file not found: {path}"
    try:
        import stable_baselines3  # noqa: F401
    except ImportError as exc:
        return f"rl_residual skipped: stable-baselines3 is not installed ({exc})"
    return None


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
