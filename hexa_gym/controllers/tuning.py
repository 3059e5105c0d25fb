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
from typing import Any

import numpy as np

from hexa_gym.controllers.candidates import (
    COARSE_DELAY_STEPS,
    LONG_DELAY_GRID_STRIDE,
    PHI_GRID,
    THRUST_SIGMAS,
    Candidate,
    ChannelOrder,
    Tuning,
    channel_noises,
    check_positive,
    coarse_grid,
    control_period,
    describe_model,
    eso_channel,
    pick,
    resolve_model,
    score,
    score_boundary_layer,
    score_observer,
    worst_over_taus,
)
from hexa_gym.controllers.gains import FeedbackGains, ObserverGains, SMCGains
from hexa_gym.controllers.noise import DESIGN_STEP_N, EPS_GRID_S, Prediction, predicted_error
from hexa_gym.model.allocation import Allocator
from hexa_gym.model.params import DEFAULT_CONTROL_HZ, HexarotorParams

__all__ = [
    "COARSE_DELAY_STEPS",
    "LATERAL_BANDWIDTHS_RAD_S",
    "LATERAL_ERROR_FOR_AUTHORITY_M",
    "LONG_DELAY_GRID_STRIDE",
    "PHI_GRID",
    "THRUST_SIGMAS",
    "Candidate",
    "Tuning",
    "channel_noises",
    "choose_boundary_layer",
    "choose_eps",
    "choose_gains_and_eps",
    "coarse_grid",
    "control_period",
    "describe_model",
    "observer_gains_for",
    "resolve_model",
    "score_boundary_layer",
    "score_observer",
    "warn_if_inadmissible",
    "warn_if_saturating",
]

LATERAL_BANDWIDTHS_RAD_S: tuple[float, ...] = (3.0, 3.5, 4.0, 4.5, 5.0)
"""Candidate lateral (x, y) feedback bandwidths w (kp = w^2, kd = 2 w) tried with the default gains."""
LATERAL_ERROR_FOR_AUTHORITY_M = 0.1
"""A lateral position error this large (m) may ask at most the weakest lateral authority: ``kp <= a_min / 0.1``."""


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
    dt = check_positive("control_dt", control_dt)
    step = check_positive("step_n", step_n, allow_zero=True)
    noises = channel_noises(model, dt, params.g)
    grid = coarse_grid(grid, noises)
    alloc = Allocator(params)
    cache: dict[tuple[float, int], Prediction] = {}

    def pred(eps: float, i: int) -> Prediction:
        if (eps, i) not in cache:
            cache[(eps, i)] = eso_channel(gains, params, dt, noises, i, eps, coefficients, step)
        return cache[(eps, i)]

    cands = []
    order = ChannelOrder(gains.kd)
    for eps in grid:
        check_positive("grid (eps, s)", eps)
        cands.append(score(order.until_unstable(lambda i, e=float(eps): pred(e, i)), float(eps), params, alloc))
    tuning = pick("eps_s", cands)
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
        c = score(preds, float(eps), params, alloc)
        z_total = math.hypot(preds[2].noise_rms, preds[2].step_peak)
        z_cands.append((c.admissible, z_total, c))
    ok = [t for t in z_cands if t[0]]
    eps_z = min(ok, key=lambda t: t[1])[2].value if ok else tuning.value
    chosen = score([*common[:2], pred(eps_z, 2), *common[3:]], tuning.value, params, alloc)
    return Tuning("eps_s", tuning.value, chosen, tuning.candidates, eps_z)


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
    dt = check_positive("control_dt", control_dt)
    step = check_positive("step_n", step_n, allow_zero=True)
    noises = channel_noises(model, dt, params.g)
    grid = coarse_grid(grid, noises)
    alloc = Allocator(params)
    cands = []
    order = ChannelOrder(gains.boundary_layer_equivalent().kd)
    for phi in grid:
        check_positive("grid (phi)", phi)

        def channel(i: int, phi: float = float(phi)) -> Prediction:
            acc = step / params.mass if i < 3 else 0.0
            eq = (gains.kp[i] * gains.lam[i] / phi, gains.kp[i] / phi + gains.kd[i])
            return worst_over_taus(
                lambda tau: predicted_error(0.0, 0.0, dt, tau, noises[i], None, step=acc, switching=eq), params
            )

        offset = params.g * phi / (gains.kp[2] * gains.lam[2])
        cands.append(score(order.until_unstable(channel), float(phi), params, alloc, offset))
    tuning = pick("phi", cands)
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
