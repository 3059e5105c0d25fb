"""What a state sensor delivers: noise, bias, delay and update rate (pure numpy, no engine).

A :class:`SensingModel` describes an odometry sensor on the paper's state x1 = (p, eta) and
x2 = (p_dot, eta_dot) (position m, Z-Y-X Euler angles rad, velocity m/s, Euler rates rad/s):

* per channel, a Gaussian noise of standard deviation ``std`` plus a uniform noise on
  ``[-half_width, half_width]`` plus a constant ``bias``: the same three terms as RotorS's
  odometry plugin (``noiseNormal*``, ``noiseUniform*``; RotorS has no bias);
* ``delay_s``: the measurement the controller gets is that old;
* ``rate_hz``: a new measurement every ``1 / rate_hz`` s, held in between (``None``: one every
  control step).

:class:`hexa_gym.wrappers.SensorNoise` applies a model to an env; the controller tuning rules
(observer bandwidth for a noise level) read :meth:`SensingModel.variance_x1` and
:meth:`SensingModel.variance_x2`. The presets (:meth:`SensingModel.preset`) each cite their source.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

_UNITS = {"x1": "m, rad", "x2": "m/s, rad/s"}
MAX_LEVEL = 1e6
"""Largest std, half-width or |bias| accepted per channel (a sanity bound: keeps every
measurement finite, also in a float32 observation)."""


def _channels(name: str, value: ArrayLike, nonnegative: bool) -> Array:
    """``value`` as a read-only float array of shape (6,) (a scalar is broadcast), else ``ValueError``."""
    unit = _UNITS[name[-2:]]
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):
        raw = np.asarray(None)
    if raw.dtype.kind not in "iuf":
        raise ValueError(f"{name} must be a number or 6 numbers ({unit}), got {value!r}")
    v = raw.astype(float)
    if v.ndim == 0:
        v = np.full(6, float(v))
    if v.shape != (6,):
        raise ValueError(f"{name} must be a scalar or have shape (6,) ({unit}), got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite ({unit}), got {v.tolist()}")
    if nonnegative and np.any(v < 0.0):
        raise ValueError(f"{name} must be in [0, inf) ({unit}), got {v.tolist()}")
    if np.any(np.abs(v) > MAX_LEVEL):
        raise ValueError(f"{name} must be within [-{MAX_LEVEL:g}, {MAX_LEVEL:g}] ({unit}), got {v.tolist()}")
    v.setflags(write=False)
    return v


MAX_DELAY_S = 10.0
"""Longest accepted measurement delay, s (a sanity bound)."""


def _real(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    try:
        return float(value)
    except OverflowError:
        raise ValueError(f"{name} is too large, got {value!r}") from None


def _control_dt(value: Any) -> float:
    """``value`` as a control period in (0, inf) s, else ``ValueError`` naming ``control_dt``."""
    dt = _real("control_dt", value)
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"control_dt must be a finite number of seconds > 0, got {value!r}")
    return dt


@dataclass(frozen=True, eq=False)
class SensingModel:
    """A state sensor: Gaussian + uniform noise, bias, delay and update rate.

    Attributes
    ----------
    std_x1, std_x2:
        Gaussian standard deviations, shape (6,): x1 = (position m, Euler angles rad), x2 =
        (velocity m/s, Euler rates rad/s). A scalar is broadcast to all six channels. >= 0.
    uniform_x1, uniform_x2:
        Half-widths of an additional uniform noise on ``[-h, h]``, same units, >= 0.
    bias_x1, bias_x2:
        Constant offsets added to every measurement, same units (any sign).
    delay_s:
        Age of the measurement the controller gets, s, in [0, 10]. A wrapper applying the model
        needs it to be a whole number of control steps.
    rate_hz:
        Measurement rate in Hz (> 0): a new measurement every ``1 / rate_hz`` s, held in
        between. ``None``: a new measurement every control step.

    The noise of a measurement is drawn once, when the measurement is taken; a held
    measurement keeps its noise.

    Example
    -------
    >>> from hexa_gym.disturbances.sensing import SensingModel
    >>> m = SensingModel.preset("rotors")
    >>> float(m.std_x1[0])             # position std, m
    0.01
    >>> m.variance_x1[:3].tolist()      # std^2 + h^2 / 3 per channel, m^2
    [0.0001, 0.0001, 0.0001]
    >>> float(SensingModel(std_x1=0.002, uniform_x1=0.003, rate_hz=100.0).variance_x1[0])  # 4e-6 + 9e-6 / 3
    7e-06
    """

    std_x1: Array = field(default=0.0)  # type: ignore[assignment]
    std_x2: Array = field(default=0.0)  # type: ignore[assignment]
    uniform_x1: Array = field(default=0.0)  # type: ignore[assignment]
    uniform_x2: Array = field(default=0.0)  # type: ignore[assignment]
    bias_x1: Array = field(default=0.0)  # type: ignore[assignment]
    bias_x2: Array = field(default=0.0)  # type: ignore[assignment]
    delay_s: float = 0.0
    rate_hz: float | None = None

    def __post_init__(self) -> None:
        for f in fields(self)[:6]:
            object.__setattr__(self, f.name, _channels(f.name, getattr(self, f.name), not f.name.startswith("bias")))
        d = _real("delay_s", self.delay_s)
        if not (math.isfinite(d) and 0.0 <= d <= MAX_DELAY_S):
            raise ValueError(f"delay_s must be in [0, {MAX_DELAY_S:g}] s, got {self.delay_s!r}")
        object.__setattr__(self, "delay_s", d)
        if self.rate_hz is not None:
            r = _real("rate_hz", self.rate_hz)
            if not (math.isfinite(r) and r > 0.0):
                raise ValueError(f"rate_hz must be in (0, inf) Hz or None (every control step), got {self.rate_hz!r}")
            object.__setattr__(self, "rate_hz", r)

    # ------------------------------------------------------------------ derived figures
    @property
    def variance_x1(self) -> Array:
        """Total noise variance of x1 per channel, ``std^2 + half_width^2 / 3``, (m^2, rad^2), shape (6,)."""
        return self.std_x1**2 + self.uniform_x1**2 / 3.0

    @property
    def variance_x2(self) -> Array:
        """Total noise variance of x2 per channel, ((m/s)^2, (rad/s)^2), shape (6,)."""
        return self.std_x2**2 + self.uniform_x2**2 / 3.0

    @property
    def variance(self) -> Array:
        """``variance_x1`` and ``variance_x2`` side by side, shape (12,)."""
        return np.concatenate([self.variance_x1, self.variance_x2])

    @property
    def total_std(self) -> Array:
        """Square root of :attr:`variance`, shape (12,), in the units of x1 then x2."""
        return np.sqrt(self.variance)

    @property
    def is_ideal(self) -> bool:
        """True when the model changes nothing (no noise, no bias, no delay, every step)."""
        zero = all(not np.any(getattr(self, f.name)) for f in fields(self)[:6])
        return zero and self.delay_s == 0.0 and self.rate_hz is None

    def delay_steps(self, control_dt: float) -> int:
        """``delay_s`` as a whole number (>= 0) of control steps of ``control_dt`` s, else ``ValueError``.

        ``control_dt`` must be a finite number > 0 (s); a NumPy scalar is accepted.
        """
        dt = _control_dt(control_dt)
        n = self.delay_s / dt
        k = round(n)
        if abs(n - k) > 1e-6 * max(1.0, n):
            raise ValueError(
                f"delay_s must be a whole number of control steps of {dt:g} s, got {self.delay_s:g} s "
                f"({n:.4g} steps); e.g. {k * dt:g} s"
            )
        return int(k)

    def check_rate(self, control_dt: float) -> None:
        """Raise ``ValueError`` if ``rate_hz`` is above the control rate ``1 / control_dt`` (``control_dt`` > 0 s)."""
        dt = _control_dt(control_dt)
        if self.rate_hz is not None and self.rate_hz > (1.0 + 1e-9) / dt:
            raise ValueError(
                f"rate_hz must be at most the control rate {1.0 / dt:g} Hz (one measurement per control "
                f"step; None means every step), got {self.rate_hz:g} Hz"
            )

    def replace(self, **changes: Any) -> SensingModel:
        """A copy with some fields changed (validated again)."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        unknown = set(changes) - set(values)
        if unknown:
            raise ValueError(f"unknown SensingModel field(s) {sorted(unknown)}; fields are {sorted(values)}")
        values.update(changes)
        return SensingModel(**values)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SensingModel):
            return NotImplemented
        return all(np.array_equal(getattr(self, f.name), getattr(other, f.name)) for f in fields(self))

    def __hash__(self) -> int:
        return hash(tuple(tuple(np.atleast_1d(getattr(self, f.name)).tolist()) for f in fields(self)[:6]))

    def __repr__(self) -> str:
        parts = []
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray):
                parts.append(f"{f.name}={v.tolist()}")
            else:
                parts.append(f"{f.name}={v!r}")
        return f"SensingModel({', '.join(parts)})"

    # ------------------------------------------------------------------ presets
    @classmethod
    def preset(cls, name: str) -> SensingModel:
        """The named preset: one of :data:`PRESETS` (``"ideal"``, ``"rotors"``, ``"mocap"``).

        See :func:`ideal`, :func:`rotors` and :func:`mocap` for their figures and sources.
        """
        if not isinstance(name, str) or name not in PRESETS:
            raise ValueError(f"preset must be one of {sorted(PRESETS)}, got {name!r}")
        return PRESETS[name]()


def ideal() -> SensingModel:
    """Perfect sensing: the true state, every control step, no delay."""
    return SensingModel()


ROTORS_GAZEBO_STEP_S = 0.01
"""Gazebo step of RotorS's ``basic.world`` (``max_step_size`` 0.01 s, ``real_time_update_rate`` 100), s."""


def rotors() -> SensingModel:
    """RotorS odometry-like sensing: 1 cm, 0.017 rad, 0.01 m/s, 0.01 rad/s std, 100 Hz, no delay.

    Source: ethz-asl/rotors_simulator (the Gazebo simulator the paper flew in).

    * Noise: ``rotors_description/urdf/mav_generic_odometry_sensor.gazebo`` with
      ``odometry_noise`` on (the sensor of ``mav_hovering_example.launch``):
      ``noise_normal_position="0.01 0.01 0.01"`` (m), ``noise_normal_quaternion="0.017 0.017
      0.017"`` (rad: ``gazebo_odometry_plugin.cpp`` turns it into a small rotation),
      ``noise_normal_linear_velocity="0.01 0.01 0.01"`` (m/s), all ``noise_uniform_*`` zero.
      That file sets the angular-velocity noise to 0; the 0.01 rad/s here is the value of the
      RotorS-based Bebop models (e.g. BebopS), applied to the Euler rates.
    * Delay and rate: the same file sets ``measurement_delay="0"`` and
      ``measurement_divisor="1"`` (Gazebo iterations; also the plugin's defaults
      ``kDefaultMeasurementDelay = 0``, ``kDefaultMeasurementDivisor = 1``): one measurement per
      Gazebo step and no delay. The hovering example runs ``basic.world``, whose step is
      0.01 s (``ROTORS_GAZEBO_STEP_S``), so odometry arrives at 100 Hz: ``rate_hz = 100``,
      ``delay_s = 0``. (RotorS's pose-sensor examples, ``firefly_generic_pose_sensor.gazebo``,
      use ``measurement_divisor="10"`` and ``measurement_delay="10"``; build that with
      :meth:`SensingModel.replace` if wanted.)
    """
    return SensingModel(
        std_x1=(0.01, 0.01, 0.01, 0.017, 0.017, 0.017),
        std_x2=(0.01, 0.01, 0.01, 0.01, 0.01, 0.01),
        delay_s=0.0,
        rate_hz=1.0 / ROTORS_GAZEBO_STEP_S,
    )


def mocap() -> SensingModel:
    """Motion-capture-like sensing: 0.5 mm, 0.1 deg, 100 Hz, 8 ms latency (typical figures).

    These are typical figures of indoor optical motion capture (Vicon, OptiTrack) as used in
    multirotor labs, not a vendor specification:

    * position: sub-millimetre jitter of a tracked rigid body, here 0.5 mm std per axis;
    * attitude: about 0.1 deg = 0.0017 rad std per Euler angle;
    * rate: 100 Hz streaming (common settings are 100-360 Hz);
    * latency: 8 ms camera-to-controller (a few ms of processing plus network; typical
      end-to-end figures are 3-15 ms). 8 ms is two control steps at 250 Hz.
    * velocity and Euler rates: mocap measures pose only; these are derived by filtered
      differentiation, whose noise depends on the filter. 0.01 m/s and 0.01 rad/s are
      representative of a filtered estimate at 100 Hz (a raw difference of 0.5 mm noise at
      100 Hz would give sqrt(2) * 0.0005 * 100 = 0.07 m/s).
    """
    return SensingModel(
        std_x1=(0.0005, 0.0005, 0.0005, 0.0017, 0.0017, 0.0017),
        std_x2=(0.01, 0.01, 0.01, 0.01, 0.01, 0.01),
        delay_s=0.008,
        rate_hz=100.0,
    )


PRESETS: dict[str, Callable[[], SensingModel]] = {"ideal": ideal, "rotors": rotors, "mocap": mocap}
"""Preset name -> function returning the :class:`SensingModel` (each function's docstring gives its source)."""
