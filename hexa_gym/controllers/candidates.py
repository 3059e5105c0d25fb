"""What the tuning rules of :mod:`~hexa_gym.controllers.tuning` score: the candidates, their figures and the cost.

* :func:`channel_noises`: a sensing model as the six channels' :class:`~hexa_gym.controllers.noise.ChannelNoise`;
* :func:`score`: six channel predictions (:func:`~hexa_gym.controllers.noise.predicted_error`) as one
  :class:`Candidate` (noise RMS, design-step peak, their total, the rotor-thrust noise, stable, admissible);
* :func:`pick`: the rule's choice among them, a :class:`Tuning` (which also records the sensing model and why);
* :func:`score_observer`, :func:`score_boundary_layer`: the same figures for gains a user gave.

What bounds the cost of a long delay: a coarse grid (:func:`coarse_grid`), a candidate dropped at its first
unstable channel, the channels tried most delay-sensitive first (:class:`ChannelOrder`), and stability decided
from the delay-free loop (:mod:`~hexa_gym.controllers.delay`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hexa_gym.controllers.gains import FeedbackGains, ObserverGains, SMCGains
from hexa_gym.controllers.noise import DESIGN_STEP_N, ChannelNoise, Prediction, predicted_error, refresh_pattern
from hexa_gym.model.allocation import Allocator
from hexa_gym.model.params import DEFAULT_CONTROL_HZ, GRAVITY, HexarotorParams

THRUST_SIGMAS = 3.0
"""How many standard deviations of thrust noise must fit between the hover thrust and zero."""
COARSE_DELAY_STEPS = 16
"""Delays (control steps) above this get a coarse candidate grid (:data:`LONG_DELAY_GRID_STRIDE`)."""
LONG_DELAY_GRID_STRIDE = 6
"""With a delay above :data:`COARSE_DELAY_STEPS` steps, the rules score every 6th
candidate of their grid (and the last), and :func:`choose_gains_and_eps` only the first lateral bandwidth
(the slowest, the most tolerant of delay): this bounds the time a long delay costs."""
PHI_GRID: tuple[float, ...] = tuple(float(v) for v in np.round(np.geomspace(0.05, 20.0, 40), 4))
"""Candidate SMC boundary-layer widths phi (m/s, rad/s)."""


def check_positive(name: str, value: Any, allow_zero: bool = False) -> float:
    """``float(value)``, else ``ValueError`` naming ``name``: it must be finite and > 0 (>= 0 with ``allow_zero``)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number, got {value!r}") from None
    if not math.isfinite(v) or v < 0.0 or (v == 0.0 and not allow_zero):
        raise ValueError(f"{name} must be a finite number {'>=' if allow_zero else '>'} 0, got {value!r}")
    return v


def control_period(control_hz: Any = None, control_dt: Any = None) -> float:
    """The control period (s) a tuning rule designs for: ``control_dt`` if given, else ``1 / control_hz``
    (default :data:`~hexa_gym.model.params.DEFAULT_CONTROL_HZ`); ``ValueError`` naming the argument for a
    rate or period that is not a finite number > 0."""
    if control_dt is not None:
        return check_positive("control_dt", control_dt)
    hz = DEFAULT_CONTROL_HZ if control_hz is None else control_hz
    if isinstance(hz, bool) or not isinstance(hz, int | float | np.integer | np.floating):
        raise ValueError(f"control_hz must be a finite number > 0 (Hz), got {control_hz!r}")
    return 1.0 / check_positive("control_hz", hz)


def resolve_model(model: Any) -> Any:
    """A :class:`hexa_gym.disturbances.sensing.SensingModel`, or a preset name (``"rotors"``, ``"mocap"``, ``"ideal"``)."""
    if isinstance(model, str):
        from hexa_gym.disturbances.sensing import SensingModel

        return SensingModel.preset(model)
    if not all(hasattr(model, a) for a in ("variance_x1", "variance_x2", "delay_s", "rate_hz")):
        raise TypeError(f"model must be a SensingModel or a preset name, got {type(model).__name__}")
    return model


def channel_noises(model: Any, control_dt: float, g: float = GRAVITY) -> tuple[ChannelNoise, ...]:
    """The six :class:`ChannelNoise` (x, y, z, roll, pitch, yaw) of a sensing model at ``control_dt`` s.

    ``model`` needs ``variance_x1``, ``variance_x2`` (6,), ``delay_s`` and ``rate_hz``, as
    :class:`hexa_gym.disturbances.sensing.SensingModel` has. Roll noise turns the thrust towards y and pitch
    noise towards x: an acceleration noise of ``g sigma`` in those channels.
    """
    model = resolve_model(model)
    v1 = np.asarray(model.variance_x1, dtype=float)
    v2 = np.asarray(model.variance_x2, dtype=float)
    for name, v in (("variance_x1", v1), ("variance_x2", v2)):
        if v.shape != (6,) or not np.all(np.isfinite(v)) or np.any(v < 0):
            raise ValueError(f"model.{name} must be 6 finite values >= 0, got {v!r}")
    dt = check_positive("control_dt", control_dt)
    delay = int(round(check_positive("model.delay_s", model.delay_s, allow_zero=True) / dt))
    pattern = refresh_pattern(model.rate_hz, dt)
    var_a = (g * g * v1[4], g * g * v1[3], 0.0)  # pitch noise tilts the thrust along x, roll along y
    return tuple(
        ChannelNoise(float(v1[i]), float(v2[i]), float(var_a[i]) if i < 3 else 0.0, delay, pattern) for i in range(6)
    )


@dataclass(frozen=True)
class Candidate:
    """One scored candidate (eps in s, or phi in m/s); figures in m and N (see the module docstring)."""

    value: float
    noise_rms_m: float
    step_peak_m: float
    total_m: float
    thrust_std_n: float
    stable: bool
    admissible: bool


@dataclass(frozen=True)
class Tuning:
    """What a rule chose (``value``) and every candidate it scored, for the trade-off plot and the report.

    ``model`` is the sensing model it was chosen (or, for gains the user gave, scored) for, and ``reason``
    says in a sentence why this value: tuned by the rule, or the user's explicit gains kept.
    """

    parameter: str
    value: float
    chosen: Candidate
    candidates: tuple[Candidate, ...]
    value_z: float | None = None
    model: Any = None
    reason: str = ""

    def describe(self) -> dict[str, Any]:
        """The choice, JSON-friendly: parameter, value, the sensing model, why, and the predicted figures."""
        c = self.chosen
        extra: dict[str, Any] = {} if self.value_z is None else {"value_z": self.value_z}
        if self.model is not None:
            extra["sensing_model"] = describe_model(self.model)
        if self.reason:
            extra["reason"] = self.reason
        return {"parameter": self.parameter, "value": self.value, **extra, "predicted_noise_rms_m": c.noise_rms_m,
                "predicted_step_peak_m": c.step_peak_m, "predicted_total_m": c.total_m,
                "predictedthrust_std_n": c.thrust_std_n, "predicted_admissible": c.admissible}  # fmt: skip


def describe_model(model: Any) -> dict[str, Any]:
    """A sensing model's figures that the rules use, JSON-friendly: the noise sigma per channel (sqrt of the
    variance, bias excluded), the delay in s and the rate in Hz."""
    v1 = np.sqrt(np.asarray(model.variance_x1, dtype=float))
    v2 = np.sqrt(np.asarray(model.variance_x2, dtype=float))
    return {"sigma_x1": [round(float(x), 6) for x in v1], "sigma_x2": [round(float(x), 6) for x in v2],
            "delay_s": float(model.delay_s), "rate_hz": None if model.rate_hz is None else float(model.rate_hz)}  # fmt: skip


def thrust_std(cmd_rms: list[float], params: HexarotorParams, allocator: Allocator) -> float:
    """Largest rotor-thrust noise std (N) from per-channel commanded-acceleration noise (independent)."""
    scale = np.array([params.mass] * 3 + list(params.inertia))  # acceleration -> force / torque (near hover)
    wrench_std = scale * np.asarray(cmd_rms)
    return float(np.max(np.sqrt((allocator.pinv**2) @ wrench_std**2)))


def score(
    preds: list[Prediction], value: float, params: HexarotorParams, alloc: Allocator, offset: float = 0.0
) -> Candidate:
    """The :class:`Candidate` of six channel predictions (an unstable one, if fewer or any unstable), with the
    known offset ``offset`` (m) added to the total (see :mod:`~hexa_gym.controllers.tuning`)."""
    stable = len(preds) == 6 and all(p.stable for p in preds)
    if not stable:
        return Candidate(value, math.inf, math.inf, math.inf, math.inf, False, False)
    noise = math.sqrt(sum(p.noise_rms**2 for p in preds[:3]))
    peak = max(p.step_peak for p in preds[:3])
    thrust = thrust_std([p.command_rms for p in preds], params, alloc)
    ok = THRUST_SIGMAS * thrust <= params.hover_thrust
    return Candidate(value, noise, peak, math.sqrt(noise**2 + peak**2 + offset**2), thrust, True, ok)


def pick(parameter: str, cands: list[Candidate]) -> Tuning:
    """The admissible candidate with the smallest total, else the one with the least thrust noise."""
    good = [c for c in cands if c.admissible]
    if good:
        best = min(good, key=lambda c: c.total_m)
    else:
        best = min(cands, key=lambda c: (c.thrust_std_n, c.total_m))
    return Tuning(parameter, best.value, best, tuple(cands))


def taus(params: HexarotorParams) -> tuple[float, ...]:
    """The two motor time constants (s) every prediction is made for: spin-up and spin-down."""
    return (params.tau_up, params.tau_down)


def coarse_grid(grid: tuple[float, ...], noises: tuple[ChannelNoise, ...]) -> tuple[float, ...]:
    """``grid``, or every :data:`LONG_DELAY_GRID_STRIDE`-th value of it (and its last) when the delay exceeds
    :data:`COARSE_DELAY_STEPS`: each score then costs a computation that grows with the delay, and such a loop
    is stable for the slowest candidates at most."""
    if noises[0].delay <= COARSE_DELAY_STEPS:
        return grid
    picked = tuple(grid[::LONG_DELAY_GRID_STRIDE])
    return picked if picked[-1] == grid[-1] else (*picked, grid[-1])


class ChannelOrder:
    """The order in which a rule scores the six channels of a candidate: the one found unstable last first,
    then by falling velocity gain (a loop with a larger gain tolerates less delay). Only the cost changes:
    a candidate is out as soon as one channel is unstable, and a stable one gets all six in channel order."""

    def __init__(self, velocity_gains: Any) -> None:
        self.order = [int(i) for i in np.argsort(-np.asarray(velocity_gains, dtype=float), kind="stable")]

    def until_unstable(self, channel: Any) -> list[Prediction]:
        """``[channel(0), ..., channel(5)]``, or a shorter list ending with an unstable prediction (the candidate
        is out then: the other channels would cost time, with a long delay much of it, for the same verdict)."""
        preds: dict[int, Prediction] = {}
        for i in self.order:
            preds[i] = channel(i)
            if not preds[i].stable:
                self.order.remove(i)
                self.order.insert(0, i)
                return [preds[i]]
        return [preds[i] for i in range(6)]


def worst_over_taus(predict: Any, params: HexarotorParams) -> Prediction:
    """The worse prediction over the two motor time constants (the first unstable one, if any)."""
    worst = None
    for tau in taus(params):
        p = predict(tau)
        worst = p if worst is None or p.total > worst.total or not p.stable else worst
        if not p.stable:
            break
    return worst  # type: ignore[return-value]


def eso_channel(
    gains: FeedbackGains,
    params: HexarotorParams,
    dt: float,
    noises: tuple[ChannelNoise, ...],
    i: int,
    eps: float,
    coefficients: tuple[float, float, float],
    step: float,
) -> Prediction:
    """The worse (over the two motor time constants) prediction of channel ``i`` with an ESO of time scale eps."""
    beta = (coefficients[0] / eps, coefficients[1] / eps**2, coefficients[2] / eps**3)
    acc = step / params.mass if i < 3 else 0.0
    return worst_over_taus(lambda tau: predicted_error(gains.kp[i], gains.kd[i], dt, tau, noises[i], beta, step=acc),
                            params)  # fmt: skip


def score_observer(
    model: Any,
    gains: FeedbackGains,
    observer_gains: ObserverGains,
    params: HexarotorParams,
    control_dt: float,
    step_n: float = DESIGN_STEP_N,
    reason: str = "",
) -> Tuning:
    """The criterion of :func:`choose_eps` applied to given ADRC gains (each channel at its own eps): a one-candidate
    :class:`Tuning` whose ``chosen.admissible`` says whether the rotors are predicted to stay clear of zero."""
    dt = check_positive("control_dt", control_dt)
    noises = channel_noises(model, dt, params.g)

    def channel(i: int) -> Prediction:
        acc = step_n / params.mass if i < 3 else 0.0
        beta = observer_gains.channel_beta(i)
        return worst_over_taus(
            lambda tau: predicted_error(gains.kp[i], gains.kd[i], dt, tau, noises[i], beta, step=acc), params
        )

    c = score(ChannelOrder(gains.kd).until_unstable(channel), float(observer_gains.eps), params, Allocator(params))
    eps_z = None if observer_gains.channel_eps is None else float(observer_gains.channel_eps[2])
    return Tuning("eps_s", float(observer_gains.eps), c, (c,), eps_z, resolve_model(model), reason)


def score_boundary_layer(
    model: Any,
    gains: SMCGains,
    params: HexarotorParams,
    control_dt: float,
    step_n: float = DESIGN_STEP_N,
    reason: str = "",
) -> Tuning:
    """The criterion of :func:`choose_boundary_layer` applied to given SMC gains (each channel at its own phi)."""
    dt = check_positive("control_dt", control_dt)
    noises = channel_noises(model, dt, params.g)

    def channel(i: int) -> Prediction:
        acc = step_n / params.mass if i < 3 else 0.0
        eq = (gains.kp[i] * gains.lam[i] / gains.phi[i], gains.kp[i] / gains.phi[i] + gains.kd[i])
        return worst_over_taus(
            lambda tau: predicted_error(0.0, 0.0, dt, tau, noises[i], None, step=acc, switching=eq), params
        )

    order = ChannelOrder(gains.boundary_layer_equivalent().kd)
    offset = params.g * gains.phi[2] / (gains.kp[2] * gains.lam[2])
    c = score(order.until_unstable(channel), float(gains.phi[0]), params, Allocator(params), offset)
    return Tuning("phi", float(gains.phi[0]), c, (c,), None, resolve_model(model), reason)
