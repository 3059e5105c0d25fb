"""Gains of the classical policies, as frozen dataclasses with validation and presets.

Channels are ordered (x, y, z, roll, pitch, yaw), like ``x1``. Every gain acts in acceleration
units after the ``B2^-1`` inversion (eqs. 23-29): ``kp`` in 1/s^2, ``kd`` in 1/s.

How the defaults were chosen
----------------------------
The env runs the controller at 250 Hz with a zero-order hold, and the motors are first-order
lags with 0.0125 s (up) and 0.025 s (down) time constants. :mod:`~hexa_gym.controllers.stability`
builds that sampled loop per channel (double integrator + motor lag + ZOH + the observer's
linear part) and the defaults were picked to keep it stable with margin at 250 Hz:

* feedback: critically damped double poles at -3 rad/s (x, y), -4 rad/s (z), -10 rad/s (roll,
  pitch) and -6 rad/s (yaw); i.e. ``kp = w^2``, ``kd = 2 w``. Yaw is slower because its authority
  at hover is only about 1.4 N m (docs/paper-notes.md#e11): a 10 deg yaw step asks 0.6 N m. The lateral ``kp = 9``
  turns a 0.2 m position step into the weakest lateral authority (1.8 m/s^2, docs/paper-notes.md#e8); use
  :class:`~hexa_gym.task.trajectories.SetPoint` transitions for larger moves.
* observer: triple pole at ``-1/eps`` with ``eps = 0.03`` s (33 rad/s): 3-10x the feedback
  bandwidth, below the motor pole (40-80 rad/s). The sampled ADRC loop then stays stable for an
  input effectiveness between about 0.23x and 4x the nominal one, in every channel and for both
  motor time constants (``tests/test_controllers.py`` checks the spectral radius).
* sign gains ``k = (0.01, 0.02, 0.05)``, ordered ``k1 < k2 < k3 < 1/eps`` as eq. 27 asks, smoothed
  inside a 1 mm / 1 mrad boundary layer: held over a 4 ms step, the bare sign chatters (see
  :class:`ObserverGains`).

Table 1's gains are a preset (``FeedbackGains.paper()``), not the default: their attitude poles
sit near -0.67 and -1200 rad/s (yaw -0.5 and -5000 rad/s), which is unstable at 250 Hz with the
motor lag (docs/paper-notes.md#e9: stable roll/pitch derivative gains at 250 Hz are about 30-490, yaw 80-430).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexa_gym import validation
from hexa_gym.model.params import GRAVITY, HexarotorParams

Array = NDArray[np.float64]
Vector6 = tuple[float, float, float, float, float, float]

MIN_EPS_S, MAX_EPS_S = 1e-4, 10.0
"""Range of the observer time scale eps, s (poles from -10^4 to -0.1 rad/s; beyond, beta3 = a3/eps^3 overflows)."""
MAX_COEFFICIENT = 1e3
"""Largest observer coefficient a_j (the default is (3, 3, 1))."""
MAX_SUBSTEPS = 1000
"""Most observer integration sub-steps per control step."""

CHANNELS: tuple[str, ...] = ("x", "y", "z", "roll", "pitch", "yaw")
"""Names of the six control channels, in ``x1`` order."""

PAPER_KP: Vector6 = (2.0, 2.0, 20.0, 800.0, 800.0, 2500.0)
"""Table 1, K_1..6 (proportional / switching gains)."""
PAPER_KD: Vector6 = (4.0, 4.0, 25.0, 1200.0, 1200.0, 5000.0)
"""Table 1, K_7..12 (derivative gains)."""
PAPER_LAMBDA: Vector6 = (2.0, 2.0, 10.0, 20.0, 20.0, 20.0)
"""Sliding-surface slopes of eq. 43: ``s = diag(2, 2, 10, 20, 20, 20) x1~ + x2~``."""

DEFAULT_KP: Vector6 = (9.0, 9.0, 16.0, 100.0, 100.0, 36.0)
DEFAULT_KD: Vector6 = (6.0, 6.0, 8.0, 20.0, 20.0, 12.0)


def as_vector6(name: str, value: float | ArrayLike) -> Vector6:
    """Broadcast a real scalar or a 6-sequence to a tuple of 6 finite floats; errors name ``name`` and the channel."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nesting
        raise ValueError(f"{name} must be a scalar or 6 values {CHANNELS}, got {value!r} ({exc})") from None
    if raw.dtype.kind not in "fiu":
        raise TypeError(f"{name} must be a real number or 6 real numbers {CHANNELS}, got {value!r}")
    arr = np.broadcast_to(raw.astype(float), (6,)) if raw.ndim == 0 else raw.astype(float)
    if arr.shape != (6,):
        raise ValueError(f"{name} must be a scalar or 6 values {CHANNELS}, got shape {arr.shape}")
    for ch, v in zip(CHANNELS, arr):
        if not math.isfinite(v):
            raise ValueError(f"{name}[{ch}] must be finite, got {v!r}")
    return tuple(float(v) for v in arr)  # type: ignore[return-value]


def _check_hurwitz2(kp: Vector6, kd: Vector6, what: str) -> None:
    """``s^2 + kd s + kp`` is Hurwitz iff ``kp > 0`` and ``kd > 0``; raise naming the channel."""
    for ch, p, d in zip(CHANNELS, kp, kd):
        if not (p > 0.0 and d > 0.0):
            raise ValueError(
                f"{what}: channel {ch!r} has kp={p!r}, kd={d!r}; the error dynamics s^2 + kd s + kp "
                "are Hurwitz only for kp > 0 and kd > 0"
            )


@dataclass(frozen=True)
class FeedbackGains:
    """``v = K [x1~; x2~]`` of eq. 24 with ``K = [diag(kp) diag(kd)]``.

    Attributes
    ----------
    kp:
        Proportional gains, 1/s^2, one per channel (x, y, z, roll, pitch, yaw).
    kd:
        Derivative gains, 1/s.

    Raises ``ValueError`` (naming the channel) unless every ``s^2 + kd s + kp`` is Hurwitz.
    """

    kp: Vector6 = DEFAULT_KP
    kd: Vector6 = DEFAULT_KD

    def __post_init__(self) -> None:
        object.__setattr__(self, "kp", as_vector6("kp", self.kp))
        object.__setattr__(self, "kd", as_vector6("kd", self.kd))
        _check_hurwitz2(self.kp, self.kd, "FeedbackGains")

    @classmethod
    def paper(cls) -> FeedbackGains:
        """Table 1 as printed (unstable at 250 Hz with the motor lag; docs/paper-notes.md#e9)."""
        return cls(PAPER_KP, PAPER_KD)

    @classmethod
    def from_poles(cls, omega: float | ArrayLike) -> FeedbackGains:
        """Critically damped double pole at ``-omega`` rad/s per channel: ``kp = w^2, kd = 2 w``."""
        w = np.asarray(as_vector6("omega", omega))
        return cls(tuple(w**2), tuple(2.0 * w))  # type: ignore[arg-type]

    def poles(self) -> Array:
        """Continuous closed-loop poles, shape (6, 2) complex: roots of ``s^2 + kd s + kp``."""
        return np.array([np.roots([1.0, d, p]) for p, d in zip(self.kp, self.kd)])


def resolve_feedback(gains: FeedbackGains | str) -> FeedbackGains:
    """``"default"``, ``"paper"`` or a :class:`FeedbackGains`."""
    if isinstance(gains, FeedbackGains):
        return gains
    if not isinstance(gains, str):
        raise TypeError(f"gains must be a FeedbackGains, 'default' or 'paper', got {type(gains).__name__} {gains!r}")
    if gains == "default":
        return FeedbackGains()
    if gains == "paper":
        return FeedbackGains.paper()
    raise ValueError(f"gains must be a FeedbackGains, 'default' or 'paper', got {gains!r}")


@dataclass(frozen=True)
class ObserverGains:
    """Gains of the SMESO, eq. 30, with Hurwitz linear gains (docs/paper-notes.md#e1).

    The linear gains are ``beta_j = a_j / eps^j`` with coefficients ``a = (a1, a2, a3)``; the
    default ``a = (3, 3, 1)`` is a triple pole at ``-1/eps``. (The paper's ``a = (1, 1, 1)`` puts
    two roots on the imaginary axis for every eps and is rejected.)

    Attributes
    ----------
    eps:
        Observer time scale in s, > 0. Default 0.03 s (poles at -33 rad/s).
    k:
        Sign gains ``(k1, k2, k3)`` in (unit)/s, (unit)/s^2, (unit)/s^3 with unit m or rad;
        ``0 < k1 < k2 < k3 < 1/eps`` (eq. 27). :class:`~hexa_gym.controllers.observers.LinearESO`
        ignores them (k = 0).
    coefficients:
        ``(a1, a2, a3)``, all > 0 with ``a1 a2 > a3`` (Routh-Hurwitz for
        ``s^3 + beta1 s^2 + beta2 s + beta3``).
    substeps:
        Internal integration steps per control step (>= 1), for the sign terms.
    boundary_layer:
        Width ``delta`` (m or rad) of a boundary layer that replaces ``sign(e)`` by
        ``sat(e / delta)``; 0 gives the printed ``sign``. Default 1e-3 (1 mm, 1 mrad).
    channel_eps:
        Optional time scale per channel (x, y, z, roll, pitch, yaw), s, overriding ``eps``
        there (``None``: ``eps`` everywhere). The sensing tuning rule uses it to give z, whose
        force costs the rotors little, a faster observer than the lateral channels.

    Notes
    -----
    Why a boundary layer by default: held over a 4 ms step, ``sign(e)`` chatters. Holding hover
    against a 0.5 N side-force step in the env, pure sign with ``k = (0.1, 0.2, 0.3)`` makes the
    rotor commands jump by up to 0.24 rad/s from step to step (0.002 rad/s with the default ``k``,
    which also raises the peak error from 2.7 to 4.0 mm); with the 1 mm layer they are smooth.
    Inside the layer the sign terms act as small extra linear gains ``k / delta = (10, 20, 50)``
    next to ``beta = (100, 3333, 37037)``; outside it they are the paper's sign terms.
    """

    eps: float = 0.03
    k: tuple[float, float, float] = (0.01, 0.02, 0.05)
    coefficients: tuple[float, float, float] = (3.0, 3.0, 1.0)
    substeps: int = 1
    boundary_layer: float = 1e-3
    channel_eps: tuple[float, float, float, float, float, float] | None = None

    def __post_init__(self) -> None:
        if self.channel_eps is not None:
            ce = as_vector6("channel_eps", self.channel_eps)
            if not all(v > 0.0 for v in ce):
                raise ValueError(f"channel_eps must be 6 finite numbers > 0 s, got {self.channel_eps!r}")
            object.__setattr__(self, "channel_eps", ce)
            for v in ce:  # every channel obeys the same conditions as eps
                replace(self, eps=v, channel_eps=None)
        eps = validation.check_range("eps", self.eps, MIN_EPS_S, MAX_EPS_S, "s")
        k = tuple(validation.real_array("k", self.k, (3,)).tolist())
        a = tuple(validation.real_array("coefficients", self.coefficients, (3,)).tolist())
        if not (0.0 < k[0] < k[1] < k[2]):
            raise ValueError(f"sign gains must satisfy 0 < k1 < k2 < k3 (eq. 27), got k={k!r}")
        if not k[2] < 1.0 / eps:
            raise ValueError(f"sign gains must satisfy k3 < 1/eps = {1.0 / eps:.4g} (eq. 27), got k3={k[2]!r}")
        if not all(v > 0.0 for v in a) or not a[0] * a[1] > a[2] or max(a) > MAX_COEFFICIENT:
            raise ValueError(
                f"observer coefficients {a!r} make s^3 + a1/eps s^2 + a2/eps^2 s + a3/eps^3 non-Hurwitz: "
                "need a1, a2, a3 > 0 and a1*a2 > a3 (docs/paper-notes.md#e1: the paper's (1, 1, 1) is marginal)"
                f", each at most {MAX_COEFFICIENT:g}"
            )
        substeps = validation.integer("substeps", self.substeps, 1, MAX_SUBSTEPS)
        delta = validation.check_range("boundary_layer", self.boundary_layer, 0.0, 1e3, "(m, rad)")
        object.__setattr__(self, "eps", eps)
        object.__setattr__(self, "substeps", substeps)
        object.__setattr__(self, "boundary_layer", delta)
        object.__setattr__(self, "k", k)
        object.__setattr__(self, "coefficients", a)
        if delta > 0.0:  # inside the layer the gains are beta + k / delta: still Hurwitz?
            b1, b2, b3 = (b + kj / delta for b, kj in zip(self.beta, k))
            if not b1 * b2 > b3:
                raise ValueError(
                    f"inside the boundary layer the observer gains beta + k/delta = {(b1, b2, b3)} are "
                    "non-Hurwitz (need (beta1 + k1/delta)(beta2 + k2/delta) > beta3 + k3/delta); "
                    "widen boundary_layer or lower k"
                )

    @property
    def beta(self) -> tuple[float, float, float]:
        """Linear gains ``(a1/eps, a2/eps^2, a3/eps^3)``."""
        a1, a2, a3 = self.coefficients
        e = self.eps
        return (a1 / e, a2 / e**2, a3 / e**3)

    def poles(self) -> Array:
        """Poles of the linear error dynamics, shape (3,) complex (rad/s)."""
        b1, b2, b3 = self.beta
        return np.roots([1.0, b1, b2, b3])

    @property
    def eps_per_channel(self) -> tuple[float, ...]:
        """The time scale of each channel (x, y, z, roll, pitch, yaw), s."""
        return tuple(self.channel_eps) if self.channel_eps is not None else (float(self.eps),) * 6

    def channel_beta(self, channel: int) -> tuple[float, float, float]:
        """Linear gains of one channel (index 0-5): ``(a1/eps_i, a2/eps_i^2, a3/eps_i^3)``."""
        a1, a2, a3 = self.coefficients
        e = self.eps_per_channel[channel]
        return (a1 / e, a2 / e**2, a3 / e**3)


def _sat_or_sign(value: str) -> str:
    if not isinstance(value, str) or value not in ("sat", "sign"):
        raise ValueError(f"switching must be 'sat' (boundary layer) or 'sign', got {value!r}")
    return value


@dataclass(frozen=True)
class SMCGains:
    """Gains of the sliding-mode controller, eq. 43.

    ``u = B2^-1 (kp * sw(s) + kd * x2~)`` with ``s = lam * x1~ + x2~`` and ``sw = sign`` or
    ``sat(s / phi)`` (docs/paper-notes.md#e10). At a set point ``x2~ = -x_dot``, as printed.

    Attributes
    ----------
    kp:
        Switching gains (Table 1's K_1..6), m/s^2 or rad/s^2 per channel.
    kd:
        Derivative gains (Table 1's K_7..12), 1/s.
    lam:
        Surface slopes, 1/s (default ``diag(2, 2, 10, 20, 20, 20)``).
    phi:
        Boundary-layer width in the units of ``s`` (m/s, rad/s), > 0; used when ``switching = 'sat'``.
    switching:
        ``'sat'`` (boundary layer) or ``'sign'`` (as printed).
    """

    kp: Vector6 = PAPER_KP
    kd: Vector6 = PAPER_KD
    lam: Vector6 = PAPER_LAMBDA
    phi: Vector6 = field(default=(1.0,) * 6)
    switching: Literal["sat", "sign"] = "sat"

    def __post_init__(self) -> None:
        for name in ("kp", "kd", "lam", "phi"):
            object.__setattr__(self, name, as_vector6(name, getattr(self, name)))
        for name in ("kp", "lam", "phi"):
            for ch, v in zip(CHANNELS, getattr(self, name)):
                if not v > 0.0:
                    raise ValueError(f"SMCGains: {name}[{ch}] must be > 0, got {v!r}")
        for ch, v in zip(CHANNELS, self.kd):
            if not v >= 0.0:
                raise ValueError(f"SMCGains: kd[{ch}] must be >= 0, got {v!r}")
        _sat_or_sign(self.switching)

    @classmethod
    def paper(cls, switching: Literal["sat", "sign"] = "sign", phi: float = 1.0) -> SMCGains:
        """Table 1 and eq. 43 as printed (sign switching; docs/paper-notes.md#e11: loses control at hover)."""
        return cls(PAPER_KP, PAPER_KD, PAPER_LAMBDA, (phi,) * 6, switching)  # type: ignore[arg-type]

    @classmethod
    def scaled_to_authority(
        cls,
        params: HexarotorParams | None = None,
        fraction: float = 0.5,
        switching: Literal["sat", "sign"] = "sat",
        phi: float = 1.0,
    ) -> SMCGains:
        """Table 1 with the attitude gains scaled to what the rotors deliver at hover (docs/paper-notes.md#e11).

        For each attitude axis the switching gain becomes ``fraction * tau_max / I`` (rad/s^2),
        where ``tau_max`` is :func:`hexa_gym.model.dynamics.hover_authority`; the derivative gain is
        scaled by the same factor. The translational gains stay as printed. For the default
        airframe and ``fraction = 0.5``: kp = (37.4, 24.5, 7.2) and kd = (56.1, 36.8, 14.4).
        """
        from hexa_gym.model.dynamics import hover_authority

        if not 0.0 < fraction <= 1.0:
            raise ValueError(f"fraction must be in (0, 1], got {fraction!r}")
        params = HexarotorParams() if params is None else params
        tau_max = hover_authority(params)[3:]
        acc_max = fraction * tau_max / np.asarray(params.inertia)
        scale = acc_max / np.asarray(PAPER_KP[3:])
        kp = PAPER_KP[:3] + tuple(acc_max)
        kd = PAPER_KD[:3] + tuple(np.asarray(PAPER_KD[3:]) * scale)
        return cls(kp, kd, PAPER_LAMBDA, (phi,) * 6, switching)  # type: ignore[arg-type]

    def boundary_layer_equivalent(self) -> FeedbackGains:
        """The linear PD inside the boundary layer: ``kp lam / phi`` and ``kp / phi + kd``."""
        kp, kd, lam, phi = (np.asarray(v) for v in (self.kp, self.kd, self.lam, self.phi))
        return FeedbackGains(tuple(kp * lam / phi), tuple(kp / phi + kd))  # type: ignore[arg-type]

    def z_offset(self, g: float = GRAVITY) -> float:
        """Steady z error ``g phi / (kp_z lam_z)`` in m with the boundary layer (docs/paper-notes.md#e10)."""
        return g * self.phi[2] / (self.kp[2] * self.lam[2])

    def with_switching(self, switching: Literal["sat", "sign"]) -> SMCGains:
        return replace(self, switching=switching)
