"""Disturbances for :class:`~hexa_gym.vector.TiltedHexarotorVectorEnv`, as Gymnasium vector wrappers.

Each wrapper is the batched twin of one in :mod:`hexa_gym.wrappers` and calls the same pure function for its
physics (:func:`~hexa_gym.wrappers.schedules.wind_shear_force`, ``wind_blow_force``, ``payload_force``,
:func:`~hexa_gym.wrappers.randomization.randomize_params`, :class:`~hexa_gym.wrappers.dryden.DrydenGust`,
:func:`~hexa_gym.wrappers.dryden.drag_force`); schedules of time are evaluated once per distinct vehicle time.
Random draws come from each vehicle's own generator (``env.unwrapped.np_randoms[i]``), so vehicle ``i`` of
``reset(seed=s)`` sees what a single env reset with ``seed=s + i`` would.

Wrappers act on the vehicles that ``env.unwrapped.just_reset`` names after each ``reset``/``step`` (the
Gymnasium 1.x next-step autoreset resets vehicles inside ``step``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np
from gymnasium.vector import VectorEnv, VectorWrapper
from numpy.typing import ArrayLike, NDArray

from hexa_gym.wrappers.base import check_finite, check_nonnegative, check_vector3
from hexa_gym.wrappers.dryden import AIR_DENSITY, KNOT, DrydenGust, drag_force, dryden_low_altitude
from hexa_gym.wrappers.randomization import _check_relative, randomize_params
from hexa_gym.wrappers.schedules import (
    DEFAULT_PERIOD_S,
    _as_wrench,
    payload_force,
    wind_blow_force,
    wind_shear_force,
)

Array = NDArray[np.float64]


def per_vehicle_time(fn: Callable[[float], Any], times: Array) -> tuple[Array, Array]:
    """``fn(t)`` (a force (3,), a wrench (6,) or ``(force, torque)``) at every vehicle's time, as (N, 3) arrays.

    ``fn`` is called once per distinct time (all vehicles share it unless autoreset desynchronised them).
    """
    uniq, inverse = np.unique(times, return_inverse=True)
    forces = np.empty((len(uniq), 3))
    torques = np.empty((len(uniq), 3))
    for j, t in enumerate(uniq.tolist()):
        forces[j], torques[j] = _as_wrench(fn(t))
    return forces[inverse], torques[inverse]


class VectorWrenchSchedule(VectorWrapper):
    """A wrench ``fn(t)`` of time (s) on every vehicle, at its own ``sim_time``: the batched ``WrenchSchedule``.

    ``fn`` returns a force (3,) in N (world), a wrench (6,) or ``(force, torque)`` (torque in N m, body), as for
    :class:`~hexa_gym.wrappers.WrenchSchedule`; it is held over each control step.
    """

    def __init__(self, env: VectorEnv, fn: Callable[[float], Any], source: str | None = None) -> None:
        super().__init__(env)
        if not callable(fn):
            raise ValueError(f"fn must be callable as fn(t), got {type(fn).__name__}")
        self._fn = fn
        self.source = source or type(self).__name__

    def step(self, actions: ArrayLike):
        base = self.env.unwrapped
        force, torque = per_vehicle_time(self._fn, base.sim_time)
        base.set_external_wrench(self.source, force, torque)
        return self.env.step(actions)


class VectorWindShear(VectorWrenchSchedule):
    """Eq. 41 on every vehicle (the batched :class:`~hexa_gym.wrappers.WindShear`; same arguments)."""

    def __init__(
        self,
        env: VectorEnv,
        amplitude: float = 0.5,
        start: float = 31.0,
        duration: float = 14.0,
        period: float = DEFAULT_PERIOD_S,
        source: str | None = None,
    ) -> None:
        fn = partial(
            wind_shear_force,
            amplitude=check_finite("amplitude (N)", amplitude),
            start=check_finite("start (s)", start),
            duration=check_nonnegative("duration", duration),
            period=check_nonnegative("period", period),
        )
        super().__init__(env, fn, source)


class VectorWindBlow(VectorWrenchSchedule):
    """Eq. 42 on every vehicle (the batched :class:`~hexa_gym.wrappers.WindBlow`; same arguments)."""

    def __init__(
        self,
        env: VectorEnv,
        amplitude: float = 0.5,
        start: float = 22.0,
        duration: float = 10.0,
        period: float = DEFAULT_PERIOD_S,
        source: str | None = None,
    ) -> None:
        fn = partial(
            wind_blow_force,
            amplitude=check_finite("amplitude (N)", amplitude),
            start=check_finite("start (s)", start),
            duration=check_nonnegative("duration", duration),
            period=check_nonnegative("period", period),
        )
        super().__init__(env, fn, source)


class VectorPayload(VectorWrenchSchedule):
    """The section 5.2 payload force on every vehicle (the batched :class:`~hexa_gym.wrappers.Payload`)."""

    def __init__(
        self,
        env: VectorEnv,
        start: float = 10.0,
        duration: float = 12.0,
        force_z: float = -5.0,
        source: str | None = None,
    ) -> None:
        fn = partial(
            payload_force,
            start=check_finite("start (s)", start),
            duration=check_nonnegative("duration", duration),
            force_z=check_finite("force_z (N)", force_z),
        )
        super().__init__(env, fn, source)


class _ResetAware(VectorWrapper):
    """Calls :meth:`on_reset` with the ids of the vehicles the last reset/step reset."""

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        raise NotImplementedError

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.on_reset(np.flatnonzero(self.env.unwrapped.just_reset))
        return obs, info

    def step(self, actions: ArrayLike):
        out = self.env.step(actions)
        ids = np.flatnonzero(self.env.unwrapped.just_reset)
        if len(ids):
            self.on_reset(ids)
        return out


class VectorParameterRandomization(_ResetAware):
    """At every vehicle's reset, draw its true params (the batched :class:`~hexa_gym.wrappers.ParameterRandomization`).

    Vehicle ``i`` draws with :func:`~hexa_gym.wrappers.randomization.randomize_params` from its own generator;
    the arguments are the relative half-widths of the single-env wrapper.
    """

    def __init__(
        self,
        env: VectorEnv,
        mass: float = 0.1,
        inertia: float = 0.2,
        k_f: float = 0.05,
        sigma: float = 0.2,
        motor_tau: float = 0.2,
    ) -> None:
        super().__init__(env)
        self._ranges = {
            name: _check_relative(name, value)
            for name, value in (
                ("mass", mass),
                ("inertia", inertia),
                ("k_f", k_f),
                ("sigma", sigma),
                ("motor_tau", motor_tau),
            )
        }

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        base = self.env.unwrapped
        true = base.true_params
        drawn = [randomize_params(true.params(int(i)), base.np_randoms[int(i)], **self._ranges)[0] for i in ids]
        base.set_true_params(drawn, env_ids=ids)


class VectorMotorFault(_ResetAware):
    """Rotor ``rotor`` of every vehicle loses ``fraction`` of its thrust on ``[start, start + duration]`` s.

    The batched :class:`~hexa_gym.wrappers.MotorFault`: at the first control step whose start time is >= ``start``
    the rotor's effectiveness is multiplied by ``1 - fraction``; after ``duration`` the value found is put back.
    """

    def __init__(
        self, env: VectorEnv, rotor: int = 0, fraction: float = 0.5, start: float = 0.0, duration: float = math.inf
    ) -> None:
        super().__init__(env)
        n = self.env.unwrapped.params.n_rotors
        if not (isinstance(rotor, (int, np.integer)) and 0 <= rotor < n):
            raise ValueError(f"rotor must be an integer in [0, {n - 1}], got {rotor!r}")
        f = float(fraction)
        if not (math.isfinite(f) and 0.0 <= f <= 1.0):
            raise ValueError(f"fraction must be in [0, 1], got {fraction!r}")
        self.rotor, self.fraction = int(rotor), f
        self._start = check_finite("start (s)", start)
        self._duration = check_nonnegative("duration", duration, "s", allow_inf=True)
        N = self.env.unwrapped.num_envs
        self._before = np.full(N, np.nan)  # NaN: fault not active
        self._done = np.zeros(N, dtype=bool)

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        self._before[ids] = np.nan
        self._done[ids] = False

    def step(self, actions: ArrayLike):
        base = self.env.unwrapped
        t = base.sim_time
        active = ~np.isnan(self._before)
        begin = ~self._done & ~active & (t >= self._start)
        end = active & (t > self._start + self._duration)
        if begin.any() or end.any():
            eff = base.rotor_effectiveness
            self._before[begin] = eff[begin, self.rotor]
            eff[begin, self.rotor] *= 1.0 - self.fraction
            eff[end, self.rotor] = self._before[end]
            self._before[end] = np.nan
            self._done |= end
            base.set_rotor_effectiveness(eff)
        return super().step(actions)


class VectorSensorNoise(_ResetAware):
    """Gaussian noise and a bias on the measured x1, x2 (first 12 entries) of every observation.

    The batched :class:`~hexa_gym.wrappers.SensorNoise`: ``offset = bias + std * n``, ``n`` standard normal (12,)
    drawn from each vehicle's own generator. ``std`` and ``bias``: a scalar, (12,) for every vehicle or (N, 12)
    per vehicle, in m, rad, m/s, rad/s (the x1, x2 layout of :mod:`hexa_gym.observation`).
    """

    def __init__(self, env: VectorEnv, std: ArrayLike, bias: ArrayLike = 0.0) -> None:
        super().__init__(env)
        N = self.env.unwrapped.num_envs
        values = []
        for name, value in (("std", std), ("bias", bias)):
            v = np.asarray(value, dtype=float)
            if v.shape not in ((), (12,), (N, 12)) or not np.all(np.isfinite(v)):
                raise ValueError(f"{name} must be finite, a scalar, (12,) or ({N}, 12); got shape {v.shape}")
            values.append(np.broadcast_to(v, (N, 12)).copy())
        self._std, self._bias = values
        if np.any(self._std < 0):
            raise ValueError("std must be >= 0")

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        pass

    def _noisy(self, obs: Array) -> Array:
        rngs = self.env.unwrapped.np_randoms
        normal = np.stack([g.standard_normal(12) for g in rngs])
        out = obs.copy()
        out[:, :12] += self._bias + self._std * normal
        return out

    def reset(self, *, seed=None, options=None):
        obs, info = super().reset(seed=seed, options=options)
        return self._noisy(obs), info

    def step(self, actions: ArrayLike):
        obs, reward, terminated, truncated, info = super().step(actions)
        return self._noisy(obs), reward, terminated, truncated, info


class VectorDrydenWind(_ResetAware):
    """Dryden turbulence plus mean wind as drag on every vehicle (the batched :class:`~hexa_gym.wrappers.DrydenWind`).

    Arguments are the single-env wrapper's. Each vehicle has its own :class:`~hexa_gym.wrappers.dryden.DrydenGust`
    filter state, drawn and driven from its own generator; the filters step in a Python loop over vehicles (about
    35 us per vehicle per control step: the price of reusing the single-env filter unchanged), the drag is array code.
    """

    def __init__(
        self,
        env: VectorEnv,
        w20: float = 15.0 * KNOT,
        altitude: float = 2.0,
        direction_deg: float = 0.0,
        include_mean_wind: bool = True,
        airspeed: float | None = None,
        drag_coefficients: ArrayLike = (1.0, 1.0, 1.2),
        areas_m2: ArrayLike = (0.04, 0.04, 0.09),
        air_density: float = AIR_DENSITY,
        relative_to_body: bool = True,
        source: str | None = None,
    ) -> None:
        super().__init__(env)
        spec = dryden_low_altitude(float(altitude), float(w20))
        if not math.isfinite(direction_deg):
            raise ValueError(f"direction_deg must be a finite number, got {direction_deg!r}")
        v = spec["mean_wind"] if airspeed is None else float(airspeed)
        N = self.env.unwrapped.num_envs
        self._gusts = [DrydenGust(spec["sigma"], spec["length"], v) for _ in range(N)]
        self._cd = check_vector3("drag_coefficients", drag_coefficients, "1")
        self._area = check_vector3("areas_m2", areas_m2, "m^2")
        if np.any(self._cd < 0) or np.any(self._area < 0) or not (math.isfinite(air_density) and air_density > 0):
            raise ValueError("drag_coefficients and areas_m2 must be >= 0 and air_density in (0, inf) kg/m^3")
        self._rho = float(air_density)
        psi = math.radians(direction_deg)
        # columns: u (along the mean wind), v (horizontal, to its left), w (up), in world axes
        self._axes = np.array([[math.cos(psi), -math.sin(psi), 0.0], [math.sin(psi), math.cos(psi), 0.0], [0, 0, 1.0]])
        self._mean_world = self._axes @ np.array([spec["mean_wind"] if include_mean_wind else 0.0, 0.0, 0.0])
        self._relative = bool(relative_to_body)
        self._uvw = np.zeros((N, 3))
        self._t_last = np.full(N, np.nan)  # NaN: no step since the vehicle's reset
        self.source = source or "DrydenWind"

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        rngs = self.env.unwrapped.np_randoms
        for i in ids.tolist():
            self._uvw[i] = self._gusts[i].reset(rngs[i])
        self._t_last[ids] = np.nan

    def step(self, actions: ArrayLike):
        base = self.env.unwrapped
        t = base.sim_time
        rngs = base.np_randoms
        for i in np.flatnonzero(t > self._t_last).tolist():  # NaN compares False: the first step holds the draw
            self._uvw[i] = self._gusts[i].step(float(t[i] - self._t_last[i]), rngs[i])
        self._t_last = t.astype(float)
        wind = self._mean_world + self._uvw @ self._axes.T
        v_rel = wind - base.true_state.velocity if self._relative else wind
        base.set_external_wrench(self.source, drag_force(v_rel, self._cd, self._area, self._rho))
        return super().step(actions)
