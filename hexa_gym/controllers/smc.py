"""Sliding-mode control of eq. 43, as a deterministic policy.

.. math::  u = B_2(\\eta)^{-1} \\big[ K_p\\, \\mathrm{sw}(s) + K_d \\tilde x_2 \\big], \\qquad
           s = \\Lambda \\tilde x_1 + \\tilde x_2

with ``Lambda = diag(2, 2, 10, 20, 20, 20)`` and ``sw = sign`` (as printed) or ``sat(s / phi)``
(a boundary layer, docs/paper-notes.md#e10). At a set point ``x2~ = -x_dot``, which is eq. 43's ``-x_dot``.
Eq. 43 has no gravity compensation: with the boundary layer, z settles ``g phi / (kp_z lam_z)``
below the set point (4.9 cm for phi = 1 and Table 1's kp_z = 20, lam_z = 10).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from hexa_gym import validation
from hexa_gym.controllers.base import ClassicalPolicy, resolve_params
from hexa_gym.controllers.gains import CHANNELS, SMCGains
from hexa_gym.controllers.law_ops import ARRAY_OPS, SCALAR_OPS
from hexa_gym.controllers.stability import worst_spectral_radius
from hexa_gym.model.kinematics import stack_components
from hexa_gym.model.params import DEFAULT_CONTROL_HZ, HexarotorParams
from hexa_gym.task.observation import REF_ACC

Array = NDArray[np.float64]

_FROM_CHAIN = "tuned for the sensing model of the SensorNoise in the env's wrapper chain"
_GIVEN = "tuned for the sensing model given to for_sensing / from_env_for_sensing"


@dataclass
class _SMCMemory:
    last_surface: Array = field(default_factory=lambda: np.zeros(6))
    last_wrench: Array = field(default_factory=lambda: np.zeros(6))
    last_achieved: Array = field(default_factory=lambda: np.zeros(6))


@dataclass
class _SMCBatch:
    last_surface: Array  # (n, 6)
    last_wrench: Array  # (n, 6)
    last_achieved: Array  # (n, 6)


class SMCPolicy(ClassicalPolicy):
    """Sliding-mode controller (eq. 43) with the SB3 ``predict`` signature.

    The default gains are :meth:`SMCGains.scaled_to_authority` for the nominal params: Table 1's
    translational gains, and attitude gains scaled to half of what the rotors can deliver about
    each axis while holding hover (docs/paper-notes.md#e11), with the boundary layer ``phi = 1``. As printed
    (``gains="paper"``: Table 1, ``sign``), the attitude gains ask 28, 37 and 244 N m where the
    rotors give about 2.6, 2.3 and 1.4 N m, and SMC loses control within seconds.

    Parameters
    ----------
    gains:
        :class:`SMCGains`, ``"default"`` or ``"paper"``.
    feedforward:
        Add the reference acceleration ``x2d_dot`` (not in eq. 43; default False).
    params, control_hz, control_dt, action_mode, dtype:
        See :class:`~hexa_gym.controllers.base.ClassicalPolicy`.
    """

    def __init__(
        self,
        gains: SMCGains | str = "default",
        feedforward: bool = False,
        params: HexarotorParams | None = None,
        control_hz: float = DEFAULT_CONTROL_HZ,
        control_dt: float | None = None,
        action_mode: Literal["speeds", "wrench"] = "speeds",
        dtype: Any = np.float64,
    ) -> None:
        params = resolve_params(params)
        if isinstance(gains, SMCGains):
            self.gains = gains
        elif isinstance(gains, str) and gains == "default":
            self.gains = SMCGains.scaled_to_authority(params)
        elif isinstance(gains, str) and gains == "paper":
            self.gains = SMCGains.paper()
        else:
            raise ValueError(f"gains must be an SMCGains, 'default' or 'paper', got {gains!r}")
        self.feedforward = validation.check_flag("feedforward", feedforward)
        g = self.gains
        self._kp_l, self._kd_l = list(g.kp), list(g.kd)
        self._lam_l, self._inv_phi_l = list(g.lam), [1.0 / v for v in g.phi]
        self._sign = g.switching == "sign"
        super().__init__(params, control_hz, control_dt, action_mode, dtype)
        if not self._sign:
            self._check_sampled_stability()
        self.tuning: Any = None  # set by for_sensing

    @classmethod
    def from_env(cls, env: Any, **kwargs: Any) -> SMCPolicy:
        """An SMC matched to ``env`` (rate, nominal params, action mode) and to the sensor in its wrapper chain.

        Where the chain holds a ``SensorNoise`` with a non-ideal model
        (:func:`hexa_gym.wrappers.sensing.sensing_model_of`), the boundary layer phi is tuned for it, as
        :meth:`from_env_for_sensing` does. Explicit ``gains=`` (an :class:`SMCGains`, whose ``phi`` is the boundary
        layer) are kept: scored under that model, with a ``RuntimeWarning`` when they are predicted to be unstable
        or to drive rotors to zero; ``gains="paper"`` (``sign`` switching, no layer) is kept as is. :attr:`tuning`
        records the model, phi and why (``None`` without a sensing model).
        """
        from hexa_gym.controllers.tuning import score_boundary_layer, warn_if_saturating
        from hexa_gym.wrappers.sensing import sensing_model_of

        model = sensing_model_of(env)
        gains = kwargs.get("gains", "default")
        if model is None or (isinstance(gains, str) and gains == "paper"):
            return cls._matched_to(env, **kwargs)  # type: ignore[return-value]
        if isinstance(gains, str) and gains == "default":
            return cls._tuned(model, None, env, kwargs, _FROM_CHAIN)
        policy: SMCPolicy = cls._matched_to(env, **kwargs)  # type: ignore[assignment]
        if policy.gains.switching == "sat":
            policy.tuning = score_boundary_layer(model, policy.gains, policy.params, policy.control_dt,
                                                 reason="explicit gains= kept, scored for the env's sensing model")  # fmt: skip
            warn_if_saturating("SMCPolicy.from_env", policy.tuning, policy.params)
        return policy

    @classmethod
    def from_env_for_sensing(cls, env: Any, model: Any, **kwargs: Any) -> SMCPolicy:
        """:meth:`from_env` with the boundary layer phi chosen for the sensing model ``model``.

        The same rule and knowledge as :meth:`ADRCPolicy.for_sensing`
        (:func:`hexa_gym.controllers.tuning.choose_boundary_layer`); the choice is in :attr:`tuning`.
        """
        return cls._tuned(model, None, env, kwargs, _GIVEN)

    @classmethod
    def for_sensing(cls, model: Any, **kwargs: Any) -> SMCPolicy:
        """An SMC whose boundary layer suits ``model`` (see :meth:`from_env_for_sensing`).

        ``control_hz=None`` means the default rate (:data:`~hexa_gym.model.params.DEFAULT_CONTROL_HZ`). Long
        delays are cheap (see :meth:`ADRCPolicy.for_sensing`).
        """
        from hexa_gym.controllers.tuning import control_period

        if kwargs.get("control_hz", 0) is None:
            kwargs.pop("control_hz")
        return cls._tuned(model, control_period(kwargs.get("control_hz"), kwargs.get("control_dt")), None, kwargs,
                          _GIVEN)  # fmt: skip

    @classmethod
    def _tuned(cls, model: Any, dt: float | None, env: Any, kwargs: dict[str, Any], reason: str) -> SMCPolicy:
        from dataclasses import replace

        from hexa_gym.controllers.tuning import choose_boundary_layer, resolve_model

        if env is not None:
            base = env.unwrapped if hasattr(env, "unwrapped") else env
            params = kwargs.get("params") or base.params
            dt = float(base.control_dt)
        else:
            params = kwargs.get("params") or HexarotorParams()
        gains = kwargs.pop("gains", "default")
        gains = SMCGains.scaled_to_authority(params) if isinstance(gains, str) and gains == "default" else gains
        if not isinstance(gains, SMCGains):
            raise ValueError(f"gains must be an SMCGains or 'default' for a tuned boundary layer, got {gains!r}")
        model = resolve_model(model)
        tuning = choose_boundary_layer(model, gains, params, float(dt))  # type: ignore[arg-type]
        tuned = replace(gains, phi=(tuning.value,) * 6)
        policy = cls(gains=tuned, **kwargs) if env is None else cls._matched_to(env, gains=tuned, **kwargs)
        policy.tuning = replace(tuning, model=model, reason=reason)  # type: ignore[attr-defined]
        return policy  # type: ignore[return-value]

    def _check_sampled_stability(self) -> None:
        """Warn if the linear loop inside the boundary layer is unstable at this rate (docs/paper-notes.md#e9)."""
        eq = self.gains.boundary_layer_equivalent()
        taus = (self.params.tau_up, self.params.tau_down)
        bad = []
        for ch, p, d in zip(CHANNELS, eq.kp, eq.kd):
            r = worst_spectral_radius(p, d, self.control_dt, taus)
            if r >= 1.0:
                bad.append(f"{ch} ({r:.3f})")
        if bad:
            warnings.warn(
                f"SMCPolicy: inside the boundary layer the sampled loop at {1.0 / self.control_dt:.0f} Hz is "
                f"unstable in channel(s) {', '.join(bad)} (docs/paper-notes.md#e9)",
                RuntimeWarning,
                stacklevel=3,
            )

    def _shared_settings(self, first: Any) -> tuple[tuple[str, Any, Any], ...]:
        return (("switching", self.gains.switching, first.gains.switching),
                ("feedforward", self.feedforward, first.feedforward))  # fmt: skip

    def _stack_gains(self, members: list[Any]) -> None:
        super()._stack_gains(members)
        self._lam_l = [np.array([p._lam_l[i] for p in members]) for i in range(6)]
        self._inv_phi_l = [np.array([p._inv_phi_l[i] for p in members]) for i in range(6)]

    def _new_memory(self) -> _SMCMemory:
        return _SMCMemory()

    def _new_batch(self, n: int) -> _SMCBatch:
        return _SMCBatch(np.zeros((n, 6)), np.zeros((n, 6)), np.zeros((n, 6)))

    def _reset_batch(self, batch: _SMCBatch, mask: Any) -> None:
        for arr in (batch.last_surface, batch.last_wrench, batch.last_achieved):
            arr[mask] = 0.0

    def _batch_view(self, batch: _SMCBatch) -> _SMCMemory:
        return _SMCMemory(batch.last_surface[0], batch.last_wrench[0], batch.last_achieved[0])

    def _law(self, o: Any, ops: Any) -> tuple[list[Any], list[Any]]:
        """Eq. 43 on observation columns: the desired acceleration and the surface ``s`` (floats or arrays)."""
        e1, e2 = self._errors(o, ops)
        kp, kd, lam, inv_phi = self._kp_l, self._kd_l, self._lam_l, self._inv_phi_l
        s = [lam[i] * e1[i] + e2[i] for i in range(6)]
        if self._sign:
            sw = [ops.sign(v) for v in s]
        else:
            sw = [ops.clip1(s[i] * inv_phi[i]) for i in range(6)]
        a = [kp[i] * sw[i] + kd[i] * e2[i] for i in range(6)]
        if self.feedforward:
            a = [acc + ref_acc for acc, ref_acc in zip(a, o[REF_ACC])]
        return a, s

    def _act(self, obs: Array, memory: _SMCMemory) -> Array:
        o = obs.tolist()
        a, s = self._law(o, SCALAR_OPS)
        u = self._wrench(a, self._attitude(o))
        action, achieved = self._allocate(u)
        memory.last_surface = np.array(s)
        memory.last_wrench = np.array(u)
        memory.last_achieved = achieved
        return action

    def _act_batch(self, obs: Array, batch: _SMCBatch) -> Array:
        o = obs.T
        a, s = self._law(o, ARRAY_OPS)
        batch.last_surface = stack_components(s)
        batch.last_wrench = self._wrench_rows(a, o)
        action, batch.last_achieved = self._allocate(batch.last_wrench)
        return action

    @property
    def surface(self) -> Array:
        """Sliding variable ``s`` at the last step (m/s, rad/s), shape (6,)."""
        return self.memory.last_surface.copy()
