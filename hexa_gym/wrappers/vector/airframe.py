"""Changes of the simulated airframe per vehicle: the batched ``ParameterRandomization``, ``ModelMismatch``,
``PayloadMass`` and ``MotorFault``. They read and set the airframe only through the batched protocol
(``true_params``, ``set_true_params``, ``rotor_effectiveness``, ``set_rotor_effectiveness``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium.vector import VectorEnv
from numpy.typing import ArrayLike, NDArray

from hexa_gym.model.params import GRAVITY
from hexa_gym.protocol import vehicle_params
from hexa_gym.validation import check_finite, check_nonnegative, check_range, integer
from hexa_gym.wrappers.payload import check_payload, gravity_of, payload_params
from hexa_gym.wrappers.randomization import (
    check_mismatch,
    check_randomizable,
    mismatch_params,
    randomize_params,
    relative_ranges,
)
from hexa_gym.wrappers.schedules import active_window, check_window
from hexa_gym.wrappers.vector.base import Array, VectorDisturbance


class VectorParameterRandomization(VectorDisturbance):
    """At every vehicle's reset, draw its true params (the batched :class:`~hexa_gym.wrappers.ParameterRandomization`).

    Vehicle ``i`` draws with :func:`~hexa_gym.wrappers.randomization.randomize_params` from its own stream of
    this wrapper (see :mod:`hexa_gym.wrappers.vector.base`), around the params its resets restore; the
    arguments are the relative half-widths of the single-env wrapper, checked as there for every vehicle.
    ``factors`` holds each vehicle's latest factors (a dict per vehicle).
    """

    twin = "ParameterRandomization"
    requires = ("true_params", "set_true_params")

    def __init__(
        self,
        env: VectorEnv,
        mass: float = 0.1,
        inertia: float = 0.2,
        k_f: float = 0.05,
        sigma: float = 0.2,
        motor_tau: float = 0.2,
        source: str | None = None,
    ) -> None:
        super().__init__(env, source)
        self._ranges = relative_ranges(mass, inertia, k_f, sigma, motor_tau)
        n = len(self.pending)
        true = self.base.true_params
        for i in range(n):
            check_randomizable(vehicle_params(true, i), self._ranges, f"VectorParameterRandomization (vehicle {i})")
        self.factors: list[dict | None] = [None] * n
        self._drawn = np.full(n, None, dtype=object)  # each vehicle's latest params
        self._factor_rows: dict[str, Array] = {}  # each factor, one row per vehicle

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        true = self.base.true_params
        drawn = []
        for i in ids.tolist():
            params, self.factors[i] = randomize_params(vehicle_params(true, i), self.rng(i), **self._ranges)
            drawn.append(params)
            self._drawn[i] = params
            for name, value in self.factors[i].items():
                rows = self._factor_rows.get(name)
                if rows is None:
                    rows = self._factor_rows[name] = np.zeros((len(self.factors),) + np.shape(value))
                rows[i] = value
        if drawn:
            self.base.set_true_params(drawn, env_ids=ids)

    def detail(self) -> dict[str, Any]:
        """``true_params`` (an object array of each vehicle's params) and ``factors``."""
        return {"true_params": self._drawn.copy(), "factors": {k: v.copy() for k, v in self._factor_rows.items()}}


class VectorModelMismatch(VectorDisturbance):
    """After every vehicle's reset, its true mass and inertia scaled by fixed factors (the batched
    :class:`~hexa_gym.wrappers.ModelMismatch`, same arguments and checks). ``true_mass_kg`` (N,) is reported."""

    twin = "ModelMismatch"
    requires = ("true_params", "set_true_params")

    def __init__(
        self, env: VectorEnv, mass_factor: float = 1.2, inertia_factor: float = 1.3, source: str | None = None
    ) -> None:
        super().__init__(env, source)
        self.mass_factor, self.inertia_factor = check_mismatch(mass_factor, inertia_factor)
        true = self.base.true_params
        self.true_params = [
            mismatch_params(vehicle_params(true, i), self.mass_factor, self.inertia_factor, f"vehicle {i}: ")
            for i in range(len(self.pending))
        ]
        self._mass = np.array([float(p.mass) for p in self.true_params])

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        if len(ids):
            self.base.set_true_params([self.true_params[i] for i in ids.tolist()], env_ids=ids)

    def detail(self) -> dict[str, Any]:
        return {"true_mass_kg": self._mass.copy()}


class VectorPayloadMass(VectorDisturbance):
    """A point mass carried by every vehicle on ``[start, start + duration]`` s of its own time: the batched
    :class:`~hexa_gym.wrappers.PayloadMass` (same arguments, defaults and checks, the same
    :func:`~hexa_gym.wrappers.payload.payload_params`). An offset load adds the gravity torque of the load,
    ``r x (R^T m_p (0, 0, -g))`` (N m, body), per vehicle. ``added_mass_kg`` (N,) and ``gravity_force_world``
    (N, 3) are reported as by the single wrapper."""

    twin = "PayloadMass"
    requires = ("sim_time", "set_external_wrench", "true_state", "true_params", "set_true_params")

    def __init__(
        self,
        env: VectorEnv,
        start: float,
        duration: float = 12.0,
        mass: float = 5.0 / GRAVITY,
        com_offset: ArrayLike = (0.0, 0.0, 0.0),
        source: str | None = None,
    ) -> None:
        super().__init__(env, source)
        self._start, self._duration = check_window(start, duration)
        true = self.base.true_params
        n = len(self.pending)
        for i in range(n):
            self._mass, self._offset = check_payload(vehicle_params(true, i), mass, com_offset)
        self._before: list[Any] = [None] * n
        self._loaded: list[Any] = [None] * n
        self._g = np.zeros(n)  # gravity of each loaded vehicle, m/s^2 (0: not carrying)

    @property
    def carrying(self) -> NDArray[np.bool_]:
        """(N,) True where the load is on."""
        return np.array([p is not None for p in self._loaded])

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        for i in ids.tolist():  # the engine restored the reset params: the load is off
            self._before[i] = self._loaded[i] = None
        self._g[ids] = 0.0

    def apply(self) -> None:
        on = np.asarray(active_window(self.base.sim_time, self._start, self._duration), dtype=bool)
        change = np.flatnonzero(on != self.carrying)
        if len(change):
            true = self.base.true_params
            new = []
            for i in change.tolist():
                current = vehicle_params(true, i)
                if on[i]:
                    self._before[i], self._loaded[i] = current, payload_params(current, self._mass, self._offset)
                    new.append(self._loaded[i])
                    self._g[i] = gravity_of(self._loaded[i])
                else:  # as the single wrapper: restore, or take off only the load if someone changed the params
                    new.append(
                        self._before[i]
                        if current == self._loaded[i]
                        else payload_params(current, -self._mass, self._offset)
                    )
                    self._before[i] = self._loaded[i] = None
                    self._g[i] = 0.0
            self.base.set_true_params(new, env_ids=change)
        n = len(self.pending)
        torque = np.zeros((n, 3))
        if np.any(self._offset) and self._g.any():
            rotation = self.base.true_state.rotation  # (N, 3, 3), body to world
            weight_body = np.einsum("nji,nj->ni", rotation, self._weight())
            torque = np.cross(self._offset, weight_body)
        self.set_wrench(np.zeros((n, 3)), torque)

    def _weight(self) -> Array:
        w = np.zeros((len(self.pending), 3))
        w[:, 2] = -self._mass * self._g
        return w

    def detail(self) -> dict[str, Any]:
        carrying = self.carrying
        return {"added_mass_kg": np.where(carrying, self._mass, 0.0), "gravity_force_world": self._weight()}


class VectorMotorFault(VectorDisturbance):
    """Rotor ``rotor`` of every vehicle loses ``fraction`` of its thrust on ``[start, start + duration]`` s.

    The batched :class:`~hexa_gym.wrappers.MotorFault` (same arguments and checks): at the first control step
    whose start time is >= ``start`` the rotor's effectiveness is multiplied by ``1 - fraction``; after
    ``duration`` the value found is put back. The rotor count is the width of ``rotor_effectiveness``.
    """

    twin = "MotorFault"
    requires = ("sim_time", "rotor_effectiveness", "set_rotor_effectiveness")

    def __init__(
        self,
        env: VectorEnv,
        rotor: int = 0,
        fraction: float = 0.5,
        start: float = 0.0,
        duration: float = math.inf,
        source: str | None = None,
    ) -> None:
        super().__init__(env, source)
        n_rotors = np.shape(self.base.rotor_effectiveness)[-1]
        self.rotor = integer("rotor", rotor, 0, n_rotors - 1)
        self.fraction = check_range("fraction", fraction, 0.0, 1.0)
        self._start = check_finite("start", start, "s")
        self._duration = check_nonnegative("duration", duration, "s", allow_inf=True)
        n = len(self.pending)
        self._before = np.full(n, np.nan)  # NaN: fault not active
        self._done = np.zeros(n, dtype=bool)

    @property
    def active(self) -> NDArray[np.bool_]:
        """(N,) True where the fault is on."""
        return ~np.isnan(self._before)

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        self._before[ids] = np.nan
        self._done[ids] = False

    def apply(self) -> None:
        t = np.asarray(self.base.sim_time)
        active = self.active
        begin = ~self._done & ~active & (t >= self._start)
        end = active & (t > self._start + self._duration)
        if begin.any() or end.any():
            eff = np.array(self.base.rotor_effectiveness, dtype=float)
            self._before[begin] = eff[begin, self.rotor]
            eff[begin, self.rotor] *= 1.0 - self.fraction
            eff[end, self.rotor] = self._before[end]
            self._before[end] = np.nan
            self._done |= end
            self.base.set_rotor_effectiveness(eff)

    def detail(self) -> dict[str, Any]:
        n = len(self._done)
        return {
            "active": self.active,
            "rotor": np.full(n, self.rotor),
            "fraction": np.full(n, self.fraction),
            "rotor_effectiveness": np.array(self.base.rotor_effectiveness, dtype=float),
        }
