"""Sensor noise, bias, delay and update rate per vehicle: the batched :class:`~hexa_gym.wrappers.SensorNoise`."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import VectorEnv
from numpy.typing import ArrayLike, NDArray

from hexa_gym.disturbances.sensing import SensingModel
from hexa_gym.protocol import ObservationLayout, declared, has_member, protocol_chain
from hexa_gym.validation import check_range
from hexa_gym.wrappers.sensing import make_sensing_model, measurement_due, next_sample_s, sensor_offset
from hexa_gym.wrappers.vector.base import Array, VectorDisturbance

_NOISE_FIELDS = ("std_x1", "std_x2", "bias_x1", "bias_x2", "uniform_x1", "uniform_x2")


def vehicle_models(num_envs: int, model: Any, preset: Any, **fields: Any) -> list[SensingModel]:
    """One :class:`SensingModel` per vehicle from :class:`VectorSensorNoise`'s arguments.

    ``model``: a model for all vehicles or a sequence of ``num_envs``; the noise fields: as for ``SensorNoise``,
    or an (N, 6) array (one row per vehicle); all vehicles must share ``delay_s`` and ``rate_hz``.
    """
    if model is not None and not isinstance(model, SensingModel) and isinstance(model, Sequence):
        if len(model) != num_envs:
            raise ValueError(
                f"model as a sequence must hold one SensingModel per vehicle ({num_envs}), got {len(model)}"
            )
        models = [make_sensing_model(model=m, preset=preset, **fields) for m in model]
    else:
        per = {k: np.asarray(v) for k, v in fields.items() if k in _NOISE_FIELDS and v is not None and np.ndim(v) == 2}
        for k, v in per.items():
            if v.shape != (num_envs, 6):
                raise ValueError(f"{k} per vehicle must have shape ({num_envs}, 6), got {v.shape}")
        if not per:
            models = [make_sensing_model(model=model, preset=preset, **fields)] * num_envs
        else:
            models = [
                make_sensing_model(model=model, preset=preset, **{**fields, **{k: v[i] for k, v in per.items()}})
                for i in range(num_envs)
            ]
    first = models[0]
    if any(m.delay_s != first.delay_s or m.rate_hz != first.rate_hz for m in models):
        raise ValueError("every vehicle's SensingModel must have the same delay_s and rate_hz")
    return models


def vector_layout(env: VectorEnv, x1_indices: Any, x2_indices: Any) -> ObservationLayout:
    """Where x1, x2 are in each vehicle's observation: the indices given, else the engine's ``observation_layout``."""
    space = env.single_observation_space
    if not isinstance(space, spaces.Box) or len(space.shape) != 1:
        raise ValueError(f"VectorSensorNoise needs a flat Box observation per vehicle (shape (n,)), got {space!r}")
    if (x1_indices is None) != (x2_indices is None):
        raise ValueError(
            "give both x1_indices and x2_indices (or neither, for an env that declares observation_layout)"
        )
    if x1_indices is not None:
        return ObservationLayout.make(x1_indices, x2_indices, space.shape[0])
    layer = next((layer for layer in protocol_chain(env) if has_member(layer, "observation_layout")), None)
    declared = None if layer is None else layer.observation_layout
    if not isinstance(declared, ObservationLayout):
        raise ValueError(
            "VectorSensorNoise does not know where x1 and x2 are in this observation: pass x1_indices and "
            "x2_indices (slices or 6 indices each), or give the env an observation_layout attribute"
        )
    if layer.single_observation_space.shape != space.shape:
        raise ValueError(
            f"the env declares observation_layout for observations of shape {layer.single_observation_space.shape}, "
            f"but a wrapper in between changed them to {space.shape}: pass x1_indices and x2_indices"
        )
    return ObservationLayout.make(declared.x1, declared.x2, space.shape[0])


class VectorSensorNoise(VectorDisturbance):
    """Noise, bias, delay and a finite update rate on the measured x1, x2 of every vehicle's observation.

    The batched :class:`~hexa_gym.wrappers.SensorNoise`: the same arguments (``std_x1``, ``std_x2``,
    ``bias_x1``, ``bias_x2``, ``uniform_x1``, ``uniform_x2``, ``delay_s``, ``rate_hz``, ``model``, ``preset``,
    ``x1_indices``, ``x2_indices``, ``control_dt``, ``source``; see there for units and defaults) and, per
    vehicle, the same measurements: the wrapper calls the single one's pure functions
    (:func:`~hexa_gym.wrappers.sensing.make_sensing_model`, ``measurement_due``, ``next_sample_s``,
    ``sensor_offset``) and vehicle ``i`` draws from its own stream (:mod:`hexa_gym.wrappers.vector.base`).
    Batched extras: a noise field may be an (N, 6) array and ``model`` a sequence of N models (one per
    vehicle; all share ``delay_s`` and ``rate_hz``). Vehicles whose model has no random noise draw nothing.

    ``noise`` (N, 12) is the offset (noise + bias) of the measurement each vehicle shows and
    ``measurement_age_s`` (N,) its age in s.
    """

    twin = "SensorNoise"

    def __init__(
        self,
        env: VectorEnv,
        std_x1: ArrayLike | None = None,
        std_x2: ArrayLike | None = None,
        bias_x1: ArrayLike | None = None,
        bias_x2: ArrayLike | None = None,
        source: str | None = None,
        *,
        uniform_x1: ArrayLike | None = None,
        uniform_x2: ArrayLike | None = None,
        delay_s: float | None = None,
        rate_hz: float | None = None,
        model: SensingModel | Sequence[SensingModel] | None = None,
        preset: str | None = None,
        x1_indices: Any = None,
        x2_indices: Any = None,
        control_dt: float | None = None,
    ) -> None:
        super().__init__(env, source)
        N = len(self.pending)
        self.models = vehicle_models(
            N, model, preset, std_x1=std_x1, std_x2=std_x2, bias_x1=bias_x1, bias_x2=bias_x2,
            uniform_x1=uniform_x1, uniform_x2=uniform_x2, delay_s=delay_s, rate_hz=rate_hz,
        )  # fmt: skip
        self.layout = vector_layout(self.env, x1_indices, x2_indices)
        dt = declared(self.env, "control_dt") if control_dt is None else control_dt
        if dt is None:
            raise ValueError(
                "VectorSensorNoise needs the control step: pass control_dt (s) or use an env with a control_dt attribute"
            )
        self.control_dt = check_range("control_dt", dt, 0.0, math.inf, "s", low_open=True, high_open=True)
        m = self.models[0]
        m.check_rate(self.control_dt)
        self._delay = m.delay_steps(self.control_dt)
        self._rate = m.rate_hz
        idx = self.layout.indices
        self._idx: Any = slice(int(idx[0]), int(idx[0]) + 12) if bool(np.all(np.diff(idx) == 1)) else idx
        self._std = np.array([np.concatenate([v.std_x1, v.std_x2]) for v in self.models])
        self._half = np.array([np.concatenate([v.uniform_x1, v.uniform_x2]) for v in self.models])
        self._bias = np.array([np.concatenate([v.bias_x1, v.bias_x2]) for v in self.models])
        self._any_uniform = np.any(self._half != 0, axis=1)
        self._random = self._any_uniform | np.any(self._std != 0, axis=1)
        self._history = np.zeros((N, self._delay + 1, 12))  # ring buffer: slot k % (delay + 1) holds step k
        self._step = np.zeros(N, dtype=np.int64)
        self._next_s = np.zeros(N)
        self._held = np.zeros((N, 12))
        self._held_step = np.zeros(N, dtype=np.int64)
        self.noise = np.zeros((N, 12))
        self.measurement_age_s = np.zeros(N)
        self._out: Array | None = None

    def _offsets(self, ids: NDArray[np.intp]) -> Array:
        """New measurement offsets of the vehicles ``ids``, each from its own stream (normals, then uniforms)."""
        normal = np.zeros((len(ids), 12))
        uniform = np.zeros((len(ids), 12))
        for r, i in enumerate(ids.tolist()):
            if self._random[i]:
                g = self.rng(i)
                normal[r] = g.standard_normal(12)
                if self._any_uniform[i]:
                    uniform[r] = g.uniform(-1.0, 1.0, 12)
        return sensor_offset(self._std[ids], self._half[ids], self._bias[ids], normal, uniform)

    def _measure(self, obs: Array, ids: NDArray[np.intp]) -> None:
        """Measure the new observations of the vehicles ``ids`` into ``self._out``."""
        d, dt = self._delay, self.control_dt
        k = self._step[ids]
        self._history[ids, k % (d + 1)] = obs[ids][:, self._idx]
        take = np.asarray(measurement_due(k, d, dt, self._rate, self._next_s[ids]), dtype=bool)
        sel = ids[take]
        if len(sel):
            j = np.maximum(self._step[sel] - d, 0)  # the sensor delivers the state of step j (reset state if <= 0)
            offset = self._offsets(sel)
            self._held[sel] = self._history[sel, j % (d + 1)] + offset
            self.noise[sel] = offset
            self._held_step[sel] = j
            if self._rate is not None:
                self._next_s[sel] = next_sample_s(j, dt, self._rate)
        self.measurement_age_s[ids] = (k - self._held_step[ids]) * dt
        if len(ids) == len(self._step):  # every vehicle: whole-array copies (faster)
            self._out = np.array(obs, dtype=np.float64)
            self._out[:, self._idx] = self._held
        else:
            if self._out is None:
                self._out = np.array(obs, dtype=np.float64)
            rows = np.array(obs[ids], dtype=np.float64)
            rows[:, self._idx] = self._held[ids]
            self._out[ids] = rows
        self._step[ids] += 1

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        self._step[ids] = 0
        self._next_s[ids] = 0.0

    def on_observation(self, obs: Any, ids: NDArray[np.intp], stepped: bool) -> Array:
        self._measure(np.asarray(obs), np.arange(len(self._step)) if stepped else ids)
        return self._out.copy()

    def detail(self) -> dict[str, Array]:
        return {"noise": self.noise.copy(), "measurement_age_s": self.measurement_age_s.copy()}
