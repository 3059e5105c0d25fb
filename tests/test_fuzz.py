"""Fuzz suite (issue 11): every public constructor and call gets generated input, good and bad.

What each example must do: succeed, or raise ``ValueError`` / ``TypeError`` (``RuntimeError`` for
lifecycle errors) whose message names the argument. Nothing else passes: no other exception, no NaN or
inf in an observation, a reward or an action, no numpy overflow or complex-cast warning, and no example
over 1 s (the hypothesis deadline of the ``ci`` profile in ``conftest.py``: derandomized, a bounded
number of examples). ``HYPOTHESIS_PROFILE=explore`` runs fresh random examples, ten times as many.

"""

from __future__ import annotations

import inspect
import json
import math
from collections.abc import Callable, Iterable
from typing import Any

import gymnasium as gym
import hypothesis.extra.numpy as hnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexa_gym.allocation import Allocator
from hexa_gym.controllers import (
    SMESO,
    ADRCPolicy,
    FeedbackGains,
    LinearESO,
    ObserverGains,
    PDPolicy,
    SMCGains,
    SMCPolicy,
)
from hexa_gym.envs.reward import RewardWeights, tracking_reward
from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv, display_available
from hexa_gym.params import HexarotorParams
from hexa_gym.rl.domain import RandomHoverTask, RandomWindAndPayload
from hexa_gym.trajectories import Hover, Reference
from hexa_gym.wrappers import (
    DrydenWind,
    ModelMismatch,
    MotorFault,
    ParameterRandomization,
    Payload,
    PayloadMass,
    SensorNoise,
    WindBlow,
    WindShear,
    WrenchSchedule,
)

pytestmark = [
    pytest.mark.filterwarnings("error:overflow encountered:RuntimeWarning"),
    pytest.mark.filterwarnings("error:invalid value encountered:RuntimeWarning"),
    pytest.mark.filterwarnings("error:divide by zero encountered:RuntimeWarning"),
    pytest.mark.filterwarnings("error::numpy.exceptions.ComplexWarning"),
]

NOMINAL = HexarotorParams()
HOVER = NOMINAL.hover_speed
DEFAULT_OPTIONS = {"task": Hover((0.0, 0.0, 1.0)), "duration": 10.0, "initial_state": "air"}


def budget(n: int) -> settings:
    """``n`` examples under the ``ci`` profile (100 examples), scaled with the loaded profile."""
    return settings(max_examples=max(1, n * settings.default.max_examples // 100))


# ----------------------------------------------------------------------------- the oracle
def attempt(call: Callable[[], Any], names: Iterable[str], lifecycle: bool = False) -> tuple[bool, Any]:
    """``(True, result)``, or ``(False, error)`` for an allowed error whose message names one of ``names``.

    Any other exception propagates and fails the example.
    """
    allowed: tuple[type[BaseException], ...] = (ValueError, TypeError) + ((RuntimeError,) if lifecycle else ())
    try:
        return True, call()
    except allowed as exc:
        message = str(exc)
        names = sorted(set(names))
        assert any(n in message for n in names), f"{type(exc).__name__} names none of {names}: {message}"
        return False, exc


def assert_finite(value: Any, what: str) -> None:
    arr = np.asarray(value, dtype=np.float64)
    assert np.all(np.isfinite(arr)), f"{what} is not finite: {arr}"


def check_step(out: tuple, omega_max: float | None = None) -> tuple:
    obs, reward, term, trunc, info = out
    assert_finite(obs, "observation")
    assert_finite(reward, "reward")
    if omega_max is not None:
        cmd = info["rotor_commands"]
        assert np.all((cmd >= 0.0) & (cmd <= omega_max)), f"rotor commands outside [0, omega_max]: {cmd}"
    return out


# ----------------------------------------------------------------------------- strategies
junk = st.one_of(
    st.none(),
    st.booleans(),
    st.text(max_size=3),
    st.complex_numbers(max_magnitude=1e3, allow_nan=False, allow_infinity=False).filter(lambda z: z.imag != 0),
    st.just([1.0, 2.0]),
    st.just({}),
)
any_float = st.floats(allow_nan=True, allow_infinity=True)
huge_int = st.integers(-(2**80), 2**80)


def scalar(valid: st.SearchStrategy) -> st.SearchStrategy:
    """A number as a user might pass it: valid (plain or numpy), any float, a huge int, or junk."""
    small = valid.filter(lambda v: abs(v) < 1e30)
    return st.one_of(valid, valid, small.map(np.float64), small.map(np.float32), any_float, huge_int, junk)


def int_scalar(valid: st.SearchStrategy) -> st.SearchStrategy:
    return st.one_of(valid, valid, valid.map(np.int64), valid.map(float), st.integers(), huge_int, any_float, junk)


def count_scalar(valid: st.SearchStrategy) -> st.SearchStrategy:
    """A count or index (loop lengths, array sizes): like :func:`int_scalar` but never astronomically large,
    so a missing upper bound shows as a wrong result, not as an out-of-memory kill of the whole run."""
    odd = st.sampled_from([math.nan, math.inf, -math.inf, 2.5, -1.0, 0.0])
    return st.one_of(valid, valid, valid.map(np.int64), valid.map(float), st.integers(-5, 100), odd, junk)


def vector(n: int, elem: st.SearchStrategy) -> st.SearchStrategy:
    """n numbers: valid lists and arrays, lists with any floats or junk, the wrong length, or junk."""
    valid = st.lists(elem, min_size=n, max_size=n)
    return st.one_of(
        valid,
        valid,
        valid.map(np.array),
        st.lists(st.one_of(elem, any_float), min_size=n, max_size=n),
        st.lists(st.one_of(elem, junk), min_size=n, max_size=n),
        st.lists(elem, max_size=n + 2),
        junk,
        any_float,
    )


def real_range(lo: float, hi: float) -> st.SearchStrategy:
    return st.floats(lo, hi, allow_nan=False)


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


def hover_command(env: gym.Env) -> np.ndarray:
    """Hover speeds, or the hover wrench in wrench mode, for ``env``'s nominal params."""
    base = env.unwrapped
    if base.action_mode == "wrench":
        return np.array([0.0, 0.0, base.params.weight, 0.0, 0.0, 0.0])
    return np.full(base.params.n_rotors, base.params.hover_speed)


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


# ----------------------------------------------------------------------------- wrappers
def _wind(t):
    return (1.0, 0.0, 0.0), (0.0, 0.0, 0.0)


def _nan_wind(t):
    return (math.nan, 0.0, 0.0), (0.0, 0.0, 0.0)


time_s = scalar(real_range(0.0, 0.02))
sources = st.one_of(st.none(), st.text(max_size=4), junk)
WRAPPERS: dict[str, tuple[Callable, dict, dict]] = {
    # name: (constructor, required kwargs, optional kwargs)
    "DrydenWind": (
        DrydenWind,
        {},
        {
            "w20": scalar(real_range(0.0, 30.0)),
            "altitude": scalar(real_range(0.1, 100.0)),
            "direction_deg": scalar(real_range(-360.0, 360.0)),
            "include_mean_wind": st.one_of(st.booleans(), junk),
            "airspeed": st.one_of(st.none(), scalar(real_range(0.0, 30.0))),
            "drag_coefficients": vector(3, real_range(0, 3)),
            "areas_m2": vector(3, real_range(0, 1)),
            "air_density": scalar(real_range(0.5, 1.5)),
            "relative_to_body": st.one_of(st.booleans(), junk),
            "source": sources,
        },
    ),
    "MotorFault": (
        MotorFault,
        {},
        {
            "rotor": count_scalar(st.integers(0, 5)),
            "fraction": scalar(real_range(0.0, 1.0)),
            "start": time_s,
            "duration": st.one_of(scalar(real_range(0.0, 10.0)), st.just(math.inf)),
            "source": sources,
        },
    ),
    "PayloadMass": (
        PayloadMass,
        {"start": time_s},
        {
            "duration": scalar(real_range(0.0, 10.0)),
            "mass": scalar(real_range(0.0, 2.0)),
            "com_offset": vector(3, real_range(-0.1, 0.1)),
            "source": sources,
        },
    ),
    "ParameterRandomization": (
        ParameterRandomization,
        {},
        {k: scalar(real_range(0.0, 0.3)) for k in ("mass", "inertia", "k_f", "sigma", "motor_tau")},
    ),
    "WindShear": (
        WindShear,
        {},
        {
            "amplitude": scalar(real_range(0.0, 5.0)),
            "start": time_s,
            "duration": scalar(real_range(0.0, 10.0)),
            "period": scalar(real_range(0.1, 20.0)),
            "source": sources,
        },
    ),
    "WindBlow": (
        WindBlow,
        {},
        {
            "amplitude": scalar(real_range(0.0, 5.0)),
            "start": time_s,
            "duration": scalar(real_range(0.0, 10.0)),
            "period": scalar(real_range(0.1, 20.0)),
            "source": sources,
        },
    ),
    "Payload": (
        Payload,
        {"start": time_s},
        {"duration": scalar(real_range(0.0, 10.0)), "force_z": scalar(real_range(-20.0, 20.0)), "source": sources},
    ),
    "WrenchSchedule": (
        WrenchSchedule,
        {},
        {
            "fn": st.sampled_from([None, _wind, _nan_wind, 3]),
            "table": st.one_of(
                st.none(),
                junk,
                st.lists(st.lists(st.one_of(real_range(0, 1), any_float), min_size=0, max_size=8), max_size=3),
            ),
            "source": sources,
        },
    ),
    "SensorNoise": (
        SensorNoise,
        {},
        {
            "std_x1": vector(6, real_range(0.0, 0.1)),
            "std_x2": vector(6, real_range(0.0, 0.1)),
            "bias_x1": st.one_of(scalar(real_range(-0.1, 0.1)), vector(6, real_range(-0.1, 0.1))),
            "bias_x2": st.one_of(scalar(real_range(-0.1, 0.1)), vector(6, real_range(-0.1, 0.1))),
            "source": sources,
        },
    ),
    "ModelMismatch": (
        ModelMismatch,
        {},
        {
            "mass_factor": scalar(real_range(0.5, 2.0)),
            "inertia_factor": scalar(real_range(0.5, 2.0)),
            "source": sources,
        },
    ),
    "RandomWindAndPayload": (
        RandomWindAndPayload,
        {},
        {
            "max_wind_n": scalar(real_range(0.0, 5.0)),
            "max_payload_n": scalar(real_range(0.0, 10.0)),
            "p": scalar(real_range(0.0, 1.0)),
            "horizon_s": scalar(real_range(0.1, 20.0)),
            "source": sources,
        },
    ),
    "RandomHoverTask": (
        RandomHoverTask,
        {},
        {
            "low": vector(3, real_range(-2.0, 1.0)),
            "high": vector(3, real_range(1.5, 3.0)),
            "max_yaw_rad": scalar(real_range(0.0, 3.0)),
            "start_offset_m": scalar(real_range(0.0, 0.5)),
        },
    ),
}


def _check_wrapper(base: TiltedHexarotorEnv, name: str, data: st.DataObject) -> None:
    cls, required, optional = WRAPPERS[name]
    kwargs = data.draw(st.fixed_dictionaries(required, optional=optional), label="kwargs")
    names = list(inspect.signature(cls).parameters)  # an error may name an argument not passed
    base.reset(seed=0, options=DEFAULT_OPTIONS)
    ok, env = attempt(lambda: cls(base, **kwargs), names)
    if not ok:
        return
    ok, out = attempt(lambda: env.reset(seed=0), names)  # a reset-time error must name the argument too
    if not ok:
        return
    assert_finite(out[0], "observation")
    for _ in range(3):
        ok, out = attempt(lambda: env.step(hover_command(base)), names)  # e.g. a user fn returning NaN
        if not ok:
            return
        _, _, term, trunc, _ = check_step(out, base.params.omega_max)
        if term or trunc:
            break


@pytest.mark.parametrize("name", list(WRAPPERS))
@budget(60)
@given(data=st.data())
def test_wrapper_constructors(speeds_env, name, data):
    _check_wrapper(speeds_env, name, data)


# ----------------------------------------------------------------------------- controllers
feedback_gains = st.one_of(
    st.sampled_from(["default", "paper", "bogus", 3, None]),
    st.builds(lambda kp, kd: FeedbackGains(kp, kd), st.just((9.0,) * 6), st.just((6.0,) * 6)),
)
policy_common = {
    "params": st.sampled_from([None, NOMINAL, HexarotorParams(mass=2.5), {"mass": 2.0}]),
    "control_hz": scalar(real_range(10.0, 2000.0)),
    "control_dt": st.one_of(st.none(), scalar(real_range(5e-4, 0.1))),
    "action_mode": st.sampled_from(["speeds", "wrench", "thrust", None]),
    "dtype": st.sampled_from(
        [np.float64, np.float32, "float32", np.int8, np.uint8, np.complex128, "bogus", None, bool]
    ),
}
CONTROLLERS: dict[str, tuple[Callable, dict]] = {
    "PDPolicy": (PDPolicy, {"gains": feedback_gains, **policy_common}),
    "SMCPolicy": (
        SMCPolicy,
        {
            "gains": st.sampled_from(["default", "bogus", SMCGains(), 3]),
            "feedforward": st.one_of(st.booleans(), junk),
            **policy_common,
        },
    ),
    "ADRCPolicy": (
        ADRCPolicy,
        {
            "gains": feedback_gains,
            "observer_gains": st.sampled_from([None, ObserverGains(), 0.03]),
            "observer": st.sampled_from(["smeso", "linear", "kalman", None]),
            "observer_on_after_s": scalar(real_range(0.0, 5.0)),
            "gravity_prior": st.one_of(st.booleans(), junk),
            **policy_common,
        },
    ),
    "FeedbackGains": (FeedbackGains, {"kp": vector(6, real_range(0.0, 200.0)), "kd": vector(6, real_range(0.0, 50.0))}),
    "ObserverGains": (
        ObserverGains,
        {
            "eps": scalar(real_range(1e-3, 0.1)),
            "k": vector(3, real_range(0.0, 0.1)),
            "coefficients": vector(3, real_range(0.5, 5.0)),
            "substeps": count_scalar(st.integers(1, 4)),
            "boundary_layer": scalar(real_range(1e-4, 0.01)),
        },
    ),
    "SMCGains": (
        SMCGains,
        {
            "kp": vector(6, real_range(0.0, 3000.0)),
            "kd": vector(6, real_range(0.0, 5000.0)),
            "lam": vector(6, real_range(0.1, 30.0)),
            "phi": vector(6, real_range(0.01, 2.0)),
            "switching": st.sampled_from(["sat", "sign", "tanh", None]),
        },
    ),
    "SMESO": (
        SMESO,
        {
            "gains": st.sampled_from([None, ObserverGains(), "x"]),
            "dt": scalar(real_range(1e-4, 0.05)),
            "n_channels": count_scalar(st.integers(1, 12)),
            "angle_channels": st.one_of(st.just((3, 4, 5)), st.lists(st.integers(-2, 8), max_size=3), junk),
        },
    ),
    "LinearESO": (
        LinearESO,
        {
            "gains": st.sampled_from([None, ObserverGains(), "x"]),
            "dt": scalar(real_range(1e-4, 0.05)),
            "n_channels": count_scalar(st.integers(1, 12)),
            "angle_channels": st.one_of(st.just((3, 4, 5)), st.lists(st.integers(-2, 8), max_size=3)),
        },
    ),
}


def _check_controller(name: str, data: st.DataObject) -> None:
    cls, optional = CONTROLLERS[name]
    kwargs = data.draw(st.fixed_dictionaries({}, optional=optional), label="kwargs")
    ok, policy = attempt(lambda: cls(**kwargs), inspect.signature(cls).parameters)
    if ok and hasattr(policy, "predict"):
        obs = np.zeros(30)
        obs[2] = obs[14] = 1.0
        action, _ = policy.predict(obs)
        assert_finite(action, "action")


@pytest.mark.parametrize("name", list(CONTROLLERS))
@budget(80)
@given(data=st.data())
def test_controller_constructors(name, data):
    _check_controller(name, data)


def _near_hover(deltas: list[float]) -> np.ndarray:
    obs = np.zeros(30)
    obs[2] = obs[14] = 1.0
    obs[:12] += deltas[:12]
    obs[12:] += deltas[12:]
    return obs


observations = st.one_of(
    st.lists(real_range(-0.5, 0.5), min_size=30, max_size=30).map(_near_hover),
    hnp.arrays(np.float64, 30),
    hnp.arrays(np.float64, st.sampled_from([(2, 30), (1, 30), (29,), (30, 1), (0, 30)]), elements=real_range(-1, 1)),
    st.lists(st.one_of(real_range(-1, 1), junk), min_size=30, max_size=30),
    hnp.arrays(np.complex128, 30, elements=st.just(1 + 1j)),
    junk,
)
episode_starts = st.one_of(
    st.none(), st.booleans(), st.lists(st.booleans(), max_size=3), st.just(np.array([True, False])), junk
)
POLICIES = [(n, m) for n in ("PDPolicy", "SMCPolicy", "ADRCPolicy") for m in ("speeds", "wrench")]


def _check_predict(name: str, mode: str, obs: Any, episode_start: Any) -> None:
    policy = CONTROLLERS[name][0](action_mode=mode)
    ok, out = attempt(lambda: policy.predict(obs, episode_start=episode_start), ["observation", "episode_start"])
    if ok:
        action = np.asarray(out[0])
        assert_finite(action, "action")
        if mode == "speeds":
            assert np.all((action >= 0) & (action <= NOMINAL.omega_max)), f"speeds outside [0, omega_max]: {action}"


@pytest.mark.parametrize(("name", "mode"), list(POLICIES))
@budget(150)
@given(obs=observations, episode_start=episode_starts)
def test_controller_predict(name, mode, obs, episode_start):
    _check_predict(name, mode, obs, episode_start)


# ----------------------------------------------------------------------------- ResidualPolicy.load
@pytest.fixture(scope="module")
def checkpoint_dir(tmp_path_factory):
    pytest.importorskip("stable_baselines3")
    from hexa_gym.rl import SHIPPED_CHECKPOINT, ResidualPolicy

    folder = tmp_path_factory.mktemp("checkpoints")
    ResidualPolicy.load()  # imports torch and SB3 once, outside the timed examples
    return folder, SHIPPED_CHECKPOINT.read_bytes(), json.loads(SHIPPED_CHECKPOINT.with_suffix(".json").read_text())


config_fields = st.fixed_dictionaries(
    {},
    optional={
        "scale": vector(6, real_range(0.1, 10.0)),
        "repeat": count_scalar(st.integers(1, 10)),
        "integral_tau_s": scalar(real_range(0.1, 10.0)),
        "clip": scalar(real_range(1.0, 20.0)),
        "action_penalty": scalar(real_range(0.0, 2.0)),
        "position_scale_m": scalar(real_range(0.01, 1.0)),
        "bogus_field": st.integers(),
    },
)
json_values = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(), st.floats(allow_nan=False), st.text(max_size=4)),
    lambda inner: st.one_of(st.lists(inner, max_size=3), st.dictionaries(st.text(max_size=4), inner, max_size=3)),
    max_leaves=6,
)


def _jsonable(value: Any) -> Any:
    """What a user's JSON writer would do with numpy values and other odd types."""
    if isinstance(value, np.ndarray | np.generic):
        return value.tolist()
    return str(value)


@budget(30)
@given(
    zip_kind=st.sampled_from(["shipped", "shipped", "shipped", "empty", "truncated", "garbage"]),
    metadata=st.one_of(
        st.fixed_dictionaries(
            {"config": config_fields}, optional={"base": st.sampled_from(["pd", "smc", "adrc", "x", 3, None])}
        ),
        json_values,
    ),
)
def test_residual_policy_load(checkpoint_dir, zip_kind, metadata):
    from hexa_gym.rl import ResidualPolicy

    folder, shipped, _ = checkpoint_dir
    path = folder / "fuzz.zip"
    payload = {
        "shipped": shipped,
        "empty": b"",
        "truncated": shipped[: len(shipped) // 2],
        "garbage": b"PK\x03\x04junk",
    }
    path.write_bytes(payload[zip_kind])
    path.with_suffix(".json").write_text(json.dumps(metadata, default=_jsonable))
    ok, policy = attempt(lambda: ResidualPolicy.load(path), [str(path), str(path.with_suffix(".json"))])
    if ok:
        action, _ = policy.predict(_near_hover([0.0] * 30))
        assert_finite(action, "action")


@budget(50)
@given(path=st.one_of(st.text(max_size=12), st.integers(), junk, st.just(""), st.just("\x00.zip")))
def test_residual_policy_load_paths(checkpoint_dir, path):
    from hexa_gym.rl import ResidualPolicy

    try:
        ok, _ = attempt(lambda: ResidualPolicy.load(path), ["path", str(path)])
    except FileNotFoundError as exc:  # the documented error for a missing file, naming it
        assert ".zip" in str(exc) or ".json" in str(exc)
        return
    assert not ok or path is None  # nothing but None (the shipped checkpoint) loads from a random name


# ----------------------------------------------------------------------------- regressions of other branches
def test_observer_gains_accept_numpy_scalars():
    # issue 11 #5: controllers/gains.py checks isinstance(eps, (int, float)), which np.float32 is not
    # (fix: hexa_gym.validation.positive("eps", eps, "s"), as HexarotorParams does).
    gains = ObserverGains(eps=np.float32(0.03), boundary_layer=np.float64(1e-3), substeps=np.int64(2))
    # the linear gains are beta_j = a_j / eps^j with the default a = (3, 3, 1)
    np.testing.assert_allclose(gains.beta, [3 / 0.03, 3 / 0.03**2, 1 / 0.03**3], rtol=1e-6)
