"""PD with gravity and Coriolis compensation (eqs. 23-24 with ``delta_2 = 0``), no observer.

.. math::  u = B_2(\\eta)^{-1} \\big[ v - \\delta_1(\\eta, \\dot\\eta, g) + \\dot x_2^d \\big],
           \\qquad v = K_p \\tilde x_1 + K_d \\tilde x_2

It is the baseline that the ADRC improves on and the base of the RL residual. With no integral
action, a constant external force ``F`` (N) leaves the position offset ``F / (m kp)`` (m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from hexa_gym.controllers.base import ClassicalPolicy
from hexa_gym.controllers.gains import FeedbackGains, resolve_feedback
from hexa_gym.params import HexarotorParams

Array = NDArray[np.float64]


@dataclass
class _PDMemory:
    last_wrench: Array = field(default_factory=lambda: np.zeros(6))
    last_achieved: Array = field(default_factory=lambda: np.zeros(6))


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
        control_hz: float = 250.0,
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

    def _new_memory(self) -> _PDMemory:
        return _PDMemory()

    def desired_acceleration(self, obs: Array) -> list[float]:
        """``v - delta_1 + x2d_dot`` in m/s^2 and rad/s^2 (6 floats), for one observation (30,)."""
        ol = obs.tolist()
        e1, e2 = self._errors(ol)
        d1 = self._delta_1(ol[3:6], ol[9:12])
        kp, kd = self._kp_l, self._kd_l
        return [kp[i] * e1[i] + kd[i] * e2[i] + ol[24 + i] - d1[i] for i in range(6)]

    def _delta_1(self, eta: list[float], eta_dot: list[float]) -> list[float]:
        """:func:`hexa_gym.dynamics.delta_1` in closed form for a diagonal inertia (floats).

        ``M^-1 C eta_dot = Omega^-1 [I^-1 (w x I w) + Omega_dot eta_dot]`` with ``w = Omega eta_dot``.
        """
        phi, theta, _ = eta
        dphi, dth, dpsi = eta_dot
        sf, cf = math.sin(phi), math.cos(phi)
        st, ct = math.sin(theta), math.cos(theta)
        I0, I1, I2 = self._inertia_l
        w0, w1, w2 = dphi - st * dpsi, cf * dth + ct * sf * dpsi, -sf * dth + ct * cf * dpsi
        b0 = (I2 - I1) * w1 * w2 / I0 - ct * dth * dpsi
        b1 = (I0 - I2) * w2 * w0 / I1 - sf * dphi * dth + (-st * sf * dth + ct * cf * dphi) * dpsi
        b2 = (I1 - I0) * w0 * w1 / I2 - cf * dphi * dth + (-st * cf * dth - ct * sf * dphi) * dpsi
        k = (b1 * sf + b2 * cf) / ct  # Omega^-1 b
        return [0.0, 0.0, -self._g, -(b0 + k * st), -(b1 * cf - b2 * sf), -k]

    def _act(self, obs: Array, memory: _PDMemory) -> Array:
        u, _ = self._wrench_from_accel(self.desired_acceleration(obs), obs[3:6].tolist())
        action, achieved = self._allocate(u)
        memory.last_wrench = np.array(u)
        memory.last_achieved = achieved
        return action

    def steady_state_offset(self, force_world: Any) -> Array:
        """Predicted position offset ``F / (m kp)`` in m under a constant world force ``F`` (N)."""
        return np.asarray(force_world, dtype=float) / (self.params.mass * self._kp[:3])
