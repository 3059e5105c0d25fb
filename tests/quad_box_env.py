"""A small PyBullet quadrotor written without any hexa_gym code: a foreign env for the wrappers.

Its API imitates gym-pybullet-drones' ``BaseAviary``, the most common PyBullet drone env:
``CLIENT``, ``DRONE_IDS``, ``PYB_FREQ``, ``CTRL_FREQ``, ``step_counter`` (physics steps since
reset) and a ``_physics(action, nth_drone)`` method called at every physics sub-step before
``stepSimulation``. It knows nothing of hexa_gym's protocol.

A 0.5 kg box (0.2 x 0.2 x 0.05 m) with four rotors in "+" configuration at 0.1 m on the body x
and y axes, each pushing along body z; rotors 0 and 2 (on +-x) spin one way, 1 and 3 the other,
giving a yaw torque ``KM * (f0 - f1 + f2 - f3)``. Physics 240 Hz, control 48 Hz (5 sub-steps).
No damping, gravity -9.81 m/s^2 along z.

Action: the four thrusts in N, shape (4,). Observation (16,): position (3, m), quaternion
(x, y, z, w), roll-pitch-yaw (3, rad, PyBullet's convention), linear velocity (3, m/s, world),
angular velocity (3, rad/s, world): like gym-pybullet-drones' kinematic state without the
rotor speeds.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pybullet as p
from gymnasium import spaces


class QuadBoxEnv(gym.Env):
    metadata = {"render_modes": []}
    MASS = 0.5  # kg
    ARM = 0.1  # m
    KM = 0.01  # yaw torque per N of thrust, m
    INERTIA = (2.0e-3, 2.0e-3, 3.5e-3)  # kg m^2
    G = 9.81  # m/s^2

    def __init__(self, pyb_freq: int = 240, ctrl_freq: int = 48) -> None:
        self.PYB_FREQ, self.CTRL_FREQ = pyb_freq, ctrl_freq
        self.PYB_STEPS_PER_CTRL = pyb_freq // ctrl_freq
        self.CLIENT = p.connect(p.DIRECT)
        p.setGravity(0, 0, -self.G, physicsClientId=self.CLIENT)
        p.setTimeStep(1.0 / pyb_freq, physicsClientId=self.CLIENT)
        box = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.1, 0.1, 0.025], physicsClientId=self.CLIENT)
        body = p.createMultiBody(baseMass=self.MASS, baseCollisionShapeIndex=box, basePosition=[0, 0, 1],
                                 physicsClientId=self.CLIENT)  # fmt: skip
        p.changeDynamics(body, -1, localInertiaDiagonal=list(self.INERTIA), linearDamping=0.0, angularDamping=0.0,
                         physicsClientId=self.CLIENT)  # fmt: skip
        self.DRONE_IDS = [body]
        self.step_counter = 0
        self.start_yaw = 0.0
        hover = self.MASS * self.G / 4
        self.action_space = spaces.Box(0.0, 4 * hover, (4,), np.float64)
        self.observation_space = spaces.Box(-np.inf, np.inf, (16,), np.float64)

    def hover_action(self) -> np.ndarray:
        return np.full(4, self.MASS * self.G / 4)

    def _physics(self, action: np.ndarray, nth_drone: int) -> None:
        body, cid = self.DRONE_IDS[nth_drone], self.CLIENT
        arms = [(self.ARM, 0, 0), (0, self.ARM, 0), (-self.ARM, 0, 0), (0, -self.ARM, 0)]
        for f, arm in zip(action, arms):
            p.applyExternalForce(body, -1, [0, 0, float(f)], arm, p.LINK_FRAME, physicsClientId=cid)
        yaw = self.KM * (action[0] - action[1] + action[2] - action[3])
        _, quat = p.getBasePositionAndOrientation(body, physicsClientId=cid)
        z_world = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)[:, 2]
        p.applyExternalTorque(body, -1, (yaw * z_world).tolist(), p.WORLD_FRAME, physicsClientId=cid)

    def _obs(self) -> np.ndarray:
        body, cid = self.DRONE_IDS[0], self.CLIENT
        pos, quat = p.getBasePositionAndOrientation(body, physicsClientId=cid)
        vel, ang = p.getBaseVelocity(body, physicsClientId=cid)
        rpy = p.getEulerFromQuaternion(quat)
        return np.concatenate([pos, quat, rpy, vel, ang]).astype(np.float64)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        body, cid = self.DRONE_IDS[0], self.CLIENT
        quat = p.getQuaternionFromEuler([0, 0, self.start_yaw])
        p.resetBasePositionAndOrientation(body, [0, 0, 1], quat, physicsClientId=cid)
        p.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=cid)
        self.step_counter = 0
        return self._obs(), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        a = np.clip(np.asarray(action, dtype=float), self.action_space.low, self.action_space.high)
        for _ in range(self.PYB_STEPS_PER_CTRL):
            self._physics(a, 0)
            p.stepSimulation(physicsClientId=self.CLIENT)
            self.step_counter += 1
        return self._obs(), 0.0, False, False, {}

    def close(self) -> None:
        if self.CLIENT is not None and p.isConnected(self.CLIENT):
            p.disconnect(self.CLIENT)
        self.CLIENT = None
