"""Tuning rules from a sensing model: the ADRC observer time scale eps and the SMC boundary layer.

Both rules know the same things: the airframe's nominal params, the control rate, the feedback
gains and the sensing model (:class:`hexa_gym.disturbances.sensing.SensingModel`), never the disturbance a
scenario will apply. Each candidate is scored with :func:`hexa_gym.controllers.noise.predicted_error`
on the position channels (x, y, z):

* ``noise_rms_m``: the predicted steady RMS of the 3-D position error from the measurement noise
  (discrete Lyapunov equation of the sampled loop with motor lag, delay and sample-and-hold);
* ``step_peak_m``: the largest peak deviation after a stated force step of
  :data:`~hexa_gym.controllers.noise.DESIGN_STEP_N` (0.5 N, the paper's wind) along x, y or z;
* ``total_m = sqrt(noise_rms^2 + step_peak^2 + offset^2)`` (``offset``: SMC's known gravity offset in z);
* ``thrust_std_n``: the predicted noise in the rotor thrusts, from the noise in the commanded
  acceleration of all six channels mapped through the allocation (channels taken independent).

A candidate is admissible when its sampled loop is stable in every channel and
``THRUST_SIGMAS * thrust_std_n`` stays below the hover thrust per rotor (else noise alone would
drive rotors to zero, which the prioritised allocation can only soften); the rule returns the
admissible candidate with the smallest ``total_m`` (the least noisy one if none is admissible).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hexa_gym.controllers.gains import FeedbackGains, ObserverGains, SMCGains
from hexa_gym.controllers.noise import (
    DESIGN_STEP_N,
    EPS_GRID_S,
    ChannelNoise,
    Prediction,
    predicted_error,
    refresh_pattern,
)
from hexa_gym.model.allocation import Allocator
from hexa_gym.model.params import DEFAULT_CONTROL_HZ, GRAVITY, HexarotorParams

THRUST_SIGMAS = 3.0
"""How many standard deviations of thrust noise must fit between the hover thrust and zero."""
LATERAL_BANDWIDTHS_RAD_S: tuple[float, ...] = (3.0, 3.5, 4.0, 4.5, 5.0)
"""Candidate lateral (x, y) feedback bandwidths w (kp = w^2, kd = 2 w) tried with the default gains."""
LATERAL_ERROR_FOR_AUTHORITY_M = 0.1
"""A lateral position error this large (m) may ask at most the weakest lateral authority: ``kp <= a_min / 0.1``."""
COARSE_DELAY_STEPS = 16
"""Delays (control steps) above this get a coarse candidate grid (:data:`LONG_DELAY_GRID_STRIDE`)."""
LONG_DELAY_GRID_STRIDE = 6
"""With a delay above :data:`COARSE_DELAY_STEPS` steps, the rules score every 6th
candidate of their grid (and the last), and :func:`choose_gains_and_eps` only the first lateral bandwidth
(the slowest, the most tolerant of delay): this bounds the time a long delay costs."""
PHI_GRID: tuple[float, ...] = tuple(float(v) for v in np.round(np.geomspace(0.05, 20.0, 40), 4))
"""Candidate SMC boundary-layer widths phi (m/s, rad/s)."""


def _check_positive(name: str, value: Any, allow_zero: bool = False) -> float:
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
        return _check_positive("control_dt", control_dt)
    hz = DEFAULT_CONTROL_HZ if control_hz is None else control_hz
    if isinstance(hz, bool) or not isinstance(hz, int | float | np.integer | np.floating):
        raise ValueError(f"control_hz must be a finite number > 0 (Hz), got {control_hz!r}")
    return 1.0 / _check_positive("control_hz", hz)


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
    dt = _check_positive("control_dt", control_dt)
    delay = int(round(_check_positive("model.delay_s", model.delay_s, allow_zero=True) / dt))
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
                "predicted_thrust_std_n": c.thrust_std_n, "predicted_admissible": c.admissible}  # fmt: skip


def describe_model(model: Any) -> dict[str, Any]:
    """A sensing model's figures that the rules use, JSON-friendly: the noise sigma per channel (sqrt of the
    variance, bias excluded), the delay in s and the rate in Hz."""
    v1 = np.sqrt(np.asarray(model.variance_x1, dtype=float))
    v2 = np.sqrt(np.asarray(model.variance_x2, dtype=float))
    return {"sigma_x1": [round(float(x), 6) for x in v1], "sigma_x2": [round(float(x), 6) for x in v2],
            "delay_s": float(model.delay_s), "rate_hz": None if model.rate_hz is None else float(model.rate_hz)}  # fmt: skip


def _thrust_std(cmd_rms: list[float], params: HexarotorParams, allocator: Allocator) -> float:
    """Largest rotor-thrust noise std (N) from per-channel commanded-acceleration noise (independent)."""
    scale = np.array([params.mass] * 3 + list(params.inertia))  # acceleration -> force / torque (near hover)
    wrench_std = scale * np.asarray(cmd_rms)
    return float(np.max(np.sqrt((allocator.pinv**2) @ wrench_std**2)))


def _score(preds: list[Prediction], value: float, params: HexarotorParams, alloc: Allocator, offset: float = 0.0):
    stable = len(preds) == 6 and all(p.stable for p in preds)
    if not stable:
        return Candidate(value, math.inf, math.inf, math.inf, math.inf, False, False)
    noise = math.sqrt(sum(p.noise_rms**2 for p in preds[:3]))
    peak = max(p.step_peak for p in preds[:3])
    thrust = _thrust_std([p.command_rms for p in preds], params, alloc)
    ok = THRUST_SIGMAS * thrust <= params.hover_thrust
    return Candidate(value, noise, peak, math.sqrt(noise**2 + peak**2 + offset**2), thrust, True, ok)


def _pick(parameter: str, cands: list[Candidate]) -> Tuning:
    good = [c for c in cands if c.admissible]
    if good:
        best = min(good, key=lambda c: c.total_m)
    else:
        best = min(cands, key=lambda c: (c.thrust_std_n, c.total_m))
    return Tuning(parameter, best.value, best, tuple(cands))


def _taus(params: HexarotorParams) -> tuple[float, ...]:
    return (params.tau_up, params.tau_down)


def choose_eps(
    model: Any,
    gains: FeedbackGains | None = None,
    params: HexarotorParams | None = None,
    control_dt: float = 1.0 / DEFAULT_CONTROL_HZ,
    step_n: float = DESIGN_STEP_N,
    grid: tuple[float, ...] = EPS_GRID_S,
    coefficients: tuple[float, float, float] = (3.0, 3.0, 1.0),
) -> Tuning:
    """The ADRC observer time scale eps (s) for a sensing model (see the module docstring).

    Then a second, faster eps for z alone (``Tuning.value_z``): the smallest total z error
    ``sqrt(noise_z^2 + step_peak_z^2)`` among the admissible eps at most the common one, the
    others held at the common one (a z force is cheap for the rotors: all six push along z).

    Raises ``ValueError`` naming the argument for a NaN or negative ``control_dt``, ``step_n``
    or grid value, or a model with NaN / negative noise.
    """
    gains = FeedbackGains() if gains is None else gains
    params = HexarotorParams() if params is None else params
    dt = _check_positive("control_dt", control_dt)
    step = _check_positive("step_n", step_n, allow_zero=True)
    noises = channel_noises(model, dt, params.g)
    grid = coarse_grid(grid, noises)
    alloc = Allocator(params)
    cache: dict[tuple[float, int], Prediction] = {}

    def pred(eps: float, i: int) -> Prediction:
        if (eps, i) not in cache:
            cache[(eps, i)] = _eso_channel(gains, params, dt, noises, i, eps, coefficients, step)
        return cache[(eps, i)]

    cands = []
    order = _ChannelOrder(gains.kd)
    for eps in grid:
        _check_positive("grid (eps, s)", eps)
        cands.append(_score(order.until_unstable(lambda i, e=float(eps): pred(e, i)), float(eps), params, alloc))
    tuning = _pick("eps_s", cands)
    if not tuning.chosen.stable:  # nothing on the grid is stable: no faster z either
        return Tuning("eps_s", tuning.value, tuning.chosen, tuning.candidates, tuning.value)
    # z: its force costs the rotors little (all six push along it), so it may get a faster observer;
    # the same criterion, restricted to z, with the other channels at the common eps
    common = [pred(tuning.value, i) for i in range(6)]
    z_cands = []
    for eps in grid:
        if eps > tuning.value:
            break
        preds = list(common)
        preds[2] = pred(float(eps), 2)
        c = _score(preds, float(eps), params, alloc)
        z_total = math.hypot(preds[2].noise_rms, preds[2].step_peak)
        z_cands.append((c.admissible, z_total, c))
    ok = [t for t in z_cands if t[0]]
    eps_z = min(ok, key=lambda t: t[1])[2].value if ok else tuning.value
    chosen = _score([*common[:2], pred(eps_z, 2), *common[3:]], tuning.value, params, alloc)
    return Tuning("eps_s", tuning.value, chosen, tuning.candidates, eps_z)


def coarse_grid(grid: tuple[float, ...], noises: tuple[ChannelNoise, ...]) -> tuple[float, ...]:
    """``grid``, or every :data:`LONG_DELAY_GRID_STRIDE`-th value of it (and its last) when the delay exceeds
    :data:`COARSE_DELAY_STEPS`: each score then costs a computation that grows with the delay, and such a loop
    is stable for the slowest candidates at most."""
    if noises[0].delay <= COARSE_DELAY_STEPS:
        return grid
    picked = tuple(grid[::LONG_DELAY_GRID_STRIDE])
    return picked if picked[-1] == grid[-1] else (*picked, grid[-1])


class _ChannelOrder:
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


def _worst_over_taus(predict: Any, params: HexarotorParams) -> Prediction:
    """The worse prediction over the two motor time constants (the first unstable one, if any)."""
    worst = None
    for tau in _taus(params):
        p = predict(tau)
        worst = p if worst is None or p.total > worst.total or not p.stable else worst
        if not p.stable:
            break
    return worst  # type: ignore[return-value]


def _eso_channel(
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
    return _worst_over_taus(lambda tau: predicted_error(gains.kp[i], gains.kd[i], dt, tau, noises[i], beta, step=acc),
                            params)  # fmt: skip


def choose_boundary_layer(
    model: Any,
    gains: SMCGains | None = None,
    params: HexarotorParams | None = None,
    control_dt: float = 1.0 / DEFAULT_CONTROL_HZ,
    step_n: float = DESIGN_STEP_N,
    grid: tuple[float, ...] = PHI_GRID,
) -> Tuning:
    """The SMC boundary layer phi (the same for every channel, m/s and rad/s) for a sensing model.

    Inside the layer eq. 43 is the linear law ``kp lam / phi e1 + (kp / phi + kd) e2``; a wider
    layer passes less noise but rejects the step less and leaves the gravity offset
    ``g phi / (kp_z lam_z)`` in z (counted in ``total_m``). Same criterion as :func:`choose_eps`.
    """
    params = HexarotorParams() if params is None else params
    gains = SMCGains.scaled_to_authority(params) if gains is None else gains
    dt = _check_positive("control_dt", control_dt)
    step = _check_positive("step_n", step_n, allow_zero=True)
    noises = channel_noises(model, dt, params.g)
    grid = coarse_grid(grid, noises)
    alloc = Allocator(params)
    cands = []
    order = _ChannelOrder(gains.boundary_layer_equivalent().kd)
    for phi in grid:
        _check_positive("grid (phi)", phi)

        def channel(i: int, phi: float = float(phi)) -> Prediction:
            acc = step / params.mass if i < 3 else 0.0
            eq = (gains.kp[i] * gains.lam[i] / phi, gains.kp[i] / phi + gains.kd[i])
            return _worst_over_taus(
                lambda tau: predicted_error(0.0, 0.0, dt, tau, noises[i], None, step=acc, switching=eq), params
            )

        offset = params.g * phi / (gains.kp[2] * gains.lam[2])
        cands.append(_score(order.until_unstable(channel), float(phi), params, alloc, offset))
    tuning = _pick("phi", cands)
    warn_if_inadmissible("choose_boundary_layer", tuning, params)
    return tuning


def warn_if_inadmissible(rule: str, tuning: Tuning, params: HexarotorParams) -> None:
    """``RuntimeWarning`` naming the predicted thrust noise and its bound when no candidate was admissible."""
    c = tuning.chosen
    if c.admissible or not c.stable:  # an unstable choice gets its own warning
        return
    import warnings

    warnings.warn(
        f"{rule}: no {tuning.parameter} on the grid is admissible for this sensing model: the least noisy choice "
        f"({tuning.parameter} = {tuning.value:g}) predicts a rotor-thrust noise of {c.thrust_std_n:.3g} N std, above "
        f"the bound hover thrust / {THRUST_SIGMAS:g} = {params.hover_thrust / THRUST_SIGMAS:.3g} N "
        f"(hover thrust {params.hover_thrust:.3g} N per rotor): expect rotors to hit zero and the vehicle to crash",
        RuntimeWarning,
        stacklevel=3,
    )


def choose_gains_and_eps(
    model: Any, params: HexarotorParams | None = None, **kwargs: Any
) -> tuple[FeedbackGains, Tuning]:
    """The default feedback gains with the lateral bandwidth, and eps, chosen together for a sensing model.

    For each lateral bandwidth of :data:`LATERAL_BANDWIDTHS_RAD_S` whose ``kp = w^2`` keeps
    ``kp * LATERAL_ERROR_FOR_AUTHORITY_M`` within the weakest lateral acceleration the rotors give at
    hover (docs/paper-notes.md#e8), :func:`choose_eps` is run; the pair with the smallest predicted total wins
    (the other channels keep their defaults).
    """
    from dataclasses import replace

    from hexa_gym.model.dynamics import hover_authority

    params = HexarotorParams() if params is None else params
    base = FeedbackGains()
    a_min = float(np.min(hover_authority(params)[:2])) / params.mass
    best: tuple[FeedbackGains, Tuning] | None = None
    long_delay = channel_noises(model, float(kwargs.get("control_dt", 1.0 / DEFAULT_CONTROL_HZ)))[0].delay
    bandwidths = LATERAL_BANDWIDTHS_RAD_S[:1] if long_delay > COARSE_DELAY_STEPS else LATERAL_BANDWIDTHS_RAD_S
    for w in bandwidths:
        if w > 3.0 and w * w * LATERAL_ERROR_FOR_AUTHORITY_M > a_min:
            continue
        kp, kd = list(base.kp), list(base.kd)
        kp[0] = kp[1] = w * w
        kd[0] = kd[1] = 2.0 * w
        gains = replace(base, kp=tuple(kp), kd=tuple(kd))
        t = choose_eps(model, gains=gains, params=params, **kwargs)
        if best is None or (t.chosen.admissible and t.chosen.total_m < best[1].chosen.total_m):
            best = (gains, t)
    assert best is not None
    return best


def observer_gains_for(
    model: Any, base: ObserverGains | None = None, gains: FeedbackGains | str = "default", **kwargs: Any
) -> tuple[FeedbackGains, ObserverGains, Tuning]:
    """Feedback gains and :class:`ObserverGains` (like ``base``, default ``ObserverGains()``) for a sensing model.

    ``gains="default"``: the lateral bandwidth and eps are chosen together
    (:func:`choose_gains_and_eps`); given gains (or ``"paper"``) are kept and only eps is chosen
    (:func:`choose_eps`). z gets its own faster eps where that helps (``channel_eps``). The sign
    gains ``k`` are scaled down if needed to keep ``k3 < 1/eps`` (eq. 27).
    """
    from dataclasses import replace

    from hexa_gym.controllers.gains import resolve_feedback

    base = ObserverGains() if base is None else base
    if isinstance(gains, str) and gains == "default":
        fb, tuning = choose_gains_and_eps(model, coefficients=base.coefficients, **kwargs)
    else:
        fb = resolve_feedback(gains)
        tuning = choose_eps(model, gains=fb, coefficients=base.coefficients, **kwargs)
    if not tuning.chosen.stable:
        import warnings

        warnings.warn(
            "observer_gains_for: with these feedback gains no eps on the grid gives a stable sampled loop for this "
            "sensing model (delay / hold / rate; docs/paper-notes.md#e9): expect the loop to diverge",
            RuntimeWarning,
            stacklevel=3,
        )
    warn_if_inadmissible("observer_gains_for", tuning, kwargs.get("params") or HexarotorParams())
    eps = tuning.value
    eps_z = tuning.value_z if tuning.value_z is not None else eps
    k = base.k
    if not k[2] < 1.0 / eps:
        k = tuple(v * 0.5 / (eps * k[2]) for v in k)  # type: ignore[assignment]
    channel_eps = None if eps_z == eps else (eps, eps, eps_z, eps, eps, eps)
    return fb, replace(base, eps=eps, k=k, channel_eps=channel_eps), tuning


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
    dt = _check_positive("control_dt", control_dt)
    noises = channel_noises(model, dt, params.g)

    def channel(i: int) -> Prediction:
        acc = step_n / params.mass if i < 3 else 0.0
        beta = observer_gains.channel_beta(i)
        return _worst_over_taus(
            lambda tau: predicted_error(gains.kp[i], gains.kd[i], dt, tau, noises[i], beta, step=acc), params
        )

    c = _score(_ChannelOrder(gains.kd).until_unstable(channel), float(observer_gains.eps), params, Allocator(params))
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
    dt = _check_positive("control_dt", control_dt)
    noises = channel_noises(model, dt, params.g)

    def channel(i: int) -> Prediction:
        acc = step_n / params.mass if i < 3 else 0.0
        eq = (gains.kp[i] * gains.lam[i] / gains.phi[i], gains.kp[i] / gains.phi[i] + gains.kd[i])
        return _worst_over_taus(
            lambda tau: predicted_error(0.0, 0.0, dt, tau, noises[i], None, step=acc, switching=eq), params
        )

    order = _ChannelOrder(gains.boundary_layer_equivalent().kd)
    offset = params.g * gains.phi[2] / (gains.kp[2] * gains.lam[2])
    c = _score(order.until_unstable(channel), float(gains.phi[0]), params, Allocator(params), offset)
    return Tuning("phi", float(gains.phi[0]), c, (c,), None, resolve_model(model), reason)


def warn_if_saturating(who: str, tuning: Tuning, params: HexarotorParams) -> None:
    """``RuntimeWarning`` when gains the user gave are predicted to be unstable or to drive rotors to zero under the
    sensing model of ``tuning`` (from :func:`score_observer` / :func:`score_boundary_layer`)."""
    c = tuning.chosen
    if c.admissible:
        return
    import warnings

    what = f"{tuning.parameter} = {tuning.value:g}"
    if not c.stable:
        why = "gives an unstable sampled loop (delay / hold / rate; docs/paper-notes.md#e9)"
    else:
        why = (
            f"predicts a rotor-thrust noise of {c.thrust_std_n:.3g} N std, above the bound hover thrust / "
            f"{THRUST_SIGMAS:g} = {params.hover_thrust / THRUST_SIGMAS:.3g} N: expect rotors at their limits"
        )
    warnings.warn(
        f"{who}: under the sensing model of the env's SensorNoise, the given {what} {why}; leave the gains out "
        "to have them tuned for it",
        RuntimeWarning,
        stacklevel=3,
    )
