"""ADRC of eq. 29 fed by the SMESO of eq. 30 (or a linear ESO), as a deterministic policy.

.. math::  u = B_2(\\eta)^{-1} \\big[ v - \\hat x_3 + \\dot x_2^d \\big], \\qquad
           v = K_p \\tilde x_1 + K_d \\tilde x_2

with ``x~ = desired - actual`` (angle errors wrapped) and the estimated total disturbance
``x3_hat`` (gravity, Coriolis and external effects, eq. 28). ``u`` is allocated to rotor speeds,
and the observer is fed ``B2 u`` of the wrench the clipped thrusts actually give.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from hexa_gym import validation
from hexa_gym.controllers.base import ClassicalPolicy, _View
from hexa_gym.controllers.gains import CHANNELS, FeedbackGains, ObserverGains, resolve_feedback
from hexa_gym.controllers.law_ops import ARRAY_OPS, SCALAR_OPS
from hexa_gym.controllers.observers import SMESO, LinearESO
from hexa_gym.controllers.stability import worst_spectral_radius
from hexa_gym.model.params import DEFAULT_CONTROL_HZ, HexarotorParams
from hexa_gym.task.observation import EULER, REF_ACC, X1, X2

Array = NDArray[np.float64]

_FROM_CHAIN = "tuned for the sensing model of the SensorNoise in the env's wrapper chain"
_GIVEN = "tuned for the sensing model given to for_sensing / from_env_for_sensing"


@dataclass
class _ADRCMemory:
    observer: SMESO
    steps: int = 0
    last_bu: Sequence[float] = field(default_factory=lambda: [0.0] * 6)  # B2 u, 6 floats (m/s^2, rad/s^2)
    last_wrench: Sequence[float] = field(default_factory=lambda: [0.0] * 6)  # 6 floats (N, N m)
    last_achieved: Array = field(default_factory=lambda: np.zeros(6))
    last_eta: list[float] = field(default_factory=lambda: [0.0] * 3)


@dataclass
class _ADRCBatch:
    """Memory of ``n`` envs: one observer with the 6 n channels stacked env by env."""

    observer: SMESO
    steps: NDArray[np.int64]  # (n,)
    last_bu: Array  # (n, 6)
    last_wrench: Array  # (n, 6)
    last_achieved: Array  # (n, 6)
    last_eta: Array  # (n, 3)


class _ObserverSlice:
    """Env ``k``'s six channels of a stacked batch observer (read-only estimates)."""

    def __init__(self, observer: SMESO, k: int) -> None:
        self._observer, self._cols = observer, slice(6 * k, 6 * k + 6)

    @property
    def x1_hat(self) -> Array:
        return self._observer.estimates[0, self._cols].copy()

    @property
    def x2_hat(self) -> Array:
        return self._observer.estimates[1, self._cols].copy()

    @property
    def x3_hat(self) -> Array:
        return self._observer.estimates[2, self._cols].copy()

    @property
    def estimates(self) -> Array:
        return self._observer.estimates[:, self._cols]


class ADRCPolicy(ClassicalPolicy):
    """ADRC + SMESO (eqs. 29-30) with the SB3 ``predict`` signature.

    The default gains are **not** Table 1's: Table 1's attitude gains are unstable at the env's
    250 Hz control rate with its motor lag (docs/paper-notes.md#e9). The defaults
    (:class:`~hexa_gym.controllers.gains.FeedbackGains`, :class:`~hexa_gym.controllers.gains.ObserverGains`)
    place critically damped poles at -3, -3, -4, -10, -10, -6 rad/s (x, y, z, roll, pitch, yaw)
    and the observer's triple pole at -1/eps = -33 rad/s; see :mod:`hexa_gym.controllers.gains` for
    how they were chosen. ``gains="paper"`` selects Table 1 (and warns at 250 Hz).

    Parameters
    ----------
    gains:
        :class:`FeedbackGains`, ``"default"`` or ``"paper"``.
    observer_gains:
        :class:`ObserverGains` (eps, k1 < k2 < k3, coefficients, substeps).
    observer:
        ``"smeso"`` (eq. 30) or ``"linear"`` (the same with k = 0).
    observer_on_after_s:
        Keep the observer running but leave ``x3_hat`` out of the feedback until this many
        seconds after the episode start (the paper's payload case: 10 s). Default 0.
    gravity_prior:
        Start ``x3_hat`` at the nominal gravity ``(0, 0, -g, 0, 0, 0)`` m/s^2 instead of zero, so
        that the first commands already hold the weight. Default True.
    params, control_hz, control_dt, action_mode, dtype:
        See :class:`~hexa_gym.controllers.base.ClassicalPolicy`.

    Attributes (latest estimates of the first env, for logging)
    ---------------------------------------------------------
    disturbance_estimate:
        ``x3_hat`` in m/s^2 and rad/s^2, shape (6,); about ``(0, 0, -9.81, 0, 0, 0)`` at hover.
    disturbance_force_world:
        ``m x3_hat[:3]`` in N, world frame (about -20.6 N in z at hover, docs/paper-notes.md#e6).
    disturbance_torque_body:
        ``I_b Omega x3_hat[3:]`` in N m, body frame.

    Example
    -------
    >>> import gymnasium as gym, hexa_gym
    >>> env = gym.make("TiltedHexarotor-v0")
    >>> policy = ADRCPolicy.from_env(env)
    >>> obs, _ = env.reset(seed=0)
    >>> action, _ = policy.predict(obs, episode_start=True)
    """

    def __init__(
        self,
        gains: FeedbackGains | str = "default",
        observer_gains: ObserverGains | None = None,
        observer: Literal["smeso", "linear"] = "smeso",
        observer_on_after_s: float = 0.0,
        gravity_prior: bool = True,
        params: HexarotorParams | None = None,
        control_hz: float = DEFAULT_CONTROL_HZ,
        control_dt: float | None = None,
        action_mode: Literal["speeds", "wrench"] = "speeds",
        dtype: Any = np.float64,
    ) -> None:
        self.gains = resolve_feedback(gains)
        self.observer_gains = ObserverGains() if observer_gains is None else observer_gains
        if not isinstance(self.observer_gains, ObserverGains):
            raise TypeError(f"observer_gains must be an ObserverGains, got {type(observer_gains).__name__}")
        if not isinstance(observer, str) or observer not in ("smeso", "linear"):
            raise ValueError(f"observer must be 'smeso' or 'linear', got {observer!r}")
        self.observer_kind = observer
        self.observer_on_after_s = validation.check_nonnegative("observer_on_after_s", observer_on_after_s, "s")
        self.gravity_prior = validation.check_flag("gravity_prior", gravity_prior)
        self._kp_l = list(self.gains.kp)
        self._kd_l = list(self.gains.kd)
        super().__init__(params, control_hz, control_dt, action_mode, dtype)
        self._on_after_steps = int(math.ceil(self.observer_on_after_s / self.control_dt - 1e-9))
        self._x3_prior = np.array([0.0, 0.0, -self.params.g, 0.0, 0.0, 0.0]) if self.gravity_prior else np.zeros(6)
        self.stability_margins = self._check_sampled_stability()
        self.tuning: Any = None  # set by for_sensing

    @classmethod
    def from_env(cls, env: Any, **kwargs: Any) -> ADRCPolicy:
        """An ADRC matched to ``env`` (rate, nominal params, action mode) and to the sensor in its wrapper chain.

        Where the chain holds a ``SensorNoise`` with a non-ideal model (found by
        :func:`hexa_gym.wrappers.sensing.sensing_model_of`, as a datasheet would tell it), eps (and, with the
        default gains, the lateral bandwidth) is tuned for it, as :meth:`from_env_for_sensing` does. An explicit
        ``observer_gains=`` keeps what was given: it is scored under that model, and a ``RuntimeWarning`` says when
        it is predicted to be unstable or to drive rotors to zero. :attr:`tuning` records the model, the eps and
        why (``None`` without a sensing model: the defaults, as for perfect sensing).
        """
        from hexa_gym.controllers.tuning import score_observer, warn_if_saturating
        from hexa_gym.wrappers.sensing import sensing_model_of

        model = sensing_model_of(env)
        if model is None:
            return cls._matched_to(env, **kwargs)  # type: ignore[return-value]
        if kwargs.get("observer_gains") is None:
            kwargs.pop("observer_gains", None)
            return cls._tuned(model, None, kwargs.pop("design_step_n", 0.5), None, None, env, kwargs, _FROM_CHAIN)
        policy: ADRCPolicy = cls._matched_to(env, **kwargs)  # type: ignore[assignment]
        policy.tuning = score_observer(model, policy.gains, policy.observer_gains, policy.params, policy.control_dt,
                                       reason="explicit observer_gains= kept, scored for the env's sensing model")  # fmt: skip
        warn_if_saturating("ADRCPolicy.from_env", policy.tuning, policy.params)
        return policy

    @classmethod
    def for_sensing(
        cls, model: Any, observer_gains: ObserverGains | None = None, design_step_n: float = 0.5, **kwargs: Any
    ) -> ADRCPolicy:
        """An ADRC whose observer time scale eps (and, with the default gains, lateral bandwidth) suits ``model``.

        ``model``: a :class:`hexa_gym.disturbances.sensing.SensingModel` or a preset name. eps minimises the
        predicted position error from the noise plus a stated force step of ``design_step_n`` N,
        keeping the rotor-thrust noise within the hover thrust; z may get a faster eps
        (:func:`hexa_gym.controllers.tuning.observer_gains_for`). With ``gains="default"`` (the
        default) the lateral feedback bandwidth is chosen with it, within the lateral authority;
        given gains are kept. Other keyword arguments go to the constructor (``params``,
        ``control_hz``, ``control_dt`` ...; ``control_hz=None`` means the default rate,
        :data:`~hexa_gym.model.params.DEFAULT_CONTROL_HZ`); the choice is in :attr:`tuning`. ``ValueError``
        naming the argument for NaN or negative noise, rate, delay, step or period.

        Long delays are cheap: the stability of each candidate is decided from the delay-free loop and the
        delay's powers of ``w`` alone (:mod:`hexa_gym.controllers.delay`), so the tuner answers in seconds for
        every model ``SensingModel`` accepts (``experiments/tuner_speed.py``).
        """
        if kwargs.get("control_hz", 0) is None:
            kwargs.pop("control_hz")
        return cls._tuned(model, observer_gains, design_step_n, kwargs.get("params"), None, None, kwargs, _GIVEN)

    @classmethod
    def from_env_for_sensing(cls, env: Any, model: Any, design_step_n: float = 0.5, **kwargs: Any) -> ADRCPolicy:
        """:meth:`from_env` with the gains of :meth:`for_sensing` for the given ``model`` (whatever the chain holds)."""
        og = kwargs.pop("observer_gains", None)
        return cls._tuned(model, og, design_step_n, None, None, env, kwargs, _GIVEN)

    @classmethod
    def _tuned(
        cls, model: Any, og: Any, step_n: float, params: Any, dt: Any, env: Any, kwargs: dict[str, Any], reason: str
    ) -> ADRCPolicy:
        from dataclasses import replace

        from hexa_gym.controllers.tuning import control_period, observer_gains_for, resolve_model

        if env is not None:
            base = env.unwrapped if hasattr(env, "unwrapped") else env
            params = kwargs.get("params") or base.params
            dt = float(base.control_dt)
        else:
            params = params or HexarotorParams()
            dt = control_period(kwargs.get("control_hz"), kwargs.get("control_dt"))
        model = resolve_model(model)
        gains = kwargs.pop("gains", "default")
        fb, og, tuning = observer_gains_for(model, og, gains, params=params, control_dt=dt, step_n=step_n)
        policy = (
            cls(gains=fb, observer_gains=og, **kwargs)
            if env is None
            else cls._matched_to(env, gains=fb, observer_gains=og, **kwargs)
        )
        policy.tuning = replace(tuning, model=model, reason=reason)  # type: ignore[attr-defined]
        return policy  # type: ignore[return-value]

    def _check_sampled_stability(self) -> dict[str, float]:
        """Spectral radius per channel of the sampled loop with motor lag (docs/paper-notes.md#e9); warn if >= 1."""
        taus = (self.params.tau_up, self.params.tau_down)
        radii = {
            ch: worst_spectral_radius(p, d, self.control_dt, taus, self.observer_gains.channel_beta(i))
            for i, (ch, p, d) in enumerate(zip(CHANNELS, self.gains.kp, self.gains.kd))
        }
        bad = [f"{ch} ({r:.3f})" for ch, r in radii.items() if r >= 1.0]
        if bad:
            warnings.warn(
                f"ADRCPolicy: at {1.0 / self.control_dt:.0f} Hz with motor lags {taus} s the sampled loop is "
                f"unstable in channel(s) {', '.join(bad)} (spectral radius >= 1; docs/paper-notes.md#e9)",
                RuntimeWarning,
                stacklevel=3,
            )
        return radii

    def _new_memory(self) -> _ADRCMemory:
        cls = LinearESO if self.observer_kind == "linear" else SMESO
        return _ADRCMemory(observer=cls(self.observer_gains, self.control_dt))

    def _law(self, o: Any, x3: Any, active: Any, ops: Any) -> list[Any]:
        """Eq. 29 on observation columns: ``kp x1~ + kd x2~ + x2d_dot - active x3_hat`` (floats or arrays)."""
        e1, e2 = self._errors(o, ops)

        def eq29(kp: Any, e1: Any, kd: Any, e2: Any, ref_acc: Any, x3: Any) -> Any:
            return kp * e1 + kd * e2 + ref_acc - active * x3

        return ops.rows(eq29, ops.gains(self._kp_l), e1, ops.gains(self._kd_l), e2, o[REF_ACC], x3)

    def _act(self, obs: Array, memory: _ADRCMemory) -> Array:
        observer = memory.observer
        if memory.steps == 0:
            observer.reset(x1=obs[X1], x2=obs[X2], x3=self._x3_prior)
        else:
            observer.update(obs[X1], memory.last_bu)
        o = obs.tolist()
        active = 1.0 if memory.steps >= self._on_after_steps else 0.0  # observer in the feedback yet?
        a = self._law(o, observer.estimates[2].tolist(), active, SCALAR_OPS)
        memory.steps += 1
        eta = o[EULER]
        attitude = self._attitude(o)
        u = self._wrench(a, attitude)
        action, achieved = self._allocate(u)
        memory.last_bu = self._accel(achieved.tolist(), attitude)
        memory.last_wrench = u
        memory.last_achieved = achieved
        memory.last_eta = eta
        return action

    # ------------------------------------------------------------------ batch
    def _shared_settings(self, first: Any) -> tuple[tuple[str, Any, Any], ...]:
        return (("observer", self.observer_kind, first.observer_kind),
                ("gravity_prior", self.gravity_prior, first.gravity_prior))  # fmt: skip

    def _stack_gains(self, members: list[Any]) -> None:
        super()._stack_gains(members)
        self._on_after_steps = np.array([p._on_after_steps for p in members])  # type: ignore[assignment]

    def _new_batch(self, n: int) -> _ADRCBatch:
        cls = LinearESO if self.observer_kind == "linear" else SMESO
        if self.stacked_from is not None:  # each vehicle's observer gains (one observer built per distinct policy)
            own: dict[int, Any] = {}
            for p in self.stacked_from:  # type: ignore[attr-defined]
                if id(p) not in own:
                    own[id(p)] = cls(p.observer_gains, self.control_dt)
            observer = cls.stacked([own[id(p)] for p in self.stacked_from])
        else:
            angles = tuple(6 * k + i for k in range(n) for i in (3, 4, 5))
            observer = cls(self.observer_gains, self.control_dt, n_channels=6 * n, angle_channels=angles)
        z = np.zeros((n, 6))
        return _ADRCBatch(observer, np.zeros(n, dtype=np.int64), z.copy(), z.copy(), z.copy(), np.zeros((n, 3)))

    def _reset_batch(self, batch: _ADRCBatch, mask: Any) -> None:
        batch.steps[mask] = 0

    def _batch_view(self, batch: _ADRCBatch) -> _View:
        return _View(
            observer=_ObserverSlice(batch.observer, 0),
            steps=int(batch.steps[0]),
            last_bu=batch.last_bu[0],
            last_wrench=batch.last_wrench[0],
            last_achieved=batch.last_achieved[0],
            last_eta=batch.last_eta[0],
        )

    def _act_batch(self, obs: Array, batch: _ADRCBatch) -> Array:
        n = obs.shape[0]
        observer = batch.observer
        fresh = batch.steps == 0
        if fresh.all():
            observer.reset(x1=obs[:, X1].reshape(-1), x2=obs[:, X2].reshape(-1), x3=np.tile(self._x3_prior, n))
        else:
            observer.update(obs[:, X1].reshape(-1), batch.last_bu.reshape(-1))
            if fresh.any():
                cols = (6 * np.flatnonzero(fresh)[:, None] + np.arange(6)).reshape(-1)
                k = int(fresh.sum())
                observer.reset_channels(
                    cols, obs[fresh, X1].reshape(-1), obs[fresh, X2].reshape(-1), np.tile(self._x3_prior, k)
                )
        o = obs.T
        active = (batch.steps >= self._on_after_steps).astype(float)
        a = self._law(o, observer.estimates[2].reshape(n, 6).T, active, ARRAY_OPS)
        batch.steps += 1
        batch.last_wrench = self._wrench_rows(a, o)
        action, batch.last_achieved = self._allocate(batch.last_wrench)
        batch.last_bu = self._accel_rows(batch.last_achieved, o)
        batch.last_eta = obs[:, EULER].copy()
        return action

    # ------------------------------------------------------------------ logging
    @property
    def observer(self) -> SMESO:
        """The observer of the first env."""
        return self.memory.observer

    @property
    def disturbance_estimate(self) -> Array:
        """``x3_hat`` (m/s^2, rad/s^2), shape (6,)."""
        return self.memory.observer.x3_hat

    @property
    def disturbance_force_world(self) -> Array:
        """Estimated total force ``m x3_hat[:3]`` in N, world frame (includes gravity)."""
        return self._mass * self.memory.observer.x3_hat[:3]

    @property
    def disturbance_torque_body(self) -> Array:
        """Estimated total torque ``I_b Omega(eta) x3_hat[3:]`` in N m, body frame (the torque of ``B2^-1 x3_hat``)."""
        from hexa_gym.model.dynamics import input_matrix_inverse

        binv = input_matrix_inverse(self.memory.last_eta, self._mass, self._inertia)
        return binv[3:, 3:] @ self.memory.observer.x3_hat[3:]

    @property
    def last_achieved_wrench(self) -> Array:
        """Body wrench (N, N m) the clipped thrusts give."""
        return self.memory.last_achieved.copy()

    @property
    def observer_active(self) -> bool:
        """Whether ``x3_hat`` was in the feedback at the last step."""
        return self.memory.steps > self._on_after_steps
