"""Changes of the simulated airframe per vehicle: the batched ``ParameterRandomization``, ``ModelMismatch``,
``PayloadMass`` and ``MotorFault``. They read and set the airframe only through the batched protocol
(``true_params``, ``set_true_params``, ``rotor_effectiveness``, ``set_rotor_effectiveness``)."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import VectorEnv
from numpy.typing import ArrayLike, NDArray

from hexa_gym.disturbances.airframe import (
    LOAD_RULE,
    ModelMismatchModel,
    MotorFaultModel,
    ParameterRandomizationModel,
    PayloadMassModel,
    airframe_default,
    gravity_of,
    payload_torque_batch,
)
from hexa_gym.protocol import vehicle_params
from hexa_gym.wrappers.base import airframe_mass
from hexa_gym.wrappers.vector.base import Array, VectorDisturbance


def _is_array(value: Any, ndim: int) -> bool:
    """Whether ``value`` is a NumPy array of ``ndim`` dimensions (the batched form of an argument: one row per
    vehicle; anything else is checked as the single-env wrapper checks it)."""
    return isinstance(value, np.ndarray) and value.ndim == ndim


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
        mass: float = ParameterRandomizationModel.mass,
        inertia: float = ParameterRandomizationModel.inertia,
        k_f: float = ParameterRandomizationModel.k_f,
        sigma: float = ParameterRandomizationModel.sigma,
        motor_tau: float = ParameterRandomizationModel.motor_tau,
        source: str | None = None,
    ) -> None:
        self.model = ParameterRandomizationModel(mass, inertia, k_f, sigma, motor_tau)
        super().__init__(env, source)
        n = len(self.pending)
        true = self.base.true_params
        for i in range(n):
            self.model.check_airframe(vehicle_params(true, i), f"VectorParameterRandomization (vehicle {i})")
        self.factors: list[dict | None] = [None] * n
        self._drawn = np.full(n, None, dtype=object)  # each vehicle's latest params
        self._factor_rows: dict[str, Array] = {}  # each factor, one row per vehicle

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        true = self.base.true_params
        drawn = []
        for i in ids.tolist():
            params, self.factors[i] = self.model.draw(vehicle_params(true, i), self.rng(i))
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
        self,
        env: VectorEnv,
        mass_factor: float = ModelMismatchModel.mass_factor,
        inertia_factor: float = ModelMismatchModel.inertia_factor,
        source: str | None = None,
    ) -> None:
        self.model = ModelMismatchModel(mass_factor, inertia_factor)
        super().__init__(env, source)
        self.mass_factor, self.inertia_factor = self.model.mass_factor, self.model.inertia_factor
        true = self.base.true_params
        self.true_params = [
            self.model.true_params(vehicle_params(true, i), f"vehicle {i}: ") for i in range(len(self.pending))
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
    (N, 3) are reported as by the single wrapper.

    Batched extra: ``mass`` may be a NumPy array (N,) and ``com_offset`` one of (N, 3), one load per vehicle
    (each checked as the single wrapper checks its one); a vehicle whose mass is 0 carries nothing.
    """

    twin = "PayloadMass"
    requires = ("sim_time", "set_external_wrench", "true_state", "true_params", "set_true_params")

    def __init__(
        self,
        env: VectorEnv,
        start: float,
        duration: float = PayloadMassModel.duration,
        mass: float | ArrayLike | None = None,
        com_offset: ArrayLike = PayloadMassModel.com_offset,
        source: str | None = None,
    ) -> None:
        if mass is None:  # as the single-env wrapper: scaled to a far lighter or heavier airframe, with a warning
            mass = airframe_default(
                "VectorPayloadMass", "mass", PayloadMassModel.mass, airframe_mass(env), 1.0, LOAD_RULE
            )
        per_vehicle = _is_array(mass, 1) or _is_array(com_offset, 2)
        if per_vehicle:
            masses = np.asarray(mass, dtype=float).reshape(-1)
            offsets = np.asarray(com_offset, dtype=float).reshape(-1, 3)
            masses, _ = np.broadcast_arrays(masses, offsets[:, 0])
            offsets = np.broadcast_to(offsets, (len(masses), 3))
            models = [
                PayloadMassModel(start, duration, m, r) if m != 0.0 else None
                for m, r in zip(masses.tolist(), offsets.tolist())
            ]
            self.model = next((m for m in models if m is not None), PayloadMassModel(start, duration))
        else:
            self.model = PayloadMassModel(start, duration, mass, com_offset)
        super().__init__(env, source)
        true = self.base.true_params
        n = len(self.pending)
        if per_vehicle and len(models) != n:
            raise ValueError(f"mass and com_offset per vehicle must have {n} rows, got {len(models)}")
        self._models: list[PayloadMassModel | None] = models if per_vehicle else [self.model] * n
        self._mass = np.array([0.0 if m is None else m.mass for m in self._models])  # kg per vehicle
        self._offset = np.array([np.zeros(3) if m is None else m.com_offset for m in self._models])  # m, (N, 3)
        self._last_load: list[Any] = [None] * n  # (params, the same with the load) of each vehicle's last pick-up
        for i, m in enumerate(self._models):
            if m is not None:
                current = vehicle_params(true, i)
                self._last_load[i] = current, m.check_airframe(current, f"VectorPayloadMass (vehicle {i})")
        self._before: list[Any] = [None] * n
        self._loaded: list[Any] = [None] * n
        self._g = np.zeros(n)  # gravity of each loaded vehicle, m/s^2 (0: not carrying)
        self._on = np.zeros(n, dtype=bool)  # whether _loaded[i] is set (read each step)

    @property
    def carrying(self) -> NDArray[np.bool_]:
        """(N,) True where the load is on."""
        return self._on.copy()

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        for i in ids.tolist():  # the engine restored the reset params: the load is off
            self._before[i] = self._loaded[i] = None
        self._g[ids] = 0.0
        self._on[ids] = False

    def apply(self) -> None:
        on = np.asarray(self.model.carried(np.asarray(self.base.sim_time, dtype=float)), dtype=bool)
        on = on & (self._mass > 0.0)
        change = np.flatnonzero(on != self._on)
        if len(change):
            true = self.base.true_params
            new = []
            for i in change.tolist():
                current, m = vehicle_params(true, i), self._models[i]
                if on[i]:
                    last = self._last_load[i]  # a vehicle that picks the load up again from the same params
                    loaded = last[1] if last is not None and last[0] is current else m.loaded(current)
                    self._last_load[i] = current, loaded
                    self._before[i], self._loaded[i] = current, loaded
                    self._g[i] = gravity_of(self._loaded[i])
                    new.append(self._loaded[i])
                else:
                    new.append(m.unloaded(current, self._before[i], self._loaded[i]))
                    self._before[i] = self._loaded[i] = None
                    self._g[i] = 0.0
            self._on[change] = on[change]
            self.base.set_true_params(new, env_ids=change)
        n = len(self.pending)
        torque = np.zeros((n, 3))
        if np.any(self._offset) and self._g.any():
            torque = payload_torque_batch(self.base.true_state.rotation, self._weight(), self._offset)
        self.set_model_wrench(np.zeros((n, 3)), torque)

    def _weight(self) -> Array:
        """Each vehicle's load weight, N (world), (N, 3): zero where not carried."""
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
    Batched extra: ``rotor`` and ``fraction`` may be NumPy arrays (N,), one per vehicle (each checked as the
    single wrapper checks its one).
    """

    twin = "MotorFault"
    requires = ("sim_time", "rotor_effectiveness", "set_rotor_effectiveness")

    def __init__(
        self,
        env: VectorEnv,
        rotor: int | ArrayLike = MotorFaultModel.rotor,
        fraction: float | ArrayLike = MotorFaultModel.fraction,
        start: float = MotorFaultModel.start,
        duration: float = MotorFaultModel.duration,
        source: str | None = None,
    ) -> None:
        per_vehicle = _is_array(rotor, 1) or _is_array(fraction, 1)
        if per_vehicle:
            rotors, fractions = np.broadcast_arrays(np.asarray(rotor), np.asarray(fraction, dtype=float))
            models = [MotorFaultModel(r, f, start, duration) for r, f in zip(rotors.tolist(), fractions.tolist())]
            self.model = models[0]
        else:
            self.model = MotorFaultModel(rotor, fraction, start, duration)
        super().__init__(env, source)
        n_rotors = np.shape(self.base.rotor_effectiveness)[-1]
        n = len(self.pending)
        if per_vehicle:
            if len(models) != n:
                raise ValueError(f"rotor and fraction per vehicle must have shape ({n},), got {rotors.shape}")
            for m in models:
                m.check_rotors(n_rotors)
            self.rotor = np.array([m.rotor for m in models], dtype=np.intp)
            self.fraction = np.array([m.fraction for m in models])
        else:
            self.model.check_rotors(n_rotors)
            self.rotor, self.fraction = self.model.rotor, self.model.fraction
        self.state = self.model.init(n)

    @property
    def active(self) -> NDArray[np.bool_]:
        """(N,) True where the fault is on."""
        return self.state.active

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        self.model.reset(self.state, ids)

    def apply(self) -> None:
        begin, end = self.model.transition(self.state, np.asarray(self.base.sim_time, dtype=float))
        if begin.any() or end.any():
            eff = self.model.change(self.state, self.base.rotor_effectiveness, begin, end, self.rotor, self.fraction)
            self.base.set_rotor_effectiveness(eff)

    def detail(self) -> dict[str, Any]:
        n = len(self.pending)
        return {
            "active": self.active,
            "rotor": np.broadcast_to(self.rotor, (n,)).copy(),
            "fraction": np.broadcast_to(self.fraction, (n,)).copy(),
            "rotor_effectiveness": np.array(self.base.rotor_effectiveness, dtype=float),
        }
