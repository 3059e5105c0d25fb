"""The two-engine contract: the PyBullet env and the vector engine are one model (issue 18 item 5, issue 23).

Every constructor argument, with valid values and each invalid class, goes to both engines: both accept it or
both raise the same exception type with the same message (the task layer checks it once, for both). Accepted
arguments give the same info keys, the same start (noise included, the same seeded stream) and, in both action
modes, the same first 50 steps to 1e-9 while airborne. ``render_mode`` is the documented difference: the vector
engine does not render.
"""

from __future__ import annotations

import numpy as np
import pytest
from engine_pair import build_both, close_both, reset_both, step_both
from numpy.testing import assert_allclose

from hexa_gym.model.params import GROUND_CLEARANCE, HexarotorParams
from hexa_gym.task.info import INFO_KEYS
from hexa_gym.task.reward import RewardWeights
from hexa_gym.task.trajectories import Hover, Lemniscate

P = HexarotorParams()

VALID = {
    "task": [Hover((1.0, -1.0, 2.0)), Lemniscate(origin=(0.0, 0.0, 1.0))],
    "duration": [2.0, np.float32(2.0), np.int64(3), 1],
    "initial_state": ["air", "ground", {"position": [0.5, 0.0, 1.5], "euler": [0.1, 0.0, 0.2]}],
    "physics_hz": [1000, np.int64(500), 240],
    "control_hz": [250, np.int32(100)],
    "params": [None, HexarotorParams(mass=2.4)],
    "action_mode": ["speeds", "wrench"],
    "reward_weights": [None, RewardWeights(alive=2.0), {"effort": 0.5}],
    "max_tilt_deg": [45.0, np.float32(30.0), 90],
    "bounds": [((-5.0, 5.0), (-5.0, 5.0), (-1.0, 10.0)), np.array([[-3, 3], [-3, 3], [-1, 4]])],
    "init_noise": [(0.05, 0.0), (0.0, 0.1), np.array([0.02, 0.05], np.float32)],
}

INVALID = {
    "task": [5, "hover"],
    "duration": [0, -1.0, np.nan, np.inf, "2", True, 1j],
    "initial_state": [
        "sky",
        5,
        {"altitude": 1.0},
        {"position": [15.0, 0.0, 1.0]},
        {"position": [0.0, 0.0, 0.01]},
        {"position": [0.0, np.nan, 1.0]},
        {"rotor_speeds": [-1.0] * 6},
        {"velocity": [1j, 0, 0]},
    ],  # fmt: skip
    "physics_hz": [20_000, 0, -1000, True, 1000.0, "1000", np.float64(1000)],
    "control_hz": [0, 300, 2000, True, 250.5],
    "params": ["x", {"mass": 2.0}],
    "action_mode": ["rpm", 3, None],
    "reward_weights": ["x", 5, {"speed": 1.0}, {"alive": -1.0}, {"alive": "x"}],
    "max_tilt_deg": [0, 91.0, np.nan, "x", True, 1j],
    "bounds": [((1.0, -1.0), (-1, 1), (-1, 5)), ((-1, 1), (-1, 1)), "x", [[-1j, 1], [-1, 1], [-1, 5]]],
    "init_noise": [(0.0, 4.0), (-0.1, 0.0), (np.nan, 0.0), (0.1,), "x"],
}


def _ids(value):
    return repr(value)[:40]


def _both_or_neither(kwargs):
    single, vector, e1, e2 = build_both(**kwargs)
    try:
        if e1 is None and e2 is None:
            return single, vector
        assert e1 is not None and e2 is not None, f"only one engine raised: {e1!r} / {e2!r}"
        assert type(e1) is type(e2), (e1, e2)
        assert str(e1) == str(e2)
        return None, None
    except BaseException:
        close_both(single, vector)
        raise


@pytest.mark.parametrize(("name", "value"), [(k, v) for k, vs in INVALID.items() for v in vs], ids=lambda v: _ids(v))
def test_an_invalid_argument_raises_the_same_error_in_both_engines(name, value):
    single, vector, e1, e2 = build_both(**{name: value})
    close_both(single, vector)
    assert e1 is not None, f"the PyBullet env accepted {name}={value!r}"
    assert e2 is not None, f"the vector env accepted {name}={value!r}"
    assert (type(e1), str(e1)) == (type(e2), str(e2))
    assert name.split("_")[0] in str(e1) or name in str(e1)


def _kwargs(name, value):
    kwargs = {name: value}
    if name == "physics_hz" and value == 240:
        kwargs["control_hz"] = 240
    if name == "control_hz" and value == 100:
        kwargs["physics_hz"] = 1000
    return kwargs


def _action(mode, k, rng, lift):
    if mode == "speeds":
        return P.hover_speed * lift + rng.uniform(-20.0, 20.0, 6)
    return np.array([0.0, 0.0, P.mass * P.g * lift, 0.0, 0.0, 0.0]) + rng.uniform(-0.5, 0.5, 6)


def _fly_both(kwargs, mode, seed=0, steps=50):
    single, vector = _both_or_neither({**kwargs, "action_mode": mode})
    try:
        o1, o2, i1, i2 = reset_both(single, vector, seed)
        assert set(i1) == set(INFO_KEYS)
        assert set(i2) == set(INFO_KEYS) | {f"_{k}" for k in INFO_KEYS}
        assert_allclose(o2, o1, atol=1e-12, err_msg="start")
        rng = np.random.default_rng(seed)
        lift = 1.3 if o1[2] < 0.5 else 1.0  # from the ground: climb
        for k in range(steps):
            (s_obs, s_r, s_term, s_trunc, s_info), (v_obs, v_r, v_term, v_trunc, v_info) = step_both(
                single, vector, _action(mode, k, rng, lift)
            )
            assert set(v_info) == set(s_info)
            if min(s_obs[2], v_obs[2]) < GROUND_CLEARANCE + 0.01:  # in contact: each engine's own ground model
                break
            if s_term or v_term or s_trunc or v_trunc:
                assert (s_term, s_trunc) == (v_term, v_trunc), f"step {k}"
                break
            assert_allclose(v_obs, s_obs, atol=1e-9, err_msg=f"step {k}")
            assert v_r == pytest.approx(s_r, abs=1e-9)
            for key in ("rotor_speeds", "rotor_commands", "thrusts", "external_force_world", "n_clipped"):
                assert_allclose(v_info[key], s_info[key], atol=1e-9, err_msg=f"{key} at step {k}")
            np.testing.assert_array_equal(v_info["saturated"], s_info["saturated"])
        return k + 1
    finally:
        close_both(single, vector)


@pytest.mark.parametrize("mode", ["speeds", "wrench"])
@pytest.mark.parametrize(
    ("name", "value"), [(k, v) for k, vs in VALID.items() for v in vs if k != "action_mode"], ids=lambda v: _ids(v)
)
def test_a_valid_argument_gives_the_same_start_info_and_first_50_steps(name, value, mode):
    compared = _fly_both(_kwargs(name, value), mode)
    assert compared == 50 or value == "ground"  # airborne all along (a ground start compares up to contact)


@pytest.mark.parametrize("mode", ["speeds", "wrench"])
@pytest.mark.parametrize("initial_state", ["air", "ground", {"position": [0.0, 0.0, 2.0], "euler": [0.2, -0.1, 1.0]}])
@pytest.mark.parametrize("init_noise", [(0.0, 0.0), (0.05, 0.1)])
def test_every_start_with_and_without_noise_is_the_same_in_both_engines(initial_state, init_noise, mode):
    compared = [
        _fly_both({"initial_state": initial_state, "init_noise": init_noise}, mode, seed=s, steps=20) for s in (0, 7)
    ]
    if initial_state != "ground":
        assert compared == [20, 20]  # airborne all along


def test_noisy_ground_starts_stay_above_the_clearance_in_both_engines():
    """init_noise = (0.05 m, 0) on a ground start: the height noise is clamped at the ground (issue 18 item 2)."""
    single, vector = _both_or_neither({"initial_state": "ground", "init_noise": (0.05, 0.0)})
    lowest = []
    for seed in range(16):
        o1, o2, _, _ = reset_both(single, vector, seed)
        assert_allclose(o2, o1, atol=1e-12)
        lowest.append(o1[2])
    close_both(single, vector)
    assert min(lowest) == pytest.approx(0.1)  # clamped, some seeds draw below
    assert any(z > 0.1 for z in lowest)


def test_a_wrench_action_outside_the_box_is_clipped_before_allocation_in_both_engines():
    """[0, 0, 21, 40, 0, 0]: the torque is clipped to the box, then allocated (issue 18 item 1)."""
    single, vector = _both_or_neither({"action_mode": "wrench"})
    reset_both(single, vector)
    (_, _, _, _, i1), (_, _, _, _, i2) = step_both(single, vector, [0.0, 0.0, 21.0, 40.0, 0.0, 0.0])
    close_both(single, vector)
    assert_allclose(i2["rotor_commands"], i1["rotor_commands"], atol=1e-9)
    assert i1["saturated"].any() and i1["n_clipped"] == i2["n_clipped"] > 0


@pytest.mark.parametrize("action", [np.full(6, 1j), [1.0] * 5, [np.nan] * 6, ["a"] * 6, [True] * 6])
def test_a_bad_action_raises_the_same_error_type_in_both_engines(action):
    single, vector = _both_or_neither({})
    reset_both(single, vector)
    errors = []
    for env, a in ((single, np.asarray(action)), (vector, np.asarray(action)[None])):
        with pytest.raises((TypeError, ValueError)) as info:
            env.step(a)
        errors.append(info.type)
    close_both(single, vector)
    assert errors[0] is errors[1]


def test_both_engines_refuse_use_after_close_with_the_same_message():
    single, vector = _both_or_neither({})
    reset_both(single, vector)
    close_both(single, vector)
    messages = []
    for env, a in ((single, np.zeros(6)), (vector, np.zeros((1, 6)))):
        with pytest.raises(RuntimeError, match="env is closed") as info:
            env.reset(seed=0)
        messages.append(str(info.value))
        with pytest.raises(RuntimeError, match="env is closed") as info:
            env.step(a)
        messages.append(str(info.value))
    assert len(set(messages)) == 1


def test_render_mode_is_the_documented_difference():
    single, vector, e1, e2 = build_both(render_mode="rgb_array")
    close_both(single, vector)
    assert e1 is None and isinstance(e2, ValueError) and "no rendering" in str(e2)
