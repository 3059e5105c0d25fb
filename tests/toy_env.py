"""A minimal non-PyBullet env that implements only the wrapper protocol (hexa_gym.protocol).

A rigid body as six decoupled double integrators: position under the commanded world force,
gravity and the external force; Euler angles under the commanded and external torque divided by
the inertia (a small-angle toy: Euler rates stand for body rates). Integration is exact for a
force held over the step (zero-order hold), so the acceleration of a step is exactly
``(u * mean(rotor_effectiveness) + F_ext) / m - g e_z``.

Action: wrench command (force N world, torque N m body), shape (6,).
Observation: the hexa_gym layout of :mod:`hexa_gym.task.observation`, with a constant reference.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from hexa_gym.model.kinematics import rotation_matrix
from hexa_gym.model.params import HexarotorParams
from hexa_gym.protocol import HEXA_GYM_LAYOUT, State
from hexa_gym.task.observation import OBS_SIZE, build_observation

REF_POSE = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])


class ToyPointMassEnv(gym.Env):
    """Double-integrator rigid body implementing the protocol; ``dt`` is the control step in s."""

    metadata = {"render_modes": []}
    observation_layout = HEXA_GYM_LAYOUT

    def __init__(self, dt: float = 0.01, params: HexarotorParams | None = None) -> None:
        self.params = params or HexarotorParams()  # nominal
        self._ctor_params = self.params
        self.control_dt = float(dt)
        self.action_space = spaces.Box(-100.0, 100.0, (6,), np.float64)
        self.observation_space = spaces.Box(-np.inf, np.inf, (OBS_SIZE,), np.float64)
        self._true = self.params
        self._eff = np.ones(self.params.n_rotors)
        self._sources: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._steps = 0
        self._x = np.zeros(6)  # pose: position m, Euler rad
        self._v = np.zeros(6)  # rates: m/s, rad/s
        self.last_acceleration = np.zeros(6)

    # ---------------------------------------------------------------- protocol
    @property
    def sim_time(self) -> float:
        return self._steps * self.control_dt

    def set_external_wrench(self, source: str, force_world: Any = (0, 0, 0), torque_body: Any = (0, 0, 0)) -> None:
        self._sources[str(source)] = (np.array(force_world, dtype=float), np.array(torque_body, dtype=float))

    def clear_external_wrench(self, source: str | None = None) -> None:
        if source is None:
            self._sources.clear()
        else:
            self._sources.pop(source, None)

    @property
    def external_wrench(self) -> tuple[np.ndarray, np.ndarray]:
        f, t = np.zeros(3), np.zeros(3)
        for fs, ts in self._sources.values():
            f, t = f + fs, t + ts
        return f, t

    @property
    def true_state(self) -> State:
        euler = self._x[3:].copy()
        return State(self._x[:3].copy(), euler, self._v[:3].copy(), self._v[3:].copy(), self._v[3:].copy(),
                     rotation_matrix(euler))  # fmt: skip

    @property
    def true_params(self) -> HexarotorParams:
        return self._true

    def set_true_params(self, params: HexarotorParams) -> None:
        self._true = params

    @property
    def rotor_effectiveness(self) -> np.ndarray:
        return self._eff.copy()

    def set_rotor_effectiveness(self, values: Any) -> None:
        self._eff = np.array(values, dtype=float)

    # ---------------------------------------------------------------- gym API
    def hover_action(self) -> np.ndarray:
        """Command that holds the nominal airframe still: (0, 0, m g, 0, 0, 0)."""
        return np.array([0.0, 0.0, self.params.weight, 0.0, 0.0, 0.0])

    def _obs(self) -> np.ndarray:
        return build_observation(self._x, self._v, REF_POSE, np.zeros(6), np.zeros(6))

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self._true, self._eff = self._ctor_params, np.ones(self.params.n_rotors)
        self._sources.clear()
        self._steps = 0
        self._x = REF_POSE.copy()
        self._v = np.zeros(6)
        return self._obs(), {"sim_time": 0.0}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        u = np.asarray(action, dtype=float) * float(np.mean(self._eff))
        f_ext, t_ext = self.external_wrench
        p = self._true
        acc = np.empty(6)
        acc[:3] = (u[:3] + f_ext) / p.mass - np.array([0.0, 0.0, p.g])
        acc[3:] = (u[3:] + t_ext) / np.array(p.inertia)
        dt = self.control_dt
        self._x = self._x + self._v * dt + 0.5 * acc * dt * dt
        self._v = self._v + acc * dt
        self.last_acceleration = acc
        self._steps += 1
        info = {"sim_time": self.sim_time, "external_force_world": f_ext, "external_torque_body": t_ext}
        return self._obs(), 0.0, False, False, info
