"""What measurement noise and a stated disturbance do to one sampled control channel, and the
observer bandwidth (or SMC boundary layer) that balances them: pure numpy.

The channel is the one of :mod:`~hexa_gym.controllers.stability`: a double integrator driven
through the motor lag, a zero-order hold at ``dt``, the feedback ``u = -kp y - kd v - x3_hat``
(ADRC, eq. 29 at a set point) fed by the linear part of the ESO (eq. 30, first-order hold of the
measured pose), or the SMC boundary-layer law (eq. 43 inside the layer, no observer). What the
controller sees is the measurement of :class:`hexa_gym.disturbances.sensing.SensingModel`: the pose ``y`` and
rate ``v``, ``delay`` control steps old, refreshed every ``hold`` steps and held in between, with
white noise of variance ``var_y``, ``var_v`` added at each refresh. Attitude noise also turns the
thrust: it enters the lateral channels as an acceleration noise of ``g sigma_eta`` (``var_a``).

Everything is linear and periodic with period ``hold``, so the steady covariance of the
closed-loop state follows from a discrete Lyapunov equation on the lifted (one-period) system,
:func:`discrete_lyapunov`, and the response to a force step from a deterministic run of the same
matrices. :func:`predicted_error` gives both; :func:`choose_eps` and :func:`choose_boundary_layer`
minimise ``sqrt(noise RMS^2 + step peak^2)`` over a grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from hexa_gym.controllers.delay import lifted_couplings, lifted_N, unit_circle_verdict, unstable_count
from hexa_gym.controllers.stability import observer_step, zoh_discretize

Array = NDArray[np.float64]

DESIGN_STEP_N = 0.5
"""Force step (N) the tuning rule is designed against: the size of the paper's wind (eqs. 41-42).
Stated, never taken from a scenario: every policy is tuned knowing the sensing model only."""
DESIGN_HORIZON_S = 3.0
"""How long after the design step its peak deviation is looked for, s."""
EPS_GRID_S: tuple[float, ...] = tuple(float(v) for v in np.round(np.geomspace(0.03, 0.3, 31), 5))
"""Candidate observer time scales eps, s. The grid starts at the default 0.03 s, whose robustness to an
input-effectiveness error (0.23x-4x, :mod:`~hexa_gym.controllers.gains`) was checked: a faster observer
is never proposed, so perfect sensing gets the default back."""


LONG_DELAY_STEPS = 64
"""Delays (control steps) above this are scored by :func:`_predicted_error_long` (frequency domain, matrices
of the loop's own size) instead of the lifted matrices of :func:`predicted_error`, whose size grows with
the delay (cost ~ delay^3); below it the lifted matrices are the cheaper of the two."""


def discrete_lyapunov(A: Array, Q: Array, tol: float = 1e-13, max_iter: int = 60) -> Array:
    """``P = A P A^T + Q`` for a Schur-stable ``A`` (doubling: ``P = sum_k A^k Q A^kT``).

    Raises ``ValueError`` if ``A`` has a spectral radius >= 1 (no steady covariance).
    """
    if float(np.max(np.abs(np.linalg.eigvals(A)))) >= 1.0:
        raise ValueError("the closed loop is unstable (spectral radius >= 1): no steady-state covariance")
    P, Ak = Q.copy(), A.copy()
    for _ in range(max_iter):
        step = Ak @ P @ Ak.T
        P = P + step
        Ak = Ak @ Ak
        if np.max(np.abs(step)) <= tol * max(1.0, float(np.max(np.abs(P)))):
            break
    return 0.5 * (P + P.T)


@dataclass(frozen=True)
class ChannelNoise:
    """Measurement noise of one channel, per refresh (variances in the channel's units squared).

    ``var_y`` (m^2 or rad^2) on the pose, ``var_v`` ((m/s)^2, (rad/s)^2) on its rate, ``var_a``
    ((m/s^2)^2) acceleration noise per control step (attitude noise turning the thrust).
    ``delay`` whole control steps; ``refresh`` the periodic pattern of control steps at which a
    new measurement arrives (``(True,)``: every step; 250 Hz control with a 100 Hz sensor:
    ``(True, False, True, False, False)``).
    """

    var_y: float = 0.0
    var_v: float = 0.0
    var_a: float = 0.0
    delay: int = 0
    refresh: tuple[bool, ...] = (True,)


def refresh_pattern(rate_hz: float | None, control_dt: float) -> tuple[bool, ...]:
    """Control steps (one period) at which a ``rate_hz`` sensor delivers a new measurement.

    Step ``k`` refreshes when ``floor(k dt rate)`` increases (step 0 always does); ``None`` or a
    rate at the control rate gives ``(True,)``. The period is at most 50 steps (the rate is
    rounded to make it so).
    """
    if rate_hz is None or rate_hz * control_dt >= 1.0 - 1e-9:
        return (True,)
    ratio = rate_hz * control_dt  # measurements per control step
    for period in range(1, 51):
        if abs(ratio * period - round(ratio * period)) < 1e-6:
            break
    ticks = np.floor(np.arange(period + 1) * ratio + 1e-9)
    return (True,) + tuple(bool(ticks[k] > ticks[k - 1]) for k in range(1, period))


@dataclass(frozen=True)
class Prediction:
    """Predicted position error of one channel: ``noise_rms`` (steady RMS from the noise) and
    ``step_peak`` (peak deviation after the design step), both in the channel's units; ``command_rms``
    is the RMS of the noise in the commanded acceleration (m/s^2 or rad/s^2); ``radius`` the spectral
    radius of the one-period loop (NaN for a stable loop whose delay exceeds :data:`LONG_DELAY_STEPS`:
    not computed, see :func:`_predicted_error_long`)."""

    noise_rms: float
    step_peak: float
    command_rms: float
    radius: float

    @property
    def stable(self) -> bool:
        """True when the sampled loop is stable (spectral radius below 1, or not computed for that reason)."""
        return not self.radius >= 1.0

    @property
    def total(self) -> float:
        return math.hypot(self.noise_rms, self.step_peak)


@lru_cache(maxsize=512)
def _plant_step(dt: float, tau: float) -> tuple[Array, Array]:
    """Zero-order-hold step of the plant (pos, vel, motor-lagged acc) over ``dt``: columns command, disturbance.

    Cached: a tuning rule asks for the same two motor lags at one rate hundreds of times."""
    Ap = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0 / tau]])
    Bp = np.array([[0.0, 0.0], [0.0, 1.0], [1.0 / tau, 0.0]])
    Ad, Bd = zoh_discretize(Ap, Bp, dt)
    Ad.setflags(write=False)
    Bd.setflags(write=False)
    return Ad, Bd


def _loop_matrices(
    kp: float,
    kd: float,
    dt: float,
    tau: float,
    beta: tuple[float, float, float] | None,
    delay: int,
    refresh: bool,
    switching: tuple[float, float] | None = None,
) -> tuple[Array, Array, Array, Array]:
    """One control step of the noisy channel: ``s+ = T s + E n + Bw d``, ``u = Cu s + Du n``.

    State ``s = [pos, vel, acc (3), history of (pos, vel) (2 delay), z_prev (3), u_prev, held (y, v)]``;
    noise ``n = (n_y, n_v, n_a)``; ``d`` an acceleration disturbance. ``switching = (kp_eq, kd_eq)``
    replaces the ADRC law by the linear SMC law inside the boundary layer (no observer).
    """
    Ad, Bd = _plant_step(float(dt), float(tau))
    nh = 2 * delay
    i_hist, i_z, i_u, i_h = 3, 3 + nh, 6 + nh, 7 + nh
    ns = 9 + nh
    nn = 3
    width = ns + nn  # linear maps as rows over [s, n]
    # delayed noise-free measurement (pos, vel)
    meas = np.zeros((2, width))
    if delay == 0:
        meas[0, 0] = meas[1, 1] = 1.0
    else:
        meas[0, i_hist + nh - 2] = meas[1, i_hist + nh - 1] = 1.0
    if refresh:
        held = meas.copy()
        held[0, ns] = held[1, ns + 1] = 1.0
    else:
        held = np.zeros((2, width))
        held[0, i_h] = held[1, i_h + 1] = 1.0
    z = np.zeros((3, width))
    if switching is None:
        Phi, G, Gr = observer_step(float(dt), tuple(float(b) for b in beta))  # type: ignore[union-attr]
        z[:, i_z : i_z + 3] = Phi
        z[:, i_h] += G[:, 0] - Gr
        z += np.outer(Gr, held[0])
        z[:, i_u] += G[:, 1]
        u = -kp * held[0] - kd * held[1] - z[2]
    else:
        kp_eq, kd_eq = switching
        u = -kp_eq * held[0] - kd_eq * held[1]
    rows = np.zeros((ns, width))
    rows[0:3, 0:3] = Ad
    rows[0:3] += np.outer(Bd[:, 0], u)
    rows[0:3, ns + 2] += Bd[:, 1]  # acceleration noise enters like a disturbance
    if delay:
        rows[i_hist, 0] = rows[i_hist + 1, 1] = 1.0  # newest (pos, vel)
        for j in range(2, nh):
            rows[i_hist + j, i_hist + j - 2] = 1.0
    rows[i_z : i_z + 3] = z
    rows[i_u] = u
    rows[i_h : i_h + 2] = held
    T, E = rows[:, :ns], rows[:, ns:]
    Bw = np.zeros((ns, 1))
    Bw[0:3, 0] = Bd[:, 1]
    return T, E, Bw, u[None, :]


def predicted_error(
    kp: float,
    kd: float,
    dt: float,
    tau: float,
    noise: ChannelNoise,
    beta: tuple[float, float, float] | None = None,
    step: float = 0.0,
    horizon_s: float = DESIGN_HORIZON_S,
    switching: tuple[float, float] | None = None,
) -> Prediction:
    """Noise RMS and design-step peak for one channel (see the module docstring).

    Parameters
    ----------
    kp, kd:
        Feedback gains (1/s^2, 1/s) of the ADRC law; ignored when ``switching`` is given.
    dt, tau:
        Control period and motor time constant, s.
    noise:
        :class:`ChannelNoise` of the channel.
    beta:
        Observer gains ``(beta1, beta2, beta3)`` (ADRC); ``None`` with ``switching`` for SMC.
    step:
        Acceleration step (m/s^2) whose peak deviation is reported, e.g. ``DESIGN_STEP_N / m``.
    switching:
        ``(kp lam / phi, kp / phi + kd)``: the SMC law inside its boundary layer.

    A delay of more than :data:`LONG_DELAY_STEPS` steps is not lifted into one big matrix (its
    eigenvalues and Lyapunov equation would cost the cube of the delay): see
    :func:`_predicted_error_long`, which answers the same question at a cost linear in the delay.

    Cached (the result is immutable): a tuning rule's searches ask for the same channel about three times over.
    """
    return _predicted_error(
        float(kp), float(kd), float(dt), float(tau), noise, None if beta is None else tuple(map(float, beta)),
        float(step), float(horizon_s), None if switching is None else tuple(map(float, switching)),
    )  # fmt: skip


@lru_cache(maxsize=16384)
def _predicted_error(
    kp: float,
    kd: float,
    dt: float,
    tau: float,
    noise: ChannelNoise,
    beta: tuple[float, ...] | None,
    step: float,
    horizon_s: float,
    switching: tuple[float, ...] | None,
) -> Prediction:
    """:func:`predicted_error` on hashable arguments."""
    pattern = tuple(bool(v) for v in noise.refresh) or (True,)
    hold = len(pattern)
    if int(noise.delay) > LONG_DELAY_STEPS:
        return _predicted_error_long(kp, kd, dt, tau, noise, beta, step, horizon_s, switching)
    by_refresh = {r: _loop_matrices(kp, kd, dt, tau, beta, int(noise.delay), r, switching) for r in set(pattern)}
    mats = [by_refresh[r] for r in pattern]  # two kinds of step (refresh or hold): each built once
    Sigma = np.diag([noise.var_y, noise.var_v, noise.var_a])
    ns = mats[0][0].shape[0]
    A_per, Q_per = np.eye(ns), np.zeros((ns, ns))
    for T, E, _, _ in mats:  # lift one period: s_{k+hold} = A_per s_k + noise
        A_per = T @ A_per
        Q_per = T @ Q_per @ T.T + E @ Sigma @ E.T
    radius = float(np.max(np.abs(np.linalg.eigvals(A_per)))) ** (1.0 / hold)
    if radius >= 1.0:
        return Prediction(math.inf, math.inf, math.inf, radius)
    P = discrete_lyapunov(A_per, Q_per)
    var_pos, var_u = 0.0, 0.0
    for T, E, _, Cu in mats:  # average over the phases of the period
        var_pos += P[0, 0]
        var_u += float((Cu[:, :ns] @ P @ Cu[:, :ns].T)[0, 0] + (Cu[:, ns:] @ Sigma @ Cu[:, ns:].T)[0, 0])
        P = T @ P @ T.T + E @ Sigma @ E.T
    peak = step_peak([(T, Bw[:, 0] * step) for T, _, Bw, _ in mats], int(round(horizon_s / dt))) if step else 0.0
    return Prediction(math.sqrt(var_pos / hold), peak, math.sqrt(var_u / hold), radius)


def step_peak(phases: list[tuple[Array, Array]], steps: int) -> float:
    """``max |s[0]|`` over ``s_1 ... s_steps`` of ``s_(k+1) = T_(k mod h) s_k + b_(k mod h)``, ``s_0 = 0``.

    The same sums as that loop, in ``log2(steps / h)`` matrix products instead of ``steps`` matrix-vector ones:
    with a constant input the state after ``m + L`` periods is ``A^L x_m + x_L`` (``A`` the period map, ``x_m``
    the state after ``m`` periods), so the period-start states double at each product; the states inside a
    period follow from the period-start one by the phases' partial products.
    """
    h = len(phases)
    ns = phases[0][0].shape[0]
    Psi, f = [np.eye(ns)], [np.zeros(ns)]  # s_(m h + j) = Psi_j x_m + f_j
    for T, b in phases:
        Psi.append(T @ Psi[-1])
        f.append(T @ f[-1] + b)
    A, x_next = Psi[h], f[h]  # period map, and x_1
    periods = -(-steps // h)
    X = np.zeros((1, ns))  # x_0 ... x_(L-1), as rows
    AL, xL = A, x_next  # A^L and x_L, L = len(X)
    while len(X) < periods:
        X = np.concatenate([X, X @ AL.T + xL])
        AL, xL = AL @ AL, AL @ xL + xL
    X = X[:periods]
    rows = np.stack([P[0] for P in Psi[1:]])  # pos of s_(m h + j) for j = 1 ... h, from x_m
    pos = X @ rows.T + np.array([v[0] for v in f[1:]])
    return float(np.max(np.abs(pos.reshape(-1)[:steps])))


def _core_matrices(
    kp: float,
    kd: float,
    dt: float,
    tau: float,
    beta: tuple[float, float, float] | None,
    refresh: bool,
    switching: tuple[float, float] | None,
) -> tuple[Array, Array, Array, Array, Array, Array, Array]:
    """One control step of the loop with the delayed measurement as an input (any delay).

    ``c+ = A c + D y_old + E n + Bw d`` and ``u = Cu c + Du_old y_old + Du n``, where ``c`` is the
    loop's state without the delay line (9 entries: plant 3, observer 3, last command, held (y, v))
    and ``y_old`` the clean (pos, vel) the sensor delivers now, i.e. ``c[0:2]`` some steps ago.
    Read off :func:`_loop_matrices` with a one-step delay line, whose two history entries are
    exactly that input.
    """
    T, E, Bw, Cu = _loop_matrices(kp, kd, dt, tau, beta, 1, refresh, switching)
    ns = T.shape[0]
    core = [0, 1, 2, *range(5, ns)]
    hist = [3, 4]
    return (T[np.ix_(core, core)], T[np.ix_(core, hist)], E[core], Bw[core], Cu[:, core][0], Cu[:, hist][0],
            Cu[0, ns:])  # fmt: skip


def _predicted_error_long(
    kp: float,
    kd: float,
    dt: float,
    tau: float,
    noise: ChannelNoise,
    beta: tuple[float, float, float] | None,
    step: float,
    horizon_s: float,
    switching: tuple[float, float] | None,
) -> Prediction:
    """:func:`predicted_error` for a long delay, in the frequency domain on small matrices.

    The loop is lifted over its period with the delay as a power of ``w`` (:func:`unstable_count`),
    so every matrix is ``h x 9`` square whatever the delay; only the number of frequency samples
    grows (linearly) with it.

    1. Stability: :func:`~hexa_gym.controllers.delay.unit_circle_verdict` (from the delay-free loop, at a cost
       that hardly grows with the delay) answers an unstable loop at once; a stable one is counted again by
       :func:`unstable_count` on the unit circle, whose grid the noise integral uses.
    2. Noise: by Parseval, the summed squared impulse responses that the Lyapunov equation of
       :func:`predicted_error` adds up equal the mean of ``|H(w)|^2`` over the unit circle, with
       ``H = N^-1 B`` the lifted transfer from the noise of every phase to the position and the
       command of every phase; the uniform grid of step 1 (a trapezoid rule on a periodic function,
       whose error is the impulse response's tail beyond the grid length) evaluates it.
    3. Step peak: a time-domain run of the small loop over the horizon, the delay as a ring buffer.
    4. ``radius``: 1.0 for an unstable loop; NaN (not computed: below 1) for a stable one.
    """
    pattern = tuple(bool(v) for v in noise.refresh) or (True,)
    h = len(pattern)
    delay = int(noise.delay)
    by_refresh = {r: _core_matrices(kp, kd, dt, tau, beta, r, switching) for r in set(pattern)}
    cores = [by_refresh[r] for r in pattern]
    if unit_circle_verdict(cores, delay):  # a root found outside the unit circle with 2h-square matrices: cheaply
        return Prediction(math.inf, math.inf, math.inf, 1.0)
    n_out, samples = unstable_count(cores, delay)
    if n_out > 0:
        return Prediction(math.inf, math.inf, math.inf, 1.0)
    nc = cores[0][0].shape[0]
    size = h * nc
    sd = np.sqrt(np.array([noise.var_y, noise.var_v, noise.var_a]))
    couplings = lifted_couplings(cores, delay)
    chunk = max(64, 2**20 // (size * size))
    var_pos = var_u = 0.0
    for a in range(0, samples, chunk):
        w = np.exp(2j * np.pi * np.arange(a, min(a + chunk, samples)) / samples)
        B = np.zeros((len(w), size, 3 * h), dtype=complex)
        CU = np.zeros((len(w), h, size), dtype=complex)
        DU = np.zeros((h, 3 * h))
        for i, (_A, _D, E, _Bw, Cu, Cd, Du) in enumerate(cores):
            nxt = (i + 1) % h
            scale = 1.0 / w if nxt == 0 else np.ones_like(w)
            B[:, nxt * nc : (nxt + 1) * nc, 3 * i : 3 * i + 3] = scale[:, None, None] * (E * sd)
            CU[:, i, i * nc : (i + 1) * nc] += Cu
            q, src = divmod(i - delay, h)
            CU[:, i, src * nc : src * nc + 2] += w[:, None] ** q * Cd
            DU[i, 3 * i : 3 * i + 3] = Du * sd
        H = np.linalg.solve(lifted_N(couplings, nc, size, w), B)
        var_pos += float(np.sum(np.abs(H[:, 0::nc, :]) ** 2))
        var_u += float(np.sum(np.abs(CU @ H + DU) ** 2))
    var_pos, var_u = var_pos / (samples * h), var_u / (samples * h)
    peak = 0.0
    if step:
        c = np.zeros(nc)
        ring = np.zeros((delay, 2))
        for k in range(int(round(horizon_s / dt))):
            A, D, _E, Bw, *_rest = cores[k % h]
            y_old = ring[k % delay].copy()
            ring[k % delay] = c[0:2]
            c = A @ c + D @ y_old + Bw[:, 0] * step
            peak = max(peak, abs(float(c[0])))
    return Prediction(math.sqrt(var_pos), peak, math.sqrt(var_u), math.nan)
