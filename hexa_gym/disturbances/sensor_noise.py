"""Sensor noise, bias, delay and update rate on the measured x1, x2: the ``SensorNoise`` observation transform.

The sensing model (noise levels, delay, rate) is :class:`~hexa_gym.disturbances.sensing.SensingModel`;
:func:`make_sensing_model` builds it from the wrappers' arguments, and :class:`SensorNoiseModel` adds the
control step and turns it into an observation transform for one vehicle or n: ``init(rng, n)`` and
``observe(state, x, ids)``, which measures the new true x1, x2 of the vehicles ``ids``. The single-env
``SensorNoise`` runs it with n = 1 and its vector twin with n; vehicle ``i`` draws from ``rng(i)`` (12
standard normals, then 12 uniforms on [-1, 1] when the model has uniform noise, per measurement; a model
without random noise draws nothing).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hexa_gym.disturbances.base import Array, set_fields
from hexa_gym.disturbances.sensing import SensingModel
from hexa_gym.disturbances.wind import StreamNormals, VehicleNormals
from hexa_gym.validation import check_range

DEFAULT_STD_X1 = (0.01, 0.01, 0.01, 0.005, 0.005, 0.005)
"""Default noise std of x1 = (position m, Euler angles rad)."""
DEFAULT_STD_X2 = (0.05, 0.05, 0.05, 0.02, 0.02, 0.02)
"""Default noise std of x2 = (velocity m/s, Euler rates rad/s)."""


def make_sensing_model(
    std_x1: Any = None, std_x2: Any = None, bias_x1: Any = None, bias_x2: Any = None,
    uniform_x1: Any = None, uniform_x2: Any = None, delay_s: Any = None, rate_hz: Any = None,
    model: Any = None, preset: Any = None,
) -> SensingModel:  # fmt: skip
    """The :class:`SensingModel` that :class:`SensorNoise`'s arguments describe.

    ``model`` or ``preset`` (at most one) gives the starting model, and the individual fields given (not None)
    override its fields: ``preset="rotors", delay_s=0.02, rate_hz=50`` is the RotorS noise behind a 20 ms,
    50 Hz sensor. Without either, the starting model is ``SensingModel(std_x1=DEFAULT_STD_X1,
    std_x2=DEFAULT_STD_X2)``.
    """
    individual = {
        "std_x1": std_x1, "std_x2": std_x2, "bias_x1": bias_x1, "bias_x2": bias_x2,
        "uniform_x1": uniform_x1, "uniform_x2": uniform_x2, "delay_s": delay_s, "rate_hz": rate_hz,
    }  # fmt: skip
    given = {k: v for k, v in individual.items() if v is not None}
    if model is not None and preset is not None:
        raise ValueError("give at most one of model and preset")
    if model is not None and not isinstance(model, SensingModel):
        raise TypeError(f"model must be a hexa_gym.disturbances.sensing.SensingModel, got {type(model).__name__}")
    if model is None and preset is None:
        return SensingModel(**{"std_x1": DEFAULT_STD_X1, "std_x2": DEFAULT_STD_X2, **given})
    base = model if model is not None else SensingModel.preset(preset)
    return dataclasses.replace(base, **given) if given else base


def sensor_offset(std: Array, half_width: Array, bias: Array, normal: Array, uniform: Array | None = None) -> Array:
    """Offset of a measurement from the truth: ``bias + std * normal (+ half_width * uniform)``, per channel.

    ``normal``: standard normal draws, ``uniform``: draws on [-1, 1] (None: no uniform noise); any shapes that
    broadcast, e.g. (12,) for one measurement of x1, x2 or (N, 12) for N vehicles. Units those of x1, x2.
    """
    offset = bias + std * normal
    if uniform is not None:
        offset += half_width * uniform
    return offset


def measurement_due(step: Any, delay_steps: int, control_dt: float, rate_hz: float | None, next_sample_s: Any) -> Any:
    """Whether a new measurement is taken at control step ``step`` (counted from reset).

    Always at step 0 (the reset measurement); later, once the delayed sample index ``j = step - delay_steps``
    is > 0 and its time ``j * control_dt`` has reached ``next_sample_s`` (every step when ``rate_hz`` is None).
    Scalars give a bool, arrays (one entry per vehicle) a bool array.
    """
    j = step - delay_steps
    due = rate_hz is None or j * control_dt >= next_sample_s - 1e-9 * control_dt
    return (step == 0) | ((j > 0) & due)


def next_sample_s(step: Any, control_dt: float, rate_hz: float) -> Any:
    """After a measurement at control step ``step``, the time in s of the next one: the next multiple of
    ``1 / rate_hz`` after ``step * control_dt``. Scalar or array (per vehicle)."""
    period = 1.0 / rate_hz
    t = step * control_dt
    if np.ndim(t) == 0:
        return (math.floor(t / period + 1e-9) + 1) * period
    return (np.floor(t / period + 1e-9) + 1.0) * period


_ONE = np.zeros(1, dtype=np.intp)
_ONE.flags.writeable = False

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


@dataclass
class SensorState:
    """The sensor of n vehicles: a ring buffer of the last ``delay + 1`` true x1, x2 (slot ``k % (delay + 1)``
    holds step k), the steps since reset, the next sample time (s), the held measurement, its step, offset and
    age (s), and the vehicles' generators (``rng(i)``)."""

    history: Array
    step: NDArray[np.int64]
    next_s: Array
    held: Array
    held_step: NDArray[np.int64]
    noise: Array
    age_s: Array
    rng: Callable[[int], np.random.Generator]
    normals: VehicleNormals | None = None
    """The block reader of the vehicles' normals (n > 1 vehicles whose models have no uniform noise), else None."""
    offsets_one: StreamNormals | None = None
    """One vehicle whose model has random noise but no uniform noise: its offsets, a block of rows at a time."""


@dataclass(frozen=True)
class SensorNoiseModel:
    """The sensing model(s) of n vehicles with the control step ``control_dt`` (s; needed for a delay or a
    rate). ``models``: one :class:`SensingModel` per vehicle (all with the same ``delay_s`` and ``rate_hz``)."""

    models: tuple[SensingModel, ...]
    control_dt: float | None = None
    delay: int = field(init=False)
    std: Array = field(init=False, repr=False, compare=False)
    half: Array = field(init=False, repr=False, compare=False)
    bias: Array = field(init=False, repr=False, compare=False)
    draws: tuple[NDArray[np.bool_], NDArray[np.bool_]] = field(init=False, repr=False, compare=False)
    """Per model: whether it has random noise, and uniform noise (what a measurement draws), bool arrays."""
    every_step: bool = field(init=False, repr=False, compare=False)
    """No delay and no rate: every step is a new measurement of the current state."""

    def __post_init__(self) -> None:
        models = tuple(self.models)
        first = models[0]
        if any(m.delay_s != first.delay_s or m.rate_hz != first.rate_hz for m in models):
            raise ValueError("every vehicle's SensingModel must have the same delay_s and rate_hz")
        dt = self.control_dt
        if dt is not None:
            dt = check_range("control_dt", dt, 0.0, math.inf, "s", low_open=True, high_open=True)
        elif first.delay_s > 0.0 or first.rate_hz is not None:
            raise ValueError(
                "SensorNoise with delay_s or rate_hz needs the control step: pass control_dt (s) or use an env "
                "with a control_dt attribute"
            )
        delay = 0
        if dt is not None:
            first.check_rate(dt)
            delay = first.delay_steps(dt)
        set_fields(
            self, models=models, control_dt=dt, delay=delay,
            std=np.array([np.concatenate([m.std_x1, m.std_x2]) for m in models]),
            half=np.array([np.concatenate([m.uniform_x1, m.uniform_x2]) for m in models]),
            bias=np.array([np.concatenate([m.bias_x1, m.bias_x2]) for m in models]),
        )  # fmt: skip
        with_uniform = [bool(np.any(h)) for h in self.half]
        random = [u or bool(np.any(sd)) for u, sd in zip(with_uniform, self.std)]
        set_fields(
            self, draws=(np.array(random), np.array(with_uniform)), every_step=delay == 0 and first.rate_hz is None
        )

    @property
    def rate_hz(self) -> float | None:
        """Measurement rate, Hz (None: every step)."""
        return self.models[0].rate_hz

    def init(self, rng: Callable[[int], np.random.Generator], n: int) -> SensorState:
        """The state of n fresh sensors (nothing measured yet: the first ``observe`` after a reset measures)."""
        # n vehicles with normal noise only: the normals are read in blocks from each vehicle's stream (the same
        # values, call after call, without a Python call per vehicle and step)
        blocks = VehicleNormals(n, 12) if n > 1 and not any(self.draws[1]) else None
        # one vehicle (observe_one) likewise, its offsets made a block at a time (bias + std * normal, elementwise)
        offsets_one = None
        if n == 1 and self.every_step and self.draws[0][0] and not self.draws[1][0]:
            offsets_one = StreamNormals(12, lambda z: sensor_offset(self.std[0], self.half[0], self.bias[0], z))
        return SensorState(
            np.zeros((n, self.delay + 1, 12)), np.zeros(n, dtype=np.int64), np.zeros(n), np.zeros((n, 12)),
            np.zeros(n, dtype=np.int64), np.zeros((n, 12)), np.zeros(n), rng, blocks, offsets_one,
        )  # fmt: skip

    def reset(self, state: SensorState, ids: NDArray[np.intp]) -> None:
        """The vehicles ``ids`` were reset: their next ``observe`` is step 0 (the reset measurement)."""
        state.step[ids] = 0
        state.next_s[ids] = 0.0

    def offsets(self, state: SensorState, ids: NDArray[np.intp]) -> Array:
        """New measurement offsets of the vehicles ``ids`` (noise + bias), each from its own stream."""
        k = 0 if len(self.models) == 1 else ids
        std, half = self.std[k], self.half[k]
        normal = np.zeros((len(ids), 12))
        uniform = None
        random, with_uniform = self.draws
        if state.normals is not None:  # no uniform noise: the normals of the vehicles with random noise, in blocks
            drawn = random[k]  # per vehicle, or the one model's flag
            if drawn.all():
                normal = state.normals.take(ids, state.rng)
            elif drawn.any():
                normal[drawn] = state.normals.take(ids[drawn], state.rng)
            return sensor_offset(std, half, self.bias[k], normal, None)
        for r, i in enumerate(ids.tolist()):
            m = 0 if len(random) == 1 else i
            if random[m]:
                g = state.rng(i)
                normal[r] = g.standard_normal(12)
                if with_uniform[m]:
                    if uniform is None:
                        uniform = np.zeros((len(ids), 12))
                    uniform[r] = g.uniform(-1.0, 1.0, 12)
        return sensor_offset(std, half, self.bias[k], normal, uniform)

    def observe_one(self, state: SensorState, x: Array) -> tuple[Array, Array, float]:
        """:meth:`observe` for a state of one vehicle: the new true x1, x2 ``x`` (12,) -> ``(shown, offset,
        age_s)``. Without a delay or a rate every step is a new measurement of ``x``, taken here without the batch
        indexing (the state is not written: nothing reads it back); otherwise the one-vehicle batch is observed."""
        if self.every_step:
            blocks = state.offsets_one
            offset = self._offset_one(state.rng(0)) if blocks is None else blocks.take(state.rng(0))
            return x + offset, offset, 0.0
        self.observe(state, x[None], _ONE)
        return state.held[0].copy(), state.noise[0].copy(), float(state.age_s[0])

    def _offset_one(self, rng: np.random.Generator) -> Array:
        """:meth:`offsets` of the only vehicle of a one-vehicle model, (12,): the same draws from ``rng``."""
        random, with_uniform = self.draws
        if not random[0]:
            return self.bias[0].copy()
        normal = rng.standard_normal(12)
        return sensor_offset(
            self.std[0], self.half[0], self.bias[0], normal, rng.uniform(-1.0, 1.0, 12) if with_uniform[0] else None
        )

    def observe(self, state: SensorState, x: Array, ids: NDArray[np.intp]) -> None:
        """Measure the new true x1, x2 ``x`` (len(ids), 12) of the vehicles ``ids``; ``state.held[ids]`` is then
        what they show, ``state.noise[ids]`` its offset and ``state.age_s[ids]`` its age in s."""
        d, dt = self.delay, self.control_dt or 0.0
        if d == 0 and self.rate_hz is None:  # a new measurement of the current state at every step
            rows = slice(None) if len(ids) == len(state.step) else ids  # all vehicles: plain slices (faster)
            offset = self.offsets(state, ids)
            state.held[rows] = x + offset
            state.noise[rows] = offset
            state.age_s[rows] = 0.0
            state.step[rows] += 1
            return
        k = state.step[ids]
        if d:
            state.history[ids, k % (d + 1)] = x
        else:
            state.history[ids, 0] = x
        take = np.asarray(measurement_due(k, d, dt, self.rate_hz, state.next_s[ids]), dtype=bool)
        sel = ids if take.all() else ids[take]
        if len(sel):
            j = np.maximum(state.step[sel] - d, 0)  # the sensor delivers the state of step j (reset state if <= 0)
            offset = self.offsets(state, sel)
            state.held[sel] = (state.history[sel, j % (d + 1)] if d else state.history[sel, 0]) + offset
            state.noise[sel] = offset
            state.held_step[sel] = j
            if self.rate_hz is not None:
                state.next_s[sel] = next_sample_s(j, dt, self.rate_hz)
        state.age_s[ids] = (k - state.held_step[ids]) * dt
        state.step[ids] += 1
