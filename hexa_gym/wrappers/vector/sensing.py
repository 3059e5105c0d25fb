"""Sensor noise, bias, delay and update rate per vehicle: the batched :class:`~hexa_gym.wrappers.SensorNoise`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import VectorEnv
from numpy.typing import ArrayLike, NDArray

from hexa_gym.disturbances.sensing import SensingModel
from hexa_gym.disturbances.sensor_noise import SensorNoiseModel, vehicle_models
from hexa_gym.protocol import ObservationLayout, declared, has_member, protocol_chain
from hexa_gym.wrappers.vector.base import Array, VectorDisturbance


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
        self.sensor = SensorNoiseModel(
            tuple(self.models), declared(self.env, "control_dt") if control_dt is None else control_dt
        )
        if self.sensor.control_dt is None:
            raise ValueError(
                "VectorSensorNoise needs the control step: pass control_dt (s) or use an env with a control_dt "
                "attribute"
            )
        self.control_dt = self.sensor.control_dt
        idx = self.layout.indices
        self._idx: Any = slice(int(idx[0]), int(idx[0]) + 12) if bool(np.all(np.diff(idx) == 1)) else idx
        self._state = self.sensor.init(self.rng, N)
        self._out: Array | None = None

    @property
    def noise(self) -> Array:
        """The offset (noise + bias) of the measurement each vehicle shows, (N, 12)."""
        return self._state.noise

    @property
    def measurement_age_s(self) -> Array:
        """The age of the measurement each vehicle shows, s, (N,)."""
        return self._state.age_s

    def _measure(self, obs: Array, ids: NDArray[np.intp]) -> None:
        """Measure the new observations of the vehicles ``ids`` into ``self._out``."""
        self.sensor.observe(self._state, obs[ids][:, self._idx], ids)
        held = self._state.held
        if len(ids) == len(held):  # every vehicle: whole-array copies (faster)
            self._out = np.array(obs, dtype=np.float64)
            self._out[:, self._idx] = held
        else:
            if self._out is None:
                self._out = np.array(obs, dtype=np.float64)
            rows = np.array(obs[ids], dtype=np.float64)
            rows[:, self._idx] = held[ids]
            self._out[ids] = rows

    def _seed_streams(self, seed: int | list[int | None] | None, ids: NDArray[np.intp]) -> NDArray[np.intp]:
        reseeded = super()._seed_streams(seed, ids)
        if self._state.normals is not None:
            self._state.normals.discard(reseeded)  # rows drawn from the old streams
        return reseeded

    def on_reset(self, ids: NDArray[np.intp]) -> None:
        self.sensor.reset(self._state, ids)

    def on_observation(self, obs: Any, ids: NDArray[np.intp], stepped: bool) -> Array:
        self._measure(np.asarray(obs), np.arange(len(self.pending)) if stepped else ids)
        return self._out.copy()

    def detail(self) -> dict[str, Array]:
        return {"noise": self._state.noise.copy(), "measurement_age_s": self._state.age_s.copy()}
