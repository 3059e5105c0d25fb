"""Make a PyBullet drone env of your own wrapper-ready for hexa_gym's disturbance wrappers.

Written for envs shaped like gym-pybullet-drones' ``BaseAviary`` (``CLIENT``, ``DRONE_IDS``,
``PYB_FREQ``, ``step_counter`` counting physics steps, and ``_physics(action, nth_drone)``
called at every physics sub-step); rename those four for another env. It adds the protocol
members the wrappers need (hexa_gym.protocol): ``sim_time``, ``set_external_wrench`` (plus
``clear_external_wrench`` and ``external_wrench``) and ``true_state``; ``np_random`` comes with
``gymnasium.Env``. With several drones every drone feels the wrappers' wrench once per physics
sub-step (each ``_physics(action, nth_drone)`` call applies it to drone ``nth_drone`` only), and
``true_state`` is the first drone's. Usage::

    from hexa_gym.wrappers import DrydenWind, SensorNoise, WindShear
    env = wrapper_ready(MyAviary)()
    env = WindShear(env, amplitude=0.02, start=1.0)        # N, world frame
    env = DrydenWind(env, area=(0.0015, 0.0015, 0.004))    # your airframe's areas, m^2
    env = SensorNoise(env, x1_indices=[0, 1, 2, 7, 8, 9], x2_indices=range(10, 16))  # your layout
"""

from __future__ import annotations

from typing import Any

from hexa_gym.envs.host import ExternalWrenchMixin, pybullet_true_state
from hexa_gym.protocol import State


def wrapper_ready(env_cls: type) -> type:
    """A subclass of ``env_cls`` that implements the wrapper protocol (see the module doc)."""

    class WrapperReady(ExternalWrenchMixin, env_cls):
        @property
        def sim_time(self) -> float:
            """Simulated time since reset, s."""
            return self.step_counter / self.PYB_FREQ

        @property
        def true_state(self) -> State:
            """Noise-free state of the first drone (world ENU, z up; Z-Y-X Euler angles)."""
            return pybullet_true_state(self.DRONE_IDS[0], self.CLIENT)

        def _physics(self, action: Any, nth_drone: int, *args: Any, **kwargs: Any) -> None:
            super()._physics(action, nth_drone, *args, **kwargs)  # the env's own forces on this drone
            # at EVERY sub-step, on the drone of this call only: once per drone and sub-step
            self.external_wrenches.apply_pybullet(self.DRONE_IDS[nth_drone], self.CLIENT)

        def reset(self, **kwargs: Any) -> Any:
            self.external_wrenches.clear()  # wrappers set theirs again after reset
            return super().reset(**kwargs)

    WrapperReady.__name__ = WrapperReady.__qualname__ = f"WrapperReady{env_cls.__name__}"
    return WrapperReady
