"""Changes of the simulated airframe per vehicle: the batched ``ParameterRandomization`` and ``MotorFault``."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium.vector import VectorEnv
from numpy.typing import NDArray

from hexa_gym.validation import integer
from hexa_gym.wrappers.base import check_finite, check_nonnegative
from hexa_gym.wrappers.randomization import check_randomizable, randomize_params, relative_ranges
from hexa_gym.wrappers.vector.base import Array, VectorDisturbance


class VectorParameterRandomization(VectorDisturbance):
    """At every vehicle's reset, draw its true params (the batched :class:`~hexa_gym.wrappers.ParameterRandomization`).

    Vehicle ``i`` draws with :func:`~hexa_gym.wrappers.randomization.randomize_params` from its own stream of
    this wrapper (see :mod:`hexa_gym.wrappers.vector.base`), around the params its resets restore; the
    arguments are the relative half-widths of the single-env wrapper, checked as there for every vehicle.
    ``factors`` holds each vehicle's latest factors (a dict per vehicle).
    """

    twin = "ParameterRandomization"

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
        true = self.env.unwrapped.true_params
        for i in range(true.num_envs):
            check_randomizable(true.params(i), self._ranges, f"VectorParameterRandomization (vehicle {i})")
        self.factors: list[dict | None] = [None] * true.num_envs
        self._drawn = np.full(true.num_envs, None, dtype=object)  # each vehicle's latest HexarotorParams
        self._factor_rows: dict[str, Array] = {}  # each factor, one row per vehicle

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        base = self.env.unwrapped
        true = base.true_params
        drawn = []
        for i in ids.tolist():
            params, self.factors[i] = randomize_params(true.params(i), self.rng(i), **self._ranges)
            drawn.append(params)
            self._drawn[i] = params
            for name, value in self.factors[i].items():
                rows = self._factor_rows.get(name)
                if rows is None:
                    rows = self._factor_rows[name] = np.zeros((len(self.factors),) + np.shape(value))
                rows[i] = value
        if drawn:
            base.set_true_params(drawn, env_ids=ids)

    def detail(self) -> dict[str, Any]:
        """``true_params`` (an object array of each vehicle's :class:`HexarotorParams`) and ``factors``."""
        return {"true_params": self._drawn.copy(), "factors": {k: v.copy() for k, v in self._factor_rows.items()}}


class VectorMotorFault(VectorDisturbance):
    """Rotor ``rotor`` of every vehicle loses ``fraction`` of its thrust on ``[start, start + duration]`` s.

    The batched :class:`~hexa_gym.wrappers.MotorFault` (same arguments): at the first control step whose start
    time is >= ``start`` the rotor's effectiveness is multiplied by ``1 - fraction``; after ``duration`` the
    value found is put back.
    """

    twin = "MotorFault"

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
        n = self.env.unwrapped.params.n_rotors
        index = integer("rotor", rotor, 0, n - 1)
        f = check_finite("fraction", fraction)
        if not 0.0 <= f <= 1.0:
            raise ValueError(f"fraction must be in [0, 1], got {fraction!r}")
        self.rotor, self.fraction = index, f
        self._start = check_finite("start", start, "s")
        self._duration = check_nonnegative("duration", duration, "s", allow_inf=True)
        N = self.env.unwrapped.num_envs
        self._before = np.full(N, np.nan)  # NaN: fault not active
        self._done = np.zeros(N, dtype=bool)

    @property
    def active(self) -> NDArray[np.bool_]:
        """(N,) True where the fault is on."""
        return ~np.isnan(self._before)

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        self._before[ids] = np.nan
        self._done[ids] = False

    def apply(self) -> None:
        base = self.env.unwrapped
        t = base.sim_time
        active = self.active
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

    def detail(self) -> dict[str, Any]:
        n = len(self._done)
        return {
            "active": self.active,
            "rotor": np.full(n, self.rotor),
            "fraction": np.full(n, self.fraction),
            "rotor_effectiveness": self.env.unwrapped.rotor_effectiveness,
        }
