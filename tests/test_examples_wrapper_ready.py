"""``examples/wrapper_ready_pybullet.py`` on a two-drone env: each drone feels the wrench once per sub-step."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pybullet as p
from numpy.testing import assert_allclose
from quad_box_env import QuadBoxEnv

from hexa_gym.wrappers import WrenchSchedule

_spec = importlib.util.spec_from_file_location(
    "wrapper_ready_pybullet", Path(__file__).parents[1] / "examples" / "wrapper_ready_pybullet.py"
)
example = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(example)


class TwoQuadBoxes(QuadBoxEnv):
    """Two of the boxes, 2 m apart, each given its own ``_physics(action, nth_drone)`` call per sub-step."""

    def __init__(self) -> None:
        super().__init__()
        box = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.1, 0.1, 0.025], physicsClientId=self.CLIENT)
        body = p.createMultiBody(baseMass=self.MASS, baseCollisionShapeIndex=box, basePosition=[2, 0, 1],
                                 physicsClientId=self.CLIENT)  # fmt: skip
        p.changeDynamics(body, -1, localInertiaDiagonal=list(self.INERTIA), linearDamping=0.0, angularDamping=0.0,
                         physicsClientId=self.CLIENT)  # fmt: skip
        self.DRONE_IDS.append(body)

    def reset(self, *, seed=None, options=None):
        out = super().reset(seed=seed, options=options)
        p.resetBasePositionAndOrientation(self.DRONE_IDS[1], [2, 0, 1], [0, 0, 0, 1], physicsClientId=self.CLIENT)
        p.resetBaseVelocity(self.DRONE_IDS[1], [0, 0, 0], [0, 0, 0], physicsClientId=self.CLIENT)
        return out

    def step(self, action):
        a = np.clip(np.asarray(action, dtype=float), self.action_space.low, self.action_space.high)
        for _ in range(self.PYB_STEPS_PER_CTRL):
            for k in range(len(self.DRONE_IDS)):
                self._physics(a, k)
            p.stepSimulation(physicsClientId=self.CLIENT)
            self.step_counter += 1
        return self._obs(), 0.0, False, False, {}

    def velocities(self) -> np.ndarray:
        return np.array([p.getBaseVelocity(b, physicsClientId=self.CLIENT)[0] for b in self.DRONE_IDS])


def test_two_drones_each_get_force_over_mass_once() -> None:
    quad = example.wrapper_ready(TwoQuadBoxes)()
    force = np.array([0.1, -0.05, 0.2])  # N, world frame, from t = 0
    env = WrenchSchedule(quad, table=[(0.0, force)])
    env.reset(seed=0)
    v0 = quad.velocities()
    env.step(quad.hover_action())  # hover thrust = weight: the only acceleration is F / m
    acc = (quad.velocities() - v0) * quad.CTRL_FREQ
    quad.close()
    for drone in range(2):
        assert_allclose(acc[drone], force / QuadBoxEnv.MASS, rtol=1e-6, atol=1e-6)
