"""Every vector wrapper on a batched env written here without hexa_gym's engine (issue 18, item 2).

``PointMassBatch`` is N point masses someone else wrote: it knows nothing of hexa_gym and keeps its own arrays
(an extra force per vehicle, a mass per vehicle, four rotor gains). ``ProtocolAdapter``, a plain
``VectorWrapper``, gives it the batched protocol of :mod:`hexa_gym.protocol`; the wrappers must find the
protocol on that adapter along the chain, never on ``env.unwrapped``, and must take the rotor count from
``rotor_effectiveness`` (this airframe has 4 rotors and no ``params.n_rotors``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import VectorEnv, VectorWrapper
from numpy.testing import assert_allclose, assert_array_equal

from hexa_gym.protocol import ObservationLayout, State
from hexa_gym.wrappers.vector import (
    VectorDrydenWind,
    VectorModelMismatch,
    VectorMotorFault,
    VectorParameterRandomization,
    VectorPayload,
    VectorPayloadMass,
    VectorRandomWindAndPayload,
    VectorSensorNoise,
    VectorWindBlow,
    VectorWindShear,
    VectorWrenchSchedule,
)

N, DT, G = 3, 0.01, 9.81  # vehicles, control step s, gravity m/s^2
MASSES = np.array([0.5, 1.0, 2.0])  # kg
LAYOUT = ObservationLayout(tuple(range(0, 6)), tuple(range(6, 12)))


@dataclass(frozen=True)
class BoxParams:
    """A foreign airframe: mass kg, diagonal inertia kg m^2, the fields ParameterRandomization scales."""

    mass: float
    inertia: tuple[float, float, float] = (0.01, 0.01, 0.02)
    k_f: float = 1e-5
    sigma: float = 0.01
    tau_up: float = 0.03
    tau_down: float = 0.05


class PointMassBatch(VectorEnv):
    """N point masses under a commanded force (N, 3) N (scaled by the mean rotor gain) plus ``extra_force``, with
    gravity; exact zero-order-hold integration. Episodes end (truncation) after ``horizon`` steps; Gymnasium's
    next-step autoreset."""

    def __init__(self, horizon: int = 1000) -> None:
        self.num_envs = N
        self.single_observation_space = gym.spaces.Box(-np.inf, np.inf, (12,), np.float64)
        self.single_action_space = gym.spaces.Box(-100.0, 100.0, (3,), np.float64)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, N)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, N)
        self.horizon = horizon
        self.mass = MASSES.copy()
        self.gains = np.ones((N, 4))
        self.extra_force = np.zeros((N, 3))
        self.steps = np.zeros(N, dtype=np.int64)
        self.x, self.v = np.zeros((N, 3)), np.zeros((N, 3))
        self.done = np.zeros(N, dtype=bool)
        self.reset_ids = np.zeros(N, dtype=bool)

    def _restart(self, ids: np.ndarray) -> None:
        self.x[ids], self.v[ids], self.steps[ids] = (0.0, 0.0, 1.0), 0.0, 0
        self.mass[ids], self.gains[ids], self.extra_force[ids] = MASSES[ids], 1.0, 0.0

    def _obs(self) -> np.ndarray:
        return np.concatenate([self.x, np.zeros((N, 3)), self.v, np.zeros((N, 3))], axis=1)

    def reset(self, *, seed: Any = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        self._restart(np.arange(N))
        self.done[:] = False
        self.reset_ids[:] = True
        return self._obs(), {}

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        go = ~self.done
        self.reset_ids = self.done.copy()
        self._restart(np.flatnonzero(self.done))
        f = np.asarray(actions, dtype=float) * self.gains.mean(axis=1, keepdims=True) + self.extra_force
        a = f / self.mass[:, None] - (0.0, 0.0, G)
        self.x[go] += self.v[go] * DT + 0.5 * a[go] * DT**2
        self.v[go] += a[go] * DT
        self.steps[go] += 1
        truncated = go & (self.steps >= self.horizon)
        self.done = truncated.copy()
        return self._obs(), np.zeros(N), np.zeros(N, dtype=bool), truncated, {}


class ProtocolAdapter(VectorWrapper):
    """The batched protocol for a :class:`PointMassBatch`, on a wrapper (the env is not ours to change)."""

    control_dt = DT
    observation_layout = LAYOUT

    def __init__(self, env: PointMassBatch) -> None:
        super().__init__(env)
        self._sources: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self.set_true_params_calls = 0

    @property
    def just_reset(self) -> np.ndarray:
        return self.env.reset_ids.copy()

    @property
    def sim_time(self) -> np.ndarray:
        return self.env.steps * DT

    def set_external_wrench(self, source: str, force_world: Any = (0, 0, 0), torque_body: Any = (0, 0, 0)) -> None:
        f = np.broadcast_to(np.asarray(force_world, dtype=float), (N, 3)).copy()
        t = np.broadcast_to(np.asarray(torque_body, dtype=float), (N, 3)).copy()
        self._sources[source] = (f, t)
        self.env.extra_force = sum(s[0] for s in self._sources.values())

    def step(self, actions: Any):  # noqa: ANN201
        out = self.env.step(actions)
        for f, t in self._sources.values():  # the vehicles that restarted lost their external force
            f[self.env.reset_ids], t[self.env.reset_ids] = 0.0, 0.0
        return out

    def reset(self, *, seed: Any = None, options: dict | None = None):  # noqa: ANN201
        self._sources.clear()
        return self.env.reset(seed=seed, options=options)

    @property
    def true_state(self) -> State:
        e = self.env
        z = np.zeros((N, 3))
        return State(e.x.copy(), z, e.v.copy(), z, z, np.tile(np.eye(3), (N, 1, 1)))

    @property
    def true_params(self) -> list[BoxParams]:
        return [BoxParams(float(m)) for m in self.env.mass]

    def set_true_params(self, params: Any, env_ids: Any = None) -> None:
        ids = np.arange(N) if env_ids is None else np.asarray(env_ids)
        self.env.mass[ids] = [p.mass for p in params]
        self.set_true_params_calls += 1

    @property
    def rotor_effectiveness(self) -> np.ndarray:
        return self.env.gains.copy()

    def set_rotor_effectiveness(self, values: Any, env_ids: Any = None) -> None:
        self.env.gains[:] = values


def foreign() -> ProtocolAdapter:
    return ProtocolAdapter(PointMassBatch())


HOVER = np.outer(MASSES, (0.0, 0.0, G))  # N: each vehicle's weight, so that only the disturbance accelerates it

EVERY_WRAPPER = {
    "WindShear": lambda e: VectorWindShear(e, start=0.0),
    "WindBlow": lambda e: VectorWindBlow(e, start=0.0),
    "Payload": lambda e: VectorPayload(e, start=0.0),
    "WrenchSchedule": lambda e: VectorWrenchSchedule(e, fn=lambda t, s: -0.1 * s.velocity),
    "DrydenWind": lambda e: VectorDrydenWind(e, area=(0.01, 0.01, 0.02)),
    "RandomWindAndPayload": lambda e: VectorRandomWindAndPayload(e, p=1.0),
    "MotorFault": lambda e: VectorMotorFault(e, rotor=3, fraction=0.4),
    "ParameterRandomization": lambda e: VectorParameterRandomization(e),
    "ModelMismatch": lambda e: VectorModelMismatch(e),
    "PayloadMass": lambda e: VectorPayloadMass(e, start=0.0, mass=0.1),
    "SensorNoise": lambda e: VectorSensorNoise(e),
}


@pytest.mark.parametrize("name", list(EVERY_WRAPPER))
def test_every_vector_wrapper_runs_on_the_foreign_batch(name: str) -> None:
    env = EVERY_WRAPPER[name](foreign())
    assert env.base is env.env  # the adapter, found along the chain (the unwrapped env has no protocol)
    obs, info = env.reset(seed=0)
    for _ in range(5):
        obs, _, _, _, info = env.step(HOVER)
        assert np.all(np.isfinite(obs))
    d = info["disturbance"]
    assert d["force_world"].shape == (N, 3) and [k for k in d["sources"] if not k.startswith("_")] == [name]
    assert_array_equal(info["_disturbance"], np.ones(N, dtype=bool))


def test_the_same_source_twice_is_numbered_and_forces_add() -> None:
    env = VectorWindShear(VectorWindShear(foreign(), amplitude=0.2, start=0.0), amplitude=0.3, start=0.0)
    env.reset(seed=0)
    d = env.step(HOVER)[4]["disturbance"]
    assert {k for k in d["sources"] if not k.startswith("_")} == {"WindShear", "WindShear#2"}
    assert_allclose(d["force_world"], [[0.5, 0.0, 0.0]] * N)  # eq. 41 at t = 0: (A sign(cos 0), A sign(sin 0), 0)


def test_wind_shear_gives_force_over_mass_per_vehicle() -> None:
    adapter = foreign()
    env = VectorWindShear(adapter, amplitude=0.3, start=0.0)
    env.reset(seed=0)
    env.step(HOVER)
    v0 = adapter.env.v.copy()
    env.step(HOVER)  # t = 0.01 s: cos and sin > 0, eq. 41 gives (+A, +A, 0)
    acc = (adapter.env.v - v0) / DT
    assert_allclose(acc, np.outer(1.0 / MASSES, (0.3, 0.3, 0.0)), rtol=1e-12, atol=1e-12)


def test_motor_fault_uses_the_rotor_count_of_rotor_effectiveness() -> None:
    with pytest.raises(ValueError, match=r"rotor must be an integer in \[0, 3\]"):
        VectorMotorFault(foreign(), rotor=4)
    adapter = foreign()
    env = VectorMotorFault(adapter, rotor=3, fraction=0.4, start=0.02, duration=0.03)
    env.reset(seed=0)
    seen = [env.step(HOVER)[4]["disturbance"]["sources"]["MotorFault"]["rotor_effectiveness"][:, 3] for _ in range(8)]
    assert_allclose(np.array(seen)[:, 0], [1, 1, 0.6, 0.6, 0.6, 0.6, 1, 1])  # on at t = 0.02 s, off after 0.05 s


def test_airframe_wrappers_set_foreign_params_per_vehicle() -> None:
    adapter = foreign()
    env = VectorModelMismatch(adapter, mass_factor=1.5)
    env.reset(seed=0)
    assert_allclose(adapter.env.mass, 1.5 * MASSES)
    assert_allclose(env.step(HOVER)[4]["disturbance"]["sources"]["ModelMismatch"]["true_mass_kg"], 1.5 * MASSES)
    adapter = foreign()
    env = VectorParameterRandomization(adapter, mass=0.2, inertia=0.0, k_f=0.0, sigma=0.0, motor_tau=0.0)
    env.reset(seed=3)
    drawn = adapter.env.mass / MASSES
    assert np.all(np.abs(drawn - 1.0) <= 0.2) and len(set(drawn.round(12))) == N  # one draw per vehicle
    adapter = foreign()
    env = VectorPayloadMass(adapter, start=0.02, duration=0.02, mass=0.25)
    env.reset(seed=0)
    masses = [adapter.env.mass.copy() for _ in range(6) if env.step(HOVER)]
    assert_allclose(np.array(masses)[:, 0], [0.5, 0.5, 0.75, 0.75, 0.75, 0.5])  # t = 0.02 .. 0.04 s, closed


def test_sensor_noise_reads_layout_and_control_dt_from_the_chain() -> None:
    env = VectorSensorNoise(foreign(), std_x1=0.0, std_x2=0.0, bias_x1=(0.0, 0.0, 0.5, 0.0, 0.0, 0.0), delay_s=0.02)
    assert env.control_dt == DT
    obs, _ = env.reset(seed=0)
    assert_allclose(obs[:, 2], 1.5)  # the reset measurement, biased by 0.5 m
    adapter = env.env
    heights = []
    for _ in range(4):
        obs, *_ = env.step(HOVER + (0.0, 0.0, 1.0))  # climb: the 2-step delay shows
        heights.append((obs[:, 2] - 0.5, adapter.env.x[:, 2].copy()))
    assert_allclose(heights[3][0], heights[1][1], atol=1e-12)  # what step 4 shows is the truth of step 2


def test_autoreset_inside_step_resets_the_wrappers_state() -> None:
    adapter = ProtocolAdapter(PointMassBatch(horizon=3))
    env = VectorModelMismatch(VectorWindShear(adapter, amplitude=0.3, start=0.0), mass_factor=2.0)
    env.reset(seed=0)
    for _ in range(3):
        info = env.step(HOVER)[4]
    assert_allclose(adapter.env.mass, 2.0 * MASSES)
    info = env.step(HOVER)[4]  # the autoreset step: the env restored the masses, the wrapper scales them again
    assert_allclose(adapter.env.mass, 2.0 * MASSES)
    assert_allclose(info["disturbance"]["sources"]["WindShear"]["force_world"], 0.0)  # zeroed by the restart
