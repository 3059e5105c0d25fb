"""Fuzz the env: ``env.step`` in both action modes, ``gym.make``'s keywords, reset options, params, reward weights.

The oracle and the strategies are in ``fuzz_helpers.py``.
"""

from __future__ import annotations

import gymnasium as gym
import hypothesis.extra.numpy as hnp
import numpy as np
import pytest
from fuzz_helpers import (
    DEFAULT_OPTIONS,
    FUZZ_MARKS,
    HOVER,
    NOMINAL,
    any_float,
    assert_finite,
    attempt,
    budget,
    check_step,
    hover_command,
    huge_int,
    int_scalar,
    junk,
    real_range,
    scalar,
    vector,
)
from hypothesis import given
from hypothesis import strategies as st

from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv, display_available
from hexa_gym.model.allocation import Allocator
from hexa_gym.model.params import HexarotorParams
from hexa_gym.task.reward import RewardWeights, tracking_reward
from hexa_gym.task.trajectories import Hover, Reference

pytestmark = FUZZ_MARKS


class _NoneTask:
    def sample(self, t):
        return None


class _NaNTask:
    def sample(self, t):
        return Reference(np.array([0.0, 0.0, 1.0, np.nan, 0.0, 0.0]))


class _ShortTask:
    def sample(self, t):
        return Reference(np.zeros(3))


tasks = st.sampled_from(
    [None, Hover((0.0, 0.0, 1.0)), Hover((1.0, -2.0, 3.0, 0.0, 0.0, 2.0)), Hover((0, 0, 0.05)), _NoneTask(), _NaNTask()]
    + [_ShortTask(), (0.0, 0.0, 1.0), "hover", 3]
)
initial_states = st.one_of(
    st.sampled_from(["air", "ground", "moon", 3, None, ["air"]]),
    st.fixed_dictionaries(
        {},
        optional={
            "position": vector(3, real_range(-12.0, 12.0)),
            "euler": vector(3, real_range(-4.0, 4.0)),
            "velocity": vector(3, real_range(-20.0, 20.0)),
            "euler_rates": vector(3, real_range(-20.0, 20.0)),
            "rotor_speeds": st.one_of(st.sampled_from(["hover", "zero", "idle"]), vector(6, real_range(-10, 2000))),
        },
    ),
    st.dictionaries(st.one_of(st.text(max_size=4), st.integers()), st.floats(), max_size=2),
)
reward_weight_values = st.one_of(st.none(), st.just(RewardWeights()), junk, st.dictionaries(
    st.sampled_from(["alive", "position", "attitude", "velocity", "effort", "crash", "bonus"]),
    scalar(real_range(0.0, 100.0)),
    max_size=3,
))  # fmt: skip
bounds_values = st.one_of(
    st.just(((-10.0, 10.0), (-10.0, 10.0), (-1.0, 20.0))),
    st.lists(st.tuples(real_range(-30, 0), real_range(0.5, 30)), min_size=3, max_size=3),
    st.lists(st.tuples(any_float, any_float), min_size=3, max_size=3),
    st.lists(st.tuples(real_range(-30, 30), real_range(-30, 30)), min_size=2, max_size=4),
    junk,
)
make_kwargs = st.fixed_dictionaries(
    {},
    optional={
        "task": tasks,
        "duration": scalar(real_range(1e-3, 1e3)),
        "initial_state": initial_states,
        "physics_hz": int_scalar(st.sampled_from([240, 500, 1000, 2000, 10_000])),
        "control_hz": int_scalar(st.sampled_from([1, 7, 50, 120, 250])),
        "params": st.sampled_from([None, NOMINAL, HexarotorParams(mass=2.5), {"mass": 2.0}, "default"]),
        "action_mode": st.sampled_from(["speeds", "wrench", "thrust", None, 1]),
        # "human" only where it must fail cleanly: a machine with a display would open a window
        "render_mode": st.sampled_from([None, "rgb_array", "video", 0] + ([] if display_available() else ["human"])),
        "reward_weights": reward_weight_values,
        "max_tilt_deg": scalar(real_range(1.0, 90.0)),
        "bounds": bounds_values,
        "init_noise": vector(2, real_range(0.0, 0.5)),
    },
)


# ----------------------------------------------------------------------------- env.step
action_arrays = hnp.arrays(
    dtype=st.sampled_from([np.float64, np.float32, np.float16, np.int64, np.int8, np.uint16, np.complex128, np.bool_]),
    shape=st.sampled_from([(6,), (6,), (6,), (5,), (7,), (1, 6), (), (2, 3)]),
)
speed_actions = st.one_of(
    action_arrays,
    st.lists(real_range(-100.0, 2000.0), min_size=6, max_size=6),
    st.lists(st.one_of(any_float, real_range(0, 1500)), min_size=6, max_size=6),
    st.lists(st.one_of(real_range(0, 1500), junk, huge_int), min_size=6, max_size=6),
    junk,
)
wrench_actions = st.one_of(
    action_arrays,
    st.lists(real_range(-200.0, 200.0), min_size=6, max_size=6),
    st.lists(st.one_of(any_float, real_range(-50, 50)), min_size=6, max_size=6),
    st.lists(st.one_of(real_range(-50, 50), junk), min_size=6, max_size=6),
    junk,
)


@pytest.fixture(scope="module")
def speeds_env():
    env = TiltedHexarotorEnv()
    yield env
    env.close()


@pytest.fixture(scope="module")
def wrench_env():
    env = TiltedHexarotorEnv(action_mode="wrench")
    yield env
    env.close()


@budget(1000)
@given(action=speed_actions)
def test_step_speeds(speeds_env, action):
    env = speeds_env
    env.reset(seed=0, options=DEFAULT_OPTIONS)
    ok, out = attempt(lambda: env.step(action), ["action"])
    if ok:
        check_step(out, env.params.omega_max)
        check_step(env.step(hover_command(env)), env.params.omega_max)


@budget(1000)
@given(action=wrench_actions)
def test_step_wrench(wrench_env, action):
    env = wrench_env
    env.reset(seed=0, options=DEFAULT_OPTIONS)
    ok, out = attempt(lambda: env.step(action), ["action"])
    if ok:
        check_step(out, env.params.omega_max)
        check_step(env.step(hover_command(env)), env.params.omega_max)


def test_step_after_close_is_a_lifecycle_error():
    env = TiltedHexarotorEnv()
    env.reset(seed=0)
    env.close()
    for call in (env.reset, lambda: env.step(hover_command(env)), lambda: env.true_state, env.render):
        ok, _ = attempt(call, ["env is closed"], lifecycle=True)
        assert not ok


# ----------------------------------------------------------------------------- gym.make and reset options
@budget(100)
@given(kwargs=make_kwargs)
def test_gym_make_keyword_arguments(kwargs):
    if isinstance(kwargs.get("render_mode"), (str, type(None))):
        make = lambda: gym.make("TiltedHexarotor-v0", **kwargs)  # noqa: E731
    else:  # Gymnasium's make itself fails on a non-str render_mode (AttributeError: 'int' has no 'endswith')
        make = lambda: TiltedHexarotorEnv(**kwargs)  # noqa: E731
    ok, env = attempt(make, kwargs, lifecycle=True)
    if not ok:
        return
    try:
        obs, _ = env.reset(seed=0)
        assert_finite(obs, "observation")
        for _ in range(2):
            obs, reward, term, trunc, _ = check_step(env.step(hover_command(env).astype(np.float32)))
            if term or trunc:
                break
    finally:
        env.close()


@budget(300)
@given(options=st.fixed_dictionaries({}, optional={"task": tasks, "duration": scalar(real_range(1e-3, 1e3)),
                                                   "initial_state": initial_states}))  # fmt: skip
def test_reset_options_and_initial_state(speeds_env, options):
    env = speeds_env
    env.reset(seed=0, options=DEFAULT_OPTIONS)
    ok, out = attempt(lambda: env.reset(seed=0, options=options), options)
    if not ok:
        # nothing half-applied: the last good configuration still runs
        assert env.task is DEFAULT_OPTIONS["task"] and env.initial_state == "air"
        out = env.reset(seed=0)
    assert_finite(out[0], "observation")
    for _ in range(2):
        _, _, term, trunc, _ = check_step(env.step(hover_command(env)), env.params.omega_max)
        if term or trunc:
            break


# ----------------------------------------------------------------------------- params and reward weights
params_kwargs = st.fixed_dictionaries(
    {},
    optional={
        "mass": scalar(real_range(0.1, 10.0)),
        "inertia": vector(3, real_range(0.01, 0.2)),
        "arm_length": scalar(real_range(0.05, 1.0)),
        "alpha_deg": scalar(real_range(1.0, 89.0)),
        "k_f": scalar(real_range(1e-6, 1e-4)),
        "sigma": scalar(real_range(0.0, 0.05)),
        "omega_max": scalar(real_range(500.0, 3000.0)),
        "tau_up": scalar(real_range(1e-3, 0.1)),
        "tau_down": scalar(real_range(1e-3, 0.1)),
        "n_rotors": int_scalar(st.sampled_from([6, 6, 8])),
        "g": scalar(real_range(1.0, 20.0)),
    },
)


@budget(400)
@given(kwargs=params_kwargs)
def test_hexarotor_params(speeds_env, kwargs):
    ok, params = attempt(lambda: HexarotorParams(**kwargs), kwargs)
    if not ok:
        return
    for name in ("weight", "hover_thrust", "hover_speed", "max_thrust"):
        assert_finite(getattr(params, name), name)
    assert params.hover_speed < params.omega_max
    # allocation.py names the cause it knows (the tilt, max_condition), not a huge arm_length: reported, issue 11
    ok, allocator = attempt(lambda: Allocator(params), ["alpha", "max_condition"])
    if ok:
        speeds = allocator.wrench_to_speeds(np.array([0.0, 0.0, params.weight, 0.0, 0.0, 0.0])).speeds
        assert_finite(speeds, "allocated speeds")
    env = speeds_env
    env.reset(seed=0, options=DEFAULT_OPTIONS)
    ok, _ = attempt(lambda: env.set_true_params(params), ["n_rotors"])
    if ok:  # the engine simulates these params: hovering on their hover speed stays finite
        for _ in range(2):
            check_step(env.step(np.full(6, min(params.hover_speed, env.params.omega_max))))


@budget(400)
@given(
    kwargs=st.fixed_dictionaries(
        {},
        optional={
            f: scalar(real_range(0.0, 1e3)) for f in ("alive", "position", "attitude", "velocity", "effort", "crash")
        },
    ),
    errors=st.lists(real_range(-100.0, 100.0), min_size=30, max_size=30),
)
def test_reward_weights(kwargs, errors):
    ok, weights = attempt(lambda: RewardWeights(**kwargs), [f"RewardWeights.{k}" for k in kwargs])
    if ok:  # any flight-sized error (100 m, 100 m/s) gives a finite reward
        obs = [0.0] * 12 + errors[12:]
        speeds = [abs(v) * 15.0 for v in errors[:6]]
        assert_finite(tracking_reward(obs, speeds, HOVER, NOMINAL.omega_max, weights, crashed=True), "reward")
