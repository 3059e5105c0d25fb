"""Sensor noise, bias, delay and update rate on the measured state of the observation."""

from __future__ import annotations

import math
from collections import deque
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike

from hexa_gym.disturbances.sensing import SensingModel
from hexa_gym.protocol import ObservationLayout, has_member, protocol_chain
from hexa_gym.validation import check_range
from hexa_gym.wrappers.base import Array, DisturbanceMixin, add_disturbance_info, check_env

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

    ``model`` or ``preset`` (at most one) sets every field and excludes the individual ones; otherwise the
    fields given (not None) replace those of ``SensingModel(std_x1=DEFAULT_STD_X1, std_x2=DEFAULT_STD_X2)``.
    """
    individual = {
        "std_x1": std_x1, "std_x2": std_x2, "bias_x1": bias_x1, "bias_x2": bias_x2,
        "uniform_x1": uniform_x1, "uniform_x2": uniform_x2, "delay_s": delay_s, "rate_hz": rate_hz,
    }  # fmt: skip
    given = sorted(k for k, v in individual.items() if v is not None)
    if model is not None and preset is not None:
        raise ValueError("give at most one of model and preset")
    if model is not None or preset is not None:
        which = "model" if model is not None else "preset"
        if given:
            raise ValueError(f"{which} sets every noise field; do not also pass {', '.join(given)}")
        if model is not None and not isinstance(model, SensingModel):
            raise TypeError(f"model must be a hexa_gym.disturbances.sensing.SensingModel, got {type(model).__name__}")
        return model if model is not None else SensingModel.preset(preset)
    values = {
        "std_x1": DEFAULT_STD_X1,
        "std_x2": DEFAULT_STD_X2,
        **{k: v for k, v in individual.items() if v is not None},
    }
    return SensingModel(**values)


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


def _declared(env: gym.Env, name: str) -> Any:
    """The attribute ``name`` of the first layer of the chain that statically has it, else None."""
    for layer in protocol_chain(env):
        if has_member(layer, name):
            return getattr(layer, name)
    return None


def _layout(env: gym.Env, x1_indices: Any, x2_indices: Any) -> ObservationLayout:
    shape = getattr(env.observation_space, "shape", None)
    if not isinstance(env.observation_space, gym.spaces.Box) or shape is None or len(shape) != 1:
        raise ValueError(
            f"SensorNoise needs a flat Box observation (shape (n,)), got {env.observation_space!r}; flatten it first "
            "(gymnasium.wrappers.FlattenObservation) and pass x1_indices and x2_indices"
        )
    if (x1_indices is None) != (x2_indices is None):
        raise ValueError(
            "give both x1_indices and x2_indices (or neither, for an env that declares observation_layout)"
        )
    if x1_indices is not None:
        return ObservationLayout.make(x1_indices, x2_indices, shape[0])
    declared, layer = None, None
    for layer in protocol_chain(env):
        if has_member(layer, "observation_layout"):
            declared = layer.observation_layout
            break
    if declared is not None and getattr(layer.observation_space, "shape", None) != shape:
        raise ValueError(
            f"{type(layer).__name__} declares observation_layout for observations of shape "
            f"{layer.observation_space.shape}, but a wrapper in between changed them to {shape}: pass x1_indices "
            "and x2_indices for the observation SensorNoise sees"
        )
    if declared is None:
        raise ValueError(
            "SensorNoise does not know where x1 = (position m, Euler angles rad) and x2 = (velocity m/s, Euler rates "
            f"rad/s) are in this observation of shape {shape}: pass x1_indices and x2_indices (slices or 6 indices "
            "each), or give the env an observation_layout attribute (hexa_gym.protocol.ObservationLayout)"
        )
    if not isinstance(declared, ObservationLayout):
        raise TypeError(f"the env's observation_layout must be a hexa_gym.protocol.ObservationLayout, got {declared!r}")
    return ObservationLayout.make(declared.x1, declared.x2, shape[0])


def _control_dt(env: gym.Env, control_dt: float | None) -> float | None:
    value = _declared(env, "control_dt") if control_dt is None else control_dt
    if value is None:
        return None
    return check_range("control_dt", value, 0.0, math.inf, "s", low_open=True, high_open=True)


class SensorNoise(DisturbanceMixin, gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Noise, bias, delay and a finite update rate on the measured x1 and x2 of the observation.

    Each measurement of x1 (position m, Euler angles rad) and x2 (velocity m/s, Euler rates
    rad/s) is the true value plus Gaussian noise (``std``) plus uniform noise on
    ``[-uniform, uniform]`` plus ``bias``, per channel; the other entries (the reference) are
    never touched. With ``rate_hz`` a new measurement is taken at the first control step at or
    after each multiple of ``1 / rate_hz`` s (counted from reset) and held until the next one;
    with ``delay_s`` the observation shows the measurement taken ``delay_s`` earlier (for the
    first ``delay_s`` after a reset it shows the reset measurement). A held measurement keeps
    its noise. The model follows RotorS's odometry plugin (see :mod:`hexa_gym.disturbances.sensing`).

    **Attitude noise is applied per Euler angle**: the noise is added to (phi, theta, psi)
    directly. RotorS applies it as a small body-frame rotation ``q * q(theta)``; near level
    flight the two agree to first order (the body rates equal the Euler rates there), and per
    angle the statistics of the observed angles are exactly the stated ones.

    The noise comes from this wrapper's own generator (:attr:`rng`), derived at
    ``reset(seed=...)`` from the seed and the wrapper's ``source`` name; the env's
    ``np_random`` is not touched. The wrapper needs no protocol member, only the layout.

    Parameters
    ----------
    env:
        An env with a flat Box observation holding x1 and x2.
    std_x1, std_x2:
        Gaussian noise standard deviations, scalar or shape (6,), units above (>= 0). Defaults:
        :data:`DEFAULT_STD_X1`, :data:`DEFAULT_STD_X2` (unless ``model`` or ``preset`` is given).
    bias_x1, bias_x2:
        Constant offsets added to every measurement, scalar or shape (6,), same units.
    uniform_x1, uniform_x2:
        Half-widths of additional uniform noise, scalar or shape (6,), same units (>= 0).
    delay_s:
        Measurement age in s (>= 0), a whole number of control steps.
    rate_hz:
        Measurement rate in Hz, at most the control rate; ``None`` (default): every step.
    model:
        A :class:`hexa_gym.disturbances.sensing.SensingModel` giving all of the above at once.
    preset:
        Name of a :meth:`SensingModel.preset <hexa_gym.disturbances.sensing.SensingModel.preset>`
        (``"ideal"``, ``"rotors"``, ``"mocap"``). ``model`` and ``preset`` exclude each other
        and the individual noise arguments.
    x1_indices, x2_indices:
        Where x1 and x2 are in the observation: slices or 6 indices each, (x, y, z, phi,
        theta, psi) and their rates. Default: the env's ``observation_layout`` (hexa_gym's
        envs declare the 30-float layout of :mod:`hexa_gym.task.observation`); an env without one
        must pass them.
    control_dt:
        Time between two ``step`` calls of the wrapped env, s, needed for ``delay_s`` and
        ``rate_hz``; default the ``control_dt`` attribute found along the chain (pass it if a
        wrapper in between repeats actions).
    source:
        Key of this wrapper in ``info["disturbance"]["sources"]`` (default ``"SensorNoise"``),
        where ``"noise"`` (12,) is the offset (noise + bias) of the measurement shown, in the
        x1, x2 order, and ``"measurement_age_s"`` how old that measurement is.

    Example
    -------
    >>> import gymnasium as gym, hexa_gym
    >>> from hexa_gym.wrappers import SensorNoise
    >>> env = SensorNoise(gym.make("TiltedHexarotor-v0"), std_x1=0.005, std_x2=0.02, bias_x1=(0, 0, 0.01, 0, 0, 0))
    >>> obs, info = env.reset(seed=0)
    >>> env = SensorNoise(gym.make("TiltedHexarotor-v0"), preset="rotors")      # RotorS odometry
    >>> env.model.rate_hz, env.model.delay_s
    (100.0, 0.0)
    """

    requires: tuple[str, ...] = ()

    def __init__(
        self,
        env: gym.Env,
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
        model: SensingModel | None = None,
        preset: str | None = None,
        x1_indices: Any = None,
        x2_indices: Any = None,
        control_dt: float | None = None,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, std_x1=std_x1, std_x2=std_x2, bias_x1=bias_x1, bias_x2=bias_x2, source=source,
            uniform_x1=uniform_x1, uniform_x2=uniform_x2, delay_s=delay_s, rate_hz=rate_hz, model=model,
            preset=preset, x1_indices=x1_indices, x2_indices=x2_indices, control_dt=control_dt,
        )  # fmt: skip
        check_env(env, "SensorNoise")
        gym.ObservationWrapper.__init__(self, env)
        self._init_disturbance(env, source)
        self.model = make_sensing_model(
            std_x1, std_x2, bias_x1, bias_x2, uniform_x1, uniform_x2, delay_s, rate_hz, model, preset
        )
        self.layout = _layout(env, x1_indices, x2_indices)
        m = self.model
        self.control_dt = _control_dt(env, control_dt)
        if self.control_dt is None and (m.delay_s > 0.0 or m.rate_hz is not None):
            raise ValueError(
                "SensorNoise with delay_s or rate_hz needs the control step: pass control_dt (s) or use an env "
                "with a control_dt attribute"
            )
        self._delay = 0
        if self.control_dt is not None:
            m.check_rate(self.control_dt)
            self._delay = m.delay_steps(self.control_dt)
        idx = self.layout.indices
        contiguous = bool(np.all(np.diff(idx) == 1))
        self._idx: Any = slice(int(idx[0]), int(idx[0]) + 12) if contiguous else idx  # a slice is faster
        self._std = np.concatenate([m.std_x1, m.std_x2])
        self._half = np.concatenate([m.uniform_x1, m.uniform_x2])
        self._bias = np.concatenate([m.bias_x1, m.bias_x2])
        self._any_uniform = bool(np.any(self._half))
        self._history: deque[Array] = deque(maxlen=self._delay + 1)
        self._held: Array = np.zeros(12)
        self._held_offset: Array = np.zeros(12)
        self._held_step = 0
        self._next_sample_s = 0.0
        self._step = 0
        self._last = np.zeros(12)
        self._age_s = 0.0

    # ------------------------------------------------------------------ measurement
    def _sample(self, clean: Array) -> None:
        """Take a new measurement of the (already delayed) clean x1, x2."""
        rng = self.rng
        normal = rng.standard_normal(12)
        uniform = rng.uniform(-1.0, 1.0, 12) if self._any_uniform else None
        offset = sensor_offset(self._std, self._half, self._bias, normal, uniform)
        self._held = clean + offset
        self._held_offset = offset

    def _measure(self, observation: Any) -> Any:
        obs = np.asarray(observation)
        self._history.append(obs[self._idx].astype(np.float64))
        # The sensor now delivers the state of step j = k - delay (the reset state while j <= 0),
        # which is history[0]; a new measurement is taken when j reaches the next sample time.
        j = self._step - self._delay
        dt = self.control_dt or 0.0
        if measurement_due(self._step, self._delay, dt, self.model.rate_hz, self._next_sample_s):
            self._sample(self._history[0])
            self._held_step = max(j, 0)
            self._schedule(self._held_step)
        self._last = self._held_offset
        self._age_s = (self._step - self._held_step) * dt
        out = np.array(obs, dtype=np.float64, copy=True)
        out[self._idx] = self._held
        return out.astype(obs.dtype, copy=False)

    def _schedule(self, step: int) -> None:
        """After a measurement at ``step``, the time of the next one, s."""
        if self.model.rate_hz is None or self.control_dt is None:
            return
        self._next_sample_s = next_sample_s(step, self.control_dt, self.model.rate_hz)

    def observation(self, observation: Any) -> Any:
        """The observation with x1, x2 replaced by the current measurement (see the class doc)."""
        out = self._measure(observation)
        self._step += 1
        return out

    def _info(self, info: dict[str, Any]) -> dict[str, Any]:
        return add_disturbance_info(info, self.source, noise=self._last.copy(), measurement_age_s=self._age_s)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        self._seed_stream(seed)
        self._history.clear()
        self._step = 0
        self._next_sample_s = 0.0
        return self.observation(obs), self._info(info)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self.observation(obs), reward, terminated, truncated, self._info(info)
