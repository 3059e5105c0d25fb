"""The wrappers on envs hexa_gym did not write (issue 14): a PyBullet quadrotor box made
wrapper-ready by ``examples/wrapper_ready_pybullet.py``, a protocol implemented on a
``gymnasium.Wrapper`` adapter, and airframe params of another type."""

from __future__ import annotations

import importlib.util
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from quad_box_env import QuadBoxEnv
from toy_env import ToyPointMassEnv

from hexa_gym.envs.host import ExternalWrenchMixin
from hexa_gym.protocol import State, find_protocol
from hexa_gym.wrappers import (
    DrydenWind,
    MotorFault,
    ParameterRandomization,
    Payload,
    PayloadMass,
    SensorNoise,
    WindBlow,
    WindShear,
    WrenchSchedule,
)

_spec = importlib.util.spec_from_file_location(
    "wrapper_ready_pybullet", Path(__file__).parents[1] / "examples" / "wrapper_ready_pybullet.py"
)
example = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(example)
ReadyQuad = example.wrapper_ready(QuadBoxEnv)

VELOCITY, ANGULAR_VELOCITY = slice(10, 13), slice(13, 16)  # in QuadBoxEnv's observation


@pytest.fixture
def quad():
    env = ReadyQuad()
    yield env
    env.close()


def accelerations(env: gym.Env, quad: QuadBoxEnv, n: int, part: slice = VELOCITY) -> np.ndarray:
    """Per control step k, (v_{k+1} - v_k) / dt of the observation entries ``part``, open-loop hover."""
    obs, _ = env.reset(seed=0)
    v = [obs[part]]
    for _ in range(n):
        v.append(env.step(quad.hover_action())[0][part])
    return np.diff(np.array(v), axis=0) * quad.CTRL_FREQ


# ------------------------------------------------------------------ F / m at switch-on
def test_wind_shear_jump_is_force_over_mass_on_the_quad_box(quad: QuadBoxEnv) -> None:
    # at t = 0.2 s, cos(0.1) > 0 and sin(0.1) > 0: eq. 41 gives (+A, +A, 0)
    acc = accelerations(WindShear(quad, amplitude=0.02, start=0.2, duration=5.0), quad, 20)
    k = round(0.2 * quad.CTRL_FREQ)  # the first control step with the force
    assert_allclose(acc[:k], 0.0, atol=1e-9)  # hover thrust = weight: an equilibrium
    assert_allclose(acc[k], [0.02 / 0.5, 0.02 / 0.5, 0.0], rtol=1e-6, atol=1e-9)


def test_wrench_schedule_force_and_body_torque_on_the_quad_box(quad: QuadBoxEnv) -> None:
    force = np.array([0.1, -0.05, 0.2])
    acc = accelerations(WrenchSchedule(quad, table=[(0.1, force)]), quad, 10)
    k = round(0.1 * quad.CTRL_FREQ)
    assert_allclose(acc[k - 1], 0.0, atol=1e-9)
    assert_allclose(acc[k], force / QuadBoxEnv.MASS, rtol=1e-6)
    # a body-x torque on a box yawed by 90 deg turns it about world y: alpha = R tau_b / I
    quad.start_yaw = math.pi / 2
    alpha = accelerations(WrenchSchedule(quad, table=[(0.1, (0, 0, 0), (0.002, 0.0, 0.0))]), quad, 6, ANGULAR_VELOCITY)
    assert_allclose(alpha[k - 1], 0.0, atol=1e-9)
    assert_allclose(alpha[k], [0.0, 0.002 / QuadBoxEnv.INERTIA[0], 0.0], rtol=2e-3, atol=2e-3)


def test_applying_once_per_control_step_delivers_one_substep_share(quad: QuadBoxEnv) -> None:
    """The README's sub-step rule: PyBullet clears applied forces after each step."""

    class OncePerControlStep(ReadyQuad):
        def _physics(self, *args: Any, **kwargs: Any) -> None:
            QuadBoxEnv._physics(self, *args, **kwargs)
            if self.step_counter % self.PYB_STEPS_PER_CTRL == 0:
                self.external_wrenches.apply_pybullet(self.DRONE_IDS[0], self.CLIENT)

    wrong = OncePerControlStep()
    acc = accelerations(WrenchSchedule(wrong, table=[(0.0, (0.1, 0.0, 0.0))]), wrong, 3)
    wrong.close()
    assert_allclose(acc[0, 0], 0.1 / QuadBoxEnv.MASS / wrong.PYB_STEPS_PER_CTRL, rtol=1e-6)


# ------------------------------------------------------------------ the whole minimal stack
def test_minimal_protocol_quad_runs_six_wrappers(quad: QuadBoxEnv) -> None:
    """sim_time, set_external_wrench, true_state and np_random are enough for these six."""
    env = WindShear(quad, amplitude=0.01, start=0.0)
    env = WindBlow(env, amplitude=0.01, start=0.0)
    env = WrenchSchedule(env, fn=lambda t, s: -0.05 * s.velocity)  # linear drag from the true state
    env = Payload(env, start=0.1, duration=0.2, force_z=-0.1)
    env = DrydenWind(env, w20=3.0, area=(0.02, 0.02, 0.04))  # the box's own areas, m^2
    env = SensorNoise(env, std_x1=0.001, std_x2=0.01, x1_indices=[0, 1, 2, 7, 8, 9], x2_indices=range(10, 16))
    for wrapper in (env, env.env, env.env.env):
        assert not wrapper.requires or set(wrapper.requires) <= {"sim_time", "set_external_wrench", "true_state"}
    obs, _ = env.reset(seed=1)
    for _ in range(30):
        obs, _, _, _, info = env.step(quad.hover_action())
        assert np.all(np.isfinite(obs))
        assert_allclose(np.linalg.norm(obs[3:7]), 1.0, atol=1e-9)  # the quaternion is not perturbed
        assert_allclose(info["disturbance"]["force_world"], quad.external_wrench[0], atol=1e-12)
    assert set(info["disturbance"]["sources"]) == {
        "WindShear", "WindBlow", "WrenchSchedule", "Payload", "DrydenWind", "SensorNoise"}  # fmt: skip
    assert abs(quad.true_state.position[2] - 1.0) < 0.1  # open-loop hover, small forces: still near 1 m


def test_dryden_defaults_are_too_big_for_a_small_airframe(quad: QuadBoxEnv) -> None:
    """Why ``area`` matters: our 2.1 kg airframe's areas on a 0.5 kg box give a force far above
    what the box's own areas give (issue 14, point 5)."""
    ours, theirs = [], []
    for area, out in ((None, ours), ((0.004, 0.004, 0.04), theirs)):
        env = DrydenWind(quad, w20=10.0, relative_to_body=False, **({} if area is None else {"area": area}))
        env.reset(seed=2)
        out.append(env.step(quad.hover_action())[4]["disturbance"]["force_world"])
    assert_allclose(theirs[0][:2], ours[0][:2] * 0.1)  # same gusts (own stream), 1/10 of the area


# ------------------------------------------------------------------ protocol on a wrapper
class PlainPointMass(gym.Env):
    """An env one does not own: a point mass with an ``extra_force`` attribute, no protocol."""

    def __init__(self) -> None:
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (6,), np.float64)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (3,), np.float64)
        self.extra_force, self.t, self.x, self.v = np.zeros(3), 0.0, np.zeros(3), np.zeros(3)

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self.t, self.x, self.v = 0.0, np.zeros(3), np.zeros(3)
        return np.concatenate([self.x, self.v]), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        a = np.asarray(action, dtype=float) + self.extra_force  # unit mass
        self.x, self.v, self.t = self.x + 0.1 * self.v + 0.005 * a, self.v + 0.1 * a, self.t + 0.1
        return np.concatenate([self.x, self.v]), 0.0, False, False, {}


class ProtocolAdapter(ExternalWrenchMixin, gym.Wrapper):
    """The protocol on a wrapper around an env one does not own (issue 14, point 1)."""

    @property
    def sim_time(self) -> float:
        return self.env.unwrapped.t

    @property
    def true_state(self) -> State:
        e = self.env.unwrapped
        return State(e.x.copy(), np.zeros(3), e.v.copy(), np.zeros(3), np.zeros(3), np.eye(3))

    def step(self, action: Any) -> Any:
        self.env.unwrapped.extra_force = self.external_wrench[0]  # this env steps once per control step
        return self.env.step(action)

    def reset(self, **kwargs: Any) -> Any:
        self.external_wrenches.clear()
        return self.env.reset(**kwargs)


def test_protocol_found_on_a_wrapper_in_the_chain() -> None:
    adapter = ProtocolAdapter(gym.wrappers.TimeLimit(PlainPointMass(), 100))
    env = WrenchSchedule(gym.wrappers.ClipAction(adapter), table=[(0.3, (1.0, 0.0, 0.0))])
    assert env.base is adapter
    env.reset(seed=0)
    v = [env.unwrapped.v.copy()]
    for _ in range(6):
        env.step(np.zeros(3))
        v.append(env.unwrapped.v.copy())
    assert_allclose(np.diff(np.array(v), axis=0)[:, 0] / 0.1, [0, 0, 0, 1, 1, 1], atol=1e-12)  # F/m, m = 1 kg
    with pytest.raises(TypeError, match=r"no layer of the env \(TimeLimit > PlainPointMass\)"):  # outside-in
        WrenchSchedule(gym.wrappers.TimeLimit(PlainPointMass(), 100), table=[(0.0, (1, 0, 0))])


def test_member_whose_getter_raises_is_not_reported_missing() -> None:
    """Issue 14, point 8: the check is static, so a bug inside a property surfaces as itself."""

    class Buggy(ToyPointMassEnv):
        @property
        def true_state(self) -> State:
            raise AttributeError("'Buggy' object has no attribute '_inner_bug'")

    env = DrydenWind(Buggy())  # no "missing true_state"
    assert find_protocol(Buggy(), ("true_state",)) is not None
    env.reset(seed=0)
    with pytest.raises(AttributeError, match="_inner_bug"):
        env.step(np.zeros(6))


# ------------------------------------------------------------------ params of another airframe type
@dataclass(frozen=True)
class QuadParams:
    """A quadrotor's params: no sigma, no alpha, no HexarotorParams."""

    mass: float = 0.5
    inertia: tuple[float, float, float] = (2e-3, 2e-3, 3.5e-3)
    k_f: float = 3e-6
    tau_up: float = 0.02
    tau_down: float = 0.04
    g: float = 9.81
    n_rotors: int = 4

    @property
    def weight(self) -> float:
        return self.mass * self.g


def test_parameter_randomization_on_quad_params() -> None:
    toy = ToyPointMassEnv(0.01, params=QuadParams())
    with pytest.raises(TypeError, match=r"has no sigma; give a range of 0 to leave it out"):
        ParameterRandomization(toy, sigma=0.2)
    env = ParameterRandomization(toy, mass=0.2, inertia=0.1, k_f=0.05, sigma=0.0, motor_tau=0.1)
    _, info = env.reset(seed=3)
    true = info["disturbance"]["sources"]["ParameterRandomization"]["true_params"]
    assert isinstance(true, QuadParams) and toy.true_params == true
    f = info["disturbance"]["sources"]["ParameterRandomization"]["factors"]
    assert_allclose(true.mass, 0.5 * f["mass"])
    assert_allclose(true.inertia, np.array(QuadParams().inertia) * f["inertia"])
    assert_allclose([true.tau_up, true.tau_down], [0.02 * f["motor_tau"], 0.04 * f["motor_tau"]])
    assert 0.4 <= true.mass <= 0.6


def test_payload_mass_and_fault_on_quad_params() -> None:
    toy = ToyPointMassEnv(0.01, params=QuadParams())
    env = MotorFault(PayloadMass(toy, start=0.05, mass=0.1), rotor=3, fraction=1.0)
    env.reset(seed=0)
    for _ in range(10):
        env.step(toy.hover_action())
    assert_allclose(toy.true_params.mass, 0.6)
    assert_array_equal(toy.rotor_effectiveness, [1, 1, 1, 0])
    with pytest.raises(ValueError, match=r"rotor must be an integer in \[0, 3\]"):
        MotorFault(toy, rotor=4)

    class Bare:  # no inertia
        mass = 1.0

    toy.set_true_params(Bare())
    with pytest.raises(TypeError, match="PayloadMass needs the airframe params fields mass, inertia.*has no inertia"):
        PayloadMass(toy, start=0.0)
