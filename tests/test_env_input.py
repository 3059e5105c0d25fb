"""TiltedHexarotor-v0: bad input (actions, constructor arguments, tasks, initial states) raises clear errors; odd but
valid input (huge or numpy-scalar values, reward-weight mappings) works."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from hexa_gym.envs.tilted_hexarotor import GROUND_CLEARANCE, TiltedHexarotorEnv
from hexa_gym.model.params import HexarotorParams
from hexa_gym.task.trajectories import Hover


@pytest.fixture
def env():
    e = TiltedHexarotorEnv(duration=60.0)
    yield e
    e.close()


def test_out_of_range_speeds_are_clipped_and_counted(env, params):
    env.reset(seed=0)
    action = np.full(6, params.hover_speed)
    action[1], action[4] = 5000.0, -10.0
    _, _, _, _, info = env.step(action)
    assert info["n_clipped"] == 2
    np.testing.assert_array_equal(info["saturated"], [False, True, False, False, True, False])
    assert info["rotor_commands"][1] == params.omega_max and info["rotor_commands"][4] == 0.0


@pytest.mark.parametrize(
    ("action", "match"),
    [
        (np.array([np.nan, 1, 1, 1, 1, 1]), r"entries \[0\] are NaN or inf"),
        (np.array([1, 1, 1, np.inf, 1, 1]), r"entries \[3\] are NaN or inf"),
        (np.ones(5), r"shape \(6,\)"),
        (np.ones((1, 6)), r"shape \(6,\)"),
    ],
    ids=["nan", "inf", "short", "batched"],
)
def test_bad_actions_raise(env, action, match):
    env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        env.step(action)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"physics_hz": 1000, "control_hz": 300}, "must be a multiple of control_hz"),
        ({"physics_hz": -5}, r"physics_hz must be an integer in \[1, 10000\] Hz"),
        ({"action_mode": "thrust"}, "action_mode must be"),
        ({"render_mode": "video"}, "render_mode must be"),
        ({"duration": -1.0}, "duration must be"),
        ({"initial_state": "moon"}, "initial_state must be"),
        ({"initial_state": {"speed": 1}}, "unknown keys"),
        ({"max_tilt_deg": 120}, "max_tilt_deg"),
        ({"bounds": ((1, -1), (0, 1), (0, 1))}, "bounds"),
    ],
    ids=lambda v: str(v),
)
def test_bad_constructor_arguments_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        TiltedHexarotorEnv(**kwargs)


def test_bad_params_and_task_raise():
    with pytest.raises(TypeError, match="HexarotorParams"):
        TiltedHexarotorEnv(params={"mass": 2.0})
    with pytest.raises(TypeError, match="sample"):
        TiltedHexarotorEnv(task=(0, 0, 1))
    with pytest.raises(ValueError, match="mass must be"):
        TiltedHexarotorEnv(params=HexarotorParams(mass=-2.0))


def test_rate_mismatch_message_names_the_nearest_multiples_without_listing_divisors():
    # 7 * 1428 = 9996 and 7 * 1429 = 10003 bracket 10000 Hz; a 1e9 Hz physics rate is beyond the limit.
    with pytest.raises(ValueError, match=r"physics_hz=9996 or 10003$"):
        TiltedHexarotorEnv(physics_hz=10_000, control_hz=7)
    with pytest.raises(ValueError, match=r"physics_hz must be an integer in \[1, 10000\] Hz, got 1000000000"):
        gym.make("TiltedHexarotor-v0", physics_hz=10**9, control_hz=7)
    with pytest.raises(ValueError, match=r"control_hz must be an integer in \[1, 1000\]"):
        TiltedHexarotorEnv(physics_hz=1000, control_hz=2000)


def test_huge_finite_speeds_are_clipped_to_the_box_and_the_motor_lag_follows(env, params):
    env.reset(seed=0)
    _, reward, term, _, info = env.step(np.full(6, 1e308))
    assert info["n_clipped"] == 6 and not term and np.isfinite(reward)
    np.testing.assert_array_equal(info["rotor_commands"], params.omega_max)
    # a held command c: w = c + (w0 - c) exp(-T / tau_up) over one control period T
    expected = params.omega_max + (params.hover_speed - params.omega_max) * np.exp(-env.control_dt / params.tau_up)
    np.testing.assert_allclose(info["rotor_speeds"], expected, rtol=1e-12)
    _, _, _, _, info = env.step(np.full(6, -1e308))
    np.testing.assert_array_equal(info["rotor_commands"], 0.0)


def test_huge_wrench_is_bounded_to_the_action_box_before_allocation(params):
    big = TiltedHexarotorEnv(action_mode="wrench")
    boxed = TiltedHexarotorEnv(action_mode="wrench")
    big.reset(seed=0)
    boxed.reset(seed=0)
    obs, reward, term, _, info = big.step([1e308, -1e308] * 3)
    high = boxed.action_space.high.astype(np.float64)
    obs_b, reward_b, _, _, info_b = boxed.step(high * [1, -1, 1, -1, 1, -1])
    assert not term and info["crash_reason"] is None
    assert np.all(np.isfinite(obs)) and np.isfinite(reward)
    assert np.all((0.0 <= info["rotor_commands"]) & (info["rotor_commands"] <= params.omega_max))
    np.testing.assert_array_equal(info["rotor_commands"], info_b["rotor_commands"])
    np.testing.assert_array_equal(obs, obs_b)
    big.close()
    boxed.close()


@pytest.mark.parametrize(
    "action",
    [np.full(6, 650 + 1j), np.ones(6, dtype=bool), np.array(["650"] * 6), [650.0, None, 650.0, 650.0, 650.0, 650.0]],
    ids=["complex", "bool", "str", "none"],
)
def test_non_real_actions_raise_type_error(env, action):
    env.reset(seed=0)
    with pytest.raises(TypeError, match="action must hold real numbers"):
        env.step(action)


def test_numpy_scalars_are_numbers_everywhere(hover_action):
    env = TiltedHexarotorEnv(
        duration=np.float32(0.1),
        physics_hz=np.int64(1000),
        control_hz=np.int32(250),
        max_tilt_deg=np.float64(45.0),
        params=HexarotorParams(mass=np.float32(2.0), n_rotors=np.int64(6)),
    )
    assert type(env.duration) is float and type(env.params.mass) is float
    env.reset(seed=0)
    flags = [env.step(np.full(6, env.params.hover_speed))[3] for _ in range(25)]  # 0.1 s at 250 Hz: 25 steps
    assert flags == [False] * 24 + [True]
    env.close()
    env = gym.make("TiltedHexarotor-v0", duration=np.int64(3))
    assert env.unwrapped.duration == 3.0
    env.close()


def test_reward_weights_mapping_is_accepted_and_bad_weights_rejected(hover_action):
    from hexa_gym.task.reward import RewardWeights

    env = TiltedHexarotorEnv(reward_weights={"alive": 2.5})
    assert env.reward_weights == RewardWeights(alive=2.5)
    env.reset(seed=0)
    _, reward, *_ = env.step(hover_action)
    np.testing.assert_allclose(reward, 2.5, atol=1e-6)  # at the reference: the alive bonus only
    env.close()
    with pytest.raises(ValueError, match=r"reward_weights has unknown keys \['alive_bonus'\]"):
        TiltedHexarotorEnv(reward_weights={"alive_bonus": 1.0})
    with pytest.raises(TypeError, match="reward_weights must be a RewardWeights or a mapping"):
        TiltedHexarotorEnv(reward_weights=[1.0])
    with pytest.raises(ValueError, match=r"RewardWeights.position must be a number in \[0, 1e\+06\], got nan"):
        RewardWeights(position=float("nan"))
    with pytest.raises(ValueError, match=r"RewardWeights.alive must be a number in \[0, 1e\+06\], got inf"):
        RewardWeights(alive=float("inf"))
    with pytest.raises(TypeError, match="RewardWeights.crash"):
        RewardWeights(crash=True)


class _NoneTask:
    def sample(self, t):
        return None


class _NaNAfter:
    """A hover whose yaw reference turns NaN from ``t_bad`` s on."""

    def __init__(self, t_bad):
        self.t_bad = t_bad

    def sample(self, t):
        from hexa_gym.task.trajectories import Reference

        return Reference(np.array([0.0, 0.0, 1.0, 0.0, 0.0, np.nan if t >= self.t_bad else 0.0]))


def test_bad_task_references_raise_instead_of_nan_observations(hover_action):
    with pytest.raises(TypeError, match=r"task.sample\(0.0\) must return a Reference.*got NoneType"):
        TiltedHexarotorEnv(task=_NoneTask())
    with pytest.raises(ValueError, match=r"task.sample\(0.0\) returned a Reference with NaN or inf in pose\[5\]"):
        TiltedHexarotorEnv(task=_NaNAfter(0.0))
    env = TiltedHexarotorEnv(task=_NaNAfter(0.01))  # third control step, t = 0.012 s
    env.reset(seed=0)
    env.step(hover_action)
    env.step(hover_action)
    with pytest.raises(ValueError, match=r"task.sample\(0.012\) returned a Reference with NaN or inf in pose\[5\]"):
        env.step(hover_action)
    env.close()


@pytest.mark.parametrize(
    ("spec", "error", "match"),
    [
        ({"position": [0, 0, 0.05]}, ValueError, "below the ground"),
        ({"position": [0, 0, "1"]}, TypeError, r"initial_state\['position'\].*real numbers"),
        ({"euler": [0, 0]}, ValueError, r"initial_state\['euler'\].*shape \(3,\)"),
        ({"velocity": [0, np.nan, 0]}, ValueError, r"initial_state\['velocity'\].*finite"),
        ({"rotor_speeds": [600.0] * 5}, ValueError, r"initial_state\['rotor_speeds'\].*shape \(6,\)"),
        ({"rotor_speeds": [-1.0] * 6}, ValueError, r"initial_state\['rotor_speeds'\].*>= 0"),
        ({"rotor_speeds": "idle"}, ValueError, r"'hover', 'zero'"),
        ({"position": [50.0, 0, 1]}, ValueError, "outside bounds"),
    ],
    ids=["below-ground", "str", "short", "nan", "few-speeds", "negative", "unknown-str", "out-of-bounds"],
)
def test_bad_initial_states_are_rejected_at_construction(spec, error, match):
    with pytest.raises(error, match=match):
        gym.make("TiltedHexarotor-v0", initial_state=spec)
    env = TiltedHexarotorEnv()
    with pytest.raises(error, match=match):  # and through reset options, before anything changes
        env.reset(options={"initial_state": spec})
    assert env.initial_state == "air"
    env.close()


def test_air_start_below_the_ground_is_rejected():
    with pytest.raises(ValueError, match=r"'air' .* starts at z = 0.0 m, below the ground"):
        TiltedHexarotorEnv(task=Hover((0.0, 0.0, 0.0)))


def test_init_noise_never_starts_inside_the_ground():
    env = TiltedHexarotorEnv(task=Hover((0.0, 0.0, GROUND_CLEARANCE)), init_noise=(0.5, 0.0))
    heights = [env.reset(seed=s)[0][2] for s in range(20)]
    assert min(heights) == GROUND_CLEARANCE and max(heights) > GROUND_CLEARANCE
    env.close()


def test_rotor_commands_clip_count_and_flag_the_rotors_at_a_limit(params):
    from hexa_gym.model.allocation import Allocator
    from hexa_gym.task.actions import action_space, rotor_commands

    alloc, w_max = Allocator(params), params.omega_max
    box = list(zip(*(b.tolist() for b in (action_space(params, "wrench").low, action_space(params, "wrench").high))))
    h = params.hover_speed
    assert rotor_commands([h] * 6, "speeds", w_max, box, alloc) == ([h] * 6, 0, None)  # none at a limit: no array
    cmd, n, sat = rotor_commands([h, -3.0, h, 1e9, h, w_max], "speeds", w_max, box, alloc)
    assert cmd == [h, 0.0, h, w_max, h, w_max] and n == 2  # w_max itself is not clipped, but sits at the limit
    np.testing.assert_array_equal(sat, [False, True, False, True, False, True])
    cmd, n, sat = rotor_commands([0.0, 0.0, params.mass * params.g, 0.0, 0.0, 0.0], "wrench", w_max, box, alloc)
    np.testing.assert_allclose(cmd, h, rtol=1e-9)  # the hover wrench is the hover speeds (eq. 39)
    assert n == 0 and sat is None
    cmd, n, sat = rotor_commands([0.0, 0.0, 1e9, 0.0, 0.0, 0.0], "wrench", w_max, box, alloc)
    np.testing.assert_allclose(cmd, w_max)  # clipped to the box, then every rotor at full speed
    assert n == 6 and sat.all()
