"""The engine-free settings of ``TiltedHexarotor-v0``: its constructor arguments, validated, for both engines.

:class:`EnvSettings` checks the rates, modes, limits, noise and reward weights the env is built with and derives
the time steps; :func:`nominal_params` checks the airframe and builds its wrench allocator; :func:`episode_steps`
is the truncation length. The PyBullet env and the vector engine call the same functions, so a bad value raises
the same ``ValueError`` / ``TypeError``, naming the argument, in both. :func:`display_available` tells whether
PyBullet's GUI can open here (``render_mode="human"``).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math
import os
import sys
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hexa_gym.model.allocation import Allocator
from hexa_gym.model.params import DEFAULT_CONTROL_HZ, DEFAULT_PHYSICS_HZ, HexarotorParams
from hexa_gym.task.reward import RewardWeights
from hexa_gym.validation import integer, real, real_array

MAX_PHYSICS_HZ = 10_000
"""Highest physics rate in Hz (0.1 ms steps, 125 per motor time constant; above it a step gets slow)."""

ACTION_MODES = ("speeds", "wrench")
RENDER_MODES = ("human", "rgb_array")
DEFAULT_BOUNDS = ((-10.0, 10.0), (-10.0, 10.0), (-1.0, 20.0))

CLOSED = "env is closed: make a new one (close() released its engine)"
"""The message of the ``RuntimeError`` that both engines raise when used after ``close()``."""


def nominal_params(params: Any) -> tuple[HexarotorParams, Allocator]:
    """``(params, its Allocator)``; None gives the default airframe. ``TypeError`` / ``ValueError`` name ``params``."""
    if params is None:
        params = HexarotorParams()
    if not isinstance(params, HexarotorParams):
        raise TypeError(f"params must be a HexarotorParams, got {type(params).__name__}")
    try:
        return params, Allocator(params)
    except ValueError as exc:
        raise ValueError(f"params give no usable wrench allocation (arm_length, alpha_deg): {exc}") from None


def episode_steps(duration_s: float, control_hz: int) -> float:
    """Control steps of an episode of ``duration_s`` (checked, > 0): at least 1; inf beyond 2**62 (never truncates)."""
    steps = duration_s * control_hz
    return max(1, round(steps)) if steps < 2.0**62 else math.inf


def display_available() -> bool:
    """Whether PyBullet's GUI can open a window here.

    On Linux the GUI needs an X display: without one, PyBullet's connect ends the whole process instead
    of raising. ``DISPLAY`` must be set and, where libX11 is found, ``XOpenDisplay`` must succeed.
    Other platforms always have a window system.
    """
    if not sys.platform.startswith("linux"):
        return True
    if not os.environ.get("DISPLAY"):
        return False
    lib = ctypes.util.find_library("X11")
    if lib is None:
        return True  # cannot probe: trust DISPLAY
    x11 = ctypes.CDLL(lib)
    x11.XOpenDisplay.restype = ctypes.c_void_p
    x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
    handle = x11.XOpenDisplay(None)
    if not handle:
        return False
    x11.XCloseDisplay.argtypes = [ctypes.c_void_p]
    x11.XCloseDisplay(handle)
    return True


def available_render_modes() -> list[str]:
    """``["human", "rgb_array"]`` where a display is reachable, else ``["rgb_array"]``."""
    return list(RENDER_MODES) if display_available() else ["rgb_array"]


@dataclass(frozen=True, eq=False)
class EnvSettings:
    """The env's rates (Hz), modes, limits and start noise, checked at construction.

    Numpy scalars are accepted and stored as plain numbers; see
    :class:`~hexa_gym.envs.tilted_hexarotor.TiltedHexarotorEnv` for the meaning of each argument.
    """

    physics_hz: int = DEFAULT_PHYSICS_HZ
    control_hz: int = DEFAULT_CONTROL_HZ
    action_mode: str = "speeds"
    render_mode: str | None = None
    max_tilt_deg: float = 60.0
    bounds: Any = DEFAULT_BOUNDS
    init_noise: Any = (0.0, 0.0)
    reward_weights: Any = None
    render_modes: tuple[str, ...] = RENDER_MODES
    """The render modes the engine offers (the vector engine: none)."""
    substeps: int = field(init=False)

    def __post_init__(self) -> None:
        physics_hz = integer("physics_hz", self.physics_hz, 1, MAX_PHYSICS_HZ, "Hz")
        control_hz = integer("control_hz", self.control_hz, 1, physics_hz, "Hz (at most physics_hz)")
        if physics_hz % control_hz != 0:
            lower = physics_hz // control_hz * control_hz  # the nearest multiples: O(1) for any rate
            raise ValueError(
                f"physics_hz ({physics_hz}) must be a multiple of control_hz ({control_hz}), "
                f"e.g. physics_hz={lower} or {lower + control_hz}"
            )
        if not (isinstance(self.action_mode, str) and self.action_mode in ACTION_MODES):
            raise ValueError(f"action_mode must be 'speeds' or 'wrench', got {self.action_mode!r}")
        mode = self.render_mode
        if mode is not None and not (isinstance(mode, str) and mode in self.render_modes):
            allowed = ", ".join(["None", *map(repr, self.render_modes)]) if self.render_modes else "None (no rendering)"
            raise ValueError(f"render_mode must be {allowed}, got {mode!r}")
        if mode == "human" and not display_available():
            raise RuntimeError(
                "render_mode='human' needs a display for the PyBullet GUI, and none is reachable (DISPLAY is "
                f"{os.environ.get('DISPLAY')!r}); use render_mode='rgb_array' or None on a headless machine"
            )
        tilt = real("max_tilt_deg", self.max_tilt_deg, "a number in (0, 90] deg")
        if not 0.0 < tilt <= 90.0:
            raise ValueError(f"max_tilt_deg must be in (0, 90] deg, got {self.max_tilt_deg!r}")
        bounds = real_array("bounds", self.bounds, (3, 2), allow_inf=True)
        if not np.all(bounds[:, 0] < bounds[:, 1]):
            raise ValueError(
                f"bounds must be ((xmin, xmax), (ymin, ymax), (zmin, zmax)) with min < max, got {self.bounds!r}"
            )
        noise = real_array("init_noise", self.init_noise, (2,))
        if np.any(noise < 0) or noise[1] > math.pi:
            raise ValueError(
                f"init_noise must be two numbers: position >= 0 m and attitude in [0, pi] rad, got {self.init_noise!r}"
            )
        values = {
            "physics_hz": physics_hz,
            "control_hz": control_hz,
            "max_tilt_deg": tilt,
            "bounds": bounds,
            "init_noise": noise,
            "reward_weights": RewardWeights.coerce(self.reward_weights),
            "substeps": physics_hz // control_hz,
        }
        for name, value in values.items():
            object.__setattr__(self, name, value)

    @property
    def physics_dt(self) -> float:
        """Physics step in s."""
        return 1.0 / self.physics_hz

    @property
    def control_dt(self) -> float:
        """Control period in s."""
        return 1.0 / self.control_hz

    @property
    def max_tilt(self) -> float:
        """Roll and pitch limit in rad."""
        return math.radians(self.max_tilt_deg)

    @property
    def bounds_list(self) -> list[list[float]]:
        """``bounds`` as plain floats ``[[xmin, xmax], [ymin, ymax], [zmin, zmax]]`` (m), for per-step checks."""
        b: NDArray[np.float64] = self.bounds
        return b.tolist()

    def publish(self, env: Any) -> None:
        """Give an engine the settings as its public attributes, the same names in both engines (``physics_hz``,
        ``control_dt``, ``substeps``, ``action_mode``, ``bounds``, ...) and ``settings`` itself."""
        env.settings = self
        env.physics_hz, env.control_hz, env.substeps = self.physics_hz, self.control_hz, self.substeps
        env.physics_dt, env.control_dt = self.physics_dt, self.control_dt
        env.action_mode, env.render_mode = self.action_mode, self.render_mode
        env.reward_weights, env.max_tilt = self.reward_weights, self.max_tilt
        env.bounds, env.init_noise = self.bounds, self.init_noise
        env._bounds_l = self.bounds_list  # plain floats for the per-step check
