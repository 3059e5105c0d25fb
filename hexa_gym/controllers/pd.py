"""PD with gravity and Coriolis compensation (eqs. 23-24 with ``delta_2 = 0``), no observer.

.. math::  u = B_2(\\eta)^{-1} \\big[ v - \\delta_1(\\eta, \\dot\\eta, g) + \\dot x_2^d \\big],
           \\qquad v = K_p \\tilde x_1 + K_d \\tilde x_2

It is the baseline that the ADRC improves on and the base of the RL residual. With no integral
action, a constant external force ``F`` (N) leaves the position offset ``F / (m kp)`` (m).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from hexa_gym.controllers.base import ClassicalPolicy
from hexa_gym.controllers.gains import CHANNELS, FeedbackGains, resolve_feedback
from hexa_gym.controllers.law_ops import ARRAY_OPS, SCALAR_OPS
from hexa_gym.controllers.stability import worst_spectral_radius
from hexa_gym.model.dynamics import delta_1_components
from hexa_gym.model.kinematics import euler_sincos
from hexa_gym.model.params import DEFAULT_CONTROL_HZ, HexarotorParams
from hexa_gym.task.observation import EULER, EULER_RATES, REF_ACC

Array = NDArray[np.float64]


@dataclass
class _PDMemory:
    last_wrench: Array = field(default_factory=lambda: np.zeros(6))
    last_achieved: Array = field(default_factory=lambda: np.zeros(6))


@dataclass
class _PDBatch:
    last_wrench: Array  # (n, 6)
    last_achieved: Array  # (n, 6)


class PDPolicy(ClassicalPolicy):
    """PD + ``delta_1`` (gravity, Coriolis) compensation with the nominal params, SB3 ``predict``.

    Parameters
    ----------
    gains:
        :class:`~hexa_gym.controllers.gains.FeedbackGains`, ``"default"`` (the ADRC's defaults)
        or ``"paper"`` (Table 1).
    params, control_hz, control_dt, action_mode, dtype:
        See :class:`~hexa_gym.controllers.base.ClassicalPolicy`.
    """

    def __init__(
        self,
        gains: FeedbackGains | str = "default",
        params: HexarotorParams | None = None,
        control_hz: float = DEFAULT_CONTROL_HZ,
        control_dt: float | None = None,
        action_mode: Literal["speeds", "wrench"] = "speeds",
        dtype: Any = np.float64,
    ) -> None:
        self.gains = resolve_feedback(gains)
        self._kp = np.asarray(self.gains.kp)
        self._kp_l = list(self.gains.kp)
        self._kd_l = list(self.gains.kd)
        super().__init__(params, control_hz, control_dt, action_mode, dtype)
        self._g = float(self.params.g)
        self.stability_margins = self._check_sampled_stability()

    def _check_sampled_stability(self) -> dict[str, float]:
        """Spectral radius per channel of the sampled loop with motor lag (docs/paper-notes.md#e9); warn if >= 1, like ADRC."""
        taus = (self.params.tau_up, self.params.tau_down)
        radii = {
            ch: worst_spectral_radius(p, d, self.control_dt, taus)
            for ch, p, d in zip(CHANNELS, self.gains.kp, self.gains.kd)
        }
        bad = [f"{ch} ({r:.3f})" for ch, r in radii.items() if r >= 1.0]
        if bad:
            warnings.warn(
                f"PDPolicy: at {1.0 / self.control_dt:.0f} Hz with motor lags {taus} s the sampled loop is "
                f"unstable in channel(s) {', '.join(bad)} (spectral radius >= 1; docs/paper-notes.md#e9)",
                RuntimeWarning,
                stacklevel=3,
            )
        return radii

    def _new_memory(self) -> _PDMemory:
        return _PDMemory()

    def _new_batch(self, n: int) -> _PDBatch:
        return _PDBatch(np.zeros((n, 6)), np.zeros((n, 6)))

    def _reset_batch(self, batch: _PDBatch, mask: Any) -> None:
        batch.last_wrench[mask] = 0.0
        batch.last_achieved[mask] = 0.0

    def desired_acceleration(self, obs: Array) -> list[float]:
        """``v - delta_1 + x2d_dot`` in m/s^2 and rad/s^2 (6 floats), for one observation (30,)."""
        o = obs.tolist()
        return self._law(o, self._attitude(o)[1], SCALAR_OPS)

    def _law(self, o: Any, sc: Any, ops: Any) -> list[Any]:
        """``v - delta_1 + x2d_dot`` on observation columns (floats, or arrays (n,) for a batch); ``sc``: the
        Euler sines and cosines of the observed attitude (:meth:`_attitude`)."""
        e1, e2 = self._errors(o, ops)
        d1 = delta_1_components(sc, *o[EULER_RATES], self._mass, self._inertia_l, self._g)

        def law(kp: Any, e1: Any, kd: Any, e2: Any, ref_acc: Any) -> Any:
            return kp * e1 + kd * e2 + ref_acc

        v = ops.rows(law, ops.gains(self._kp_l), e1, ops.gains(self._kd_l), e2, o[REF_ACC])
        return [v[i] - d1[i] for i in range(6)]  # delta_1: 3 floats (gravity) and 3 rows

    def _act(self, obs: Array, memory: _PDMemory) -> Array:
        o = obs.tolist()
        attitude = self._attitude(o)
        u = self._wrench(self._law(o, attitude[1], SCALAR_OPS), attitude)
        action, achieved = self._allocate(u)
        memory.last_wrench = np.array(u)
        memory.last_achieved = achieved
        return action

    def _act_batch(self, obs: Array, batch: _PDBatch) -> Array:
        o = obs.T  # o[k]: entry k of every env, shape (n,)
        batch.last_wrench = self._wrench_rows(self._law(o, euler_sincos(*o[EULER]), ARRAY_OPS), o)
        action, batch.last_achieved = self._allocate(batch.last_wrench)
        return action

    def steady_state_offset(self, force_world: Any) -> Array:
        """Predicted position offset ``F / (m kp)`` in m under a constant world force ``F`` (N)."""
        return np.asarray(force_world, dtype=float) / (self.params.mass * self._kp[:3])
