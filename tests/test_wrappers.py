"""Disturbance wrappers on the toy env of ``toy_env.py``, which implements only the protocol."""

from __future__ import annotations

import doctest
import math

import gymnasium as gym
import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from toy_env import ToyPointMassEnv

from hexa_gym.disturbances.schedules import payload_force, wind_blow_force, wind_shear_force
from hexa_gym.model.params import GRAVITY
from hexa_gym.task.observation import X1, X2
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

ALL_WRAPPERS = {
    "WindShear": lambda env: WindShear(env),
    "WindBlow": lambda env: WindBlow(env),
    "Payload": lambda env: Payload(env, start=0.5),
    "PayloadMass": lambda env: PayloadMass(env, start=0.5),
    "WrenchSchedule": lambda env: WrenchSchedule(env, table=[(0.0, (1.0, 0.0, 0.0))]),
    "DrydenWind": lambda env: DrydenWind(env),
    "SensorNoise": lambda env: SensorNoise(env),
    "ParameterRandomization": lambda env: ParameterRandomization(env, mass=0.1, inertia=0.2),
    "MotorFault": lambda env: MotorFault(env, rotor=1, fraction=0.3, start=0.5),
}


def run(env: gym.Env, n: int, seed: int = 0) -> list[dict]:
    """Reset with ``seed``, hold the toy's nominal hover command for ``n`` steps, return the infos."""
    _, info = env.reset(seed=seed)
    infos = [info]
    for _ in range(n):
        infos.append(env.step(env.unwrapped.hover_action())[4])
    return infos


def step_starting_at(infos: list[dict], dt: float, t: float) -> dict:
    """Info of the step that starts at time ``t`` (``infos[0]`` is the reset info)."""
    return infos[int(round(t / dt)) + 1]


# ------------------------------------------------------------------------ schedules vs. equations
@pytest.mark.parametrize(
    ("t", "expected"),
    [
        (30.0, (0.0, 0.0)),  # before the window
        (32.0, (-0.5, -0.5)),  # cos(16) < 0, sin(16) < 0
        (40.0, (0.5, 0.5)),  # cos(20) > 0, sin(20) > 0
        (44.0, (-0.5, -0.5)),  # cos(22) = -1.000, sin(22) = -0.009
        (46.0, (0.0, 0.0)),  # after the window
    ],
    ids=["t30", "t32", "t40", "t44", "t46"],
)
def test_wind_shear_matches_eq41(t: float, expected: tuple[float, float]) -> None:
    inside = 31.0 <= t <= 45.0
    closed_form = (0.5 * np.sign(math.cos(t / 2)), 0.5 * np.sign(math.sin(t / 2))) if inside else (0.0, 0.0)
    assert_allclose(closed_form, expected)
    assert_allclose(wind_shear_force(t), [*closed_form, 0.0])


@pytest.mark.parametrize("t", [21.0, 22.0, 25.0, 32.0, 33.0], ids=lambda t: f"t{t:g}")
def test_wind_blow_matches_eq42(t: float) -> None:
    inside = 22.0 <= t <= 32.0
    expected = [0.5 * math.cos(t / 2), 0.5 * math.sin(t / 2), 0.0] if inside else [0.0, 0.0, 0.0]
    assert_allclose(wind_blow_force(t), expected)


@pytest.mark.parametrize(("t", "fz"), [(9.9, 0.0), (10.0, -5.0), (21.9, -5.0), (22.1, 0.0)])
def test_payload_is_minus_5_newton_for_12_s(t: float, fz: float) -> None:
    assert_allclose(payload_force(t, start=10.0), [0.0, 0.0, fz])


def test_equations_accept_an_array_of_times() -> None:
    t = np.linspace(0.0, 50.0, 1001).reshape(7, 143)[:, :140]  # any shape
    for fn, kw in ((wind_shear_force, {}), (wind_blow_force, {"amplitude": 0.3}), (payload_force, {"start": 10.0})):
        batch = fn(t, **kw)
        assert batch.shape == t.shape + (3,)
        expected = np.array([[fn(float(ti), **kw) for ti in row] for row in t])
        assert_array_equal(batch, expected)
    # closed form of eq. 42 on a grid inside its window
    tt = np.linspace(22.0, 32.0, 50)
    assert_allclose(wind_blow_force(tt)[:, :2], 0.5 * np.stack([np.cos(tt / 2), np.sin(tt / 2)], axis=1))


def test_equations_take_one_episode_per_vehicle() -> None:
    """Per-vehicle amplitudes (N,) stay per vehicle even for N = 2; per-axis amplitudes need an axis beyond t's."""
    t = np.array([32.0, 32.0])
    per_vehicle = wind_blow_force(t, amplitude=np.array([1.0, 3.0]))
    assert_allclose(per_vehicle[1], wind_blow_force(32.0, amplitude=3.0))
    assert_allclose(per_vehicle[0], wind_blow_force(32.0, amplitude=1.0))
    per_axis = wind_shear_force(t, amplitude=np.array([[1.0, 2.0], [3.0, 4.0]]), phase=np.array([0.0, math.pi]))
    assert_allclose(per_axis[0, :2], [1.0 * np.sign(np.cos(16.0)), 2.0 * np.sign(np.sin(16.0))])
    assert_allclose(per_axis[1, :2], [3.0 * np.sign(np.cos(16.0 + math.pi)), 4.0 * np.sign(np.sin(16.0 + math.pi))])
    assert_allclose(payload_force(12.0, start=10.0, force_z=np.array([-1.0, -2.0]))[:, 2], [-1.0, -2.0])
    assert_array_equal(wind_shear_force(np.array([np.nan, 40.0]))[0], np.zeros(3))  # no window at t = NaN


def test_wrappers_apply_the_equations_at_the_step_start_time() -> None:
    dt = 0.25
    env = Payload(WindBlow(WindShear(ToyPointMassEnv(dt))), start=10.0)
    infos = run(env, int(47 / dt))
    for t in (10.0, 22.0, 25.0, 30.0, 32.0, 40.0, 46.0):
        info = step_starting_at(infos, dt, t)
        expected = wind_shear_force(t) + wind_blow_force(t) + payload_force(t, start=10.0)
        assert_allclose(info["disturbance"]["force_world"], expected, atol=1e-12)
        assert_allclose(info["disturbance"]["sources"]["WindShear"]["force_world"], wind_shear_force(t))
        assert_allclose(info["external_force_world"], expected, atol=1e-12)


def test_scaled_shear_parameters() -> None:
    f = wind_shear_force(1.0, amplitude=2.0, start=0.0, duration=2.0, period=4.0)  # w = pi/2
    assert_allclose(f, [2.0 * np.sign(math.cos(math.pi / 2)), 2.0, 0.0])


# ------------------------------------------------------------------------ physics: F / m
def test_acceleration_jump_equals_force_over_mass() -> None:
    dt = 0.01
    force = np.array([1.0, -0.5, 2.0])
    env = WrenchSchedule(ToyPointMassEnv(dt), table=[(0.5, force)])
    env.reset(seed=0)
    acc = []
    for _ in range(100):
        env.step(env.unwrapped.hover_action())
        acc.append(env.unwrapped.last_acceleration[:3].copy())
    jump = acc[50] - acc[49]  # the step starting at 0.50 s is the first with the force
    assert_allclose(jump, force / env.unwrapped.params.mass, rtol=1e-9)
    assert_allclose(acc[49], 0.0, atol=1e-12)


def test_payload_mass_changes_true_mass_and_adds_com_torque() -> None:
    dt = 0.01
    toy = ToyPointMassEnv(dt)
    m = toy.params.mass
    mp = 5.0 / GRAVITY
    env = PayloadMass(toy, start=0.5, duration=0.3, com_offset=(0.1, 0.0, 0.0))
    infos = run(env, 100)
    loaded = step_starting_at(infos, dt, 0.5)
    assert_allclose(loaded["disturbance"]["sources"]["PayloadMass"]["added_mass_kg"], mp)
    assert_allclose(loaded["disturbance"]["sources"]["PayloadMass"]["gravity_force_world"], [0, 0, -5.0])
    # level attitude at onset: r x (0, 0, -m_p g) = (0.1, 0, 0) x (0, 0, -5) = (0, 0.5, 0) N m (nose down)
    assert_allclose(loaded["disturbance"]["torque_body"], [0.0, 0.5, 0.0], atol=1e-12)
    assert step_starting_at(infos, dt, 0.49)["disturbance"]["sources"]["PayloadMass"]["added_mass_kg"] == 0.0
    assert toy.true_params == toy.params  # load taken off at the end of the window
    assert toy.params.mass == m  # nominal untouched


def test_payload_mass_acceleration_is_weight_over_total_mass() -> None:
    toy = ToyPointMassEnv(0.01)
    env = PayloadMass(toy, start=0.1, duration=1.0)
    env.reset(seed=0)
    for _ in range(20):
        env.step(toy.hover_action())
    m, mp = toy.params.mass, 5.0 / GRAVITY
    assert_allclose(toy.true_params.mass, m + mp)
    assert_allclose(toy.last_acceleration[2], m * GRAVITY / (m + mp) - GRAVITY, rtol=1e-12)


# ------------------------------------------------------------------------ stacking
def test_stacked_wrappers_sum_their_forces() -> None:
    dt = 0.5
    env = WindBlow(WindShear(ToyPointMassEnv(dt), start=0.0), start=0.0, duration=100.0)
    env = WindShear(env, amplitude=0.2, start=0.0)  # a second shear gets its own source name
    infos = run(env, 20)
    t = 5.0
    info = step_starting_at(infos, dt, t)
    shear = wind_shear_force(t, start=0.0)
    expected = shear + wind_blow_force(t, start=0.0, duration=100.0) + 0.4 * shear
    assert set(info["disturbance"]["sources"]) == {"WindShear", "WindBlow", "WindShear#2"}
    assert_allclose(info["disturbance"]["force_world"], expected)
    assert_allclose(info["external_force_world"], expected)
    assert_allclose(env.unwrapped.external_wrench[0], infos[-1]["disturbance"]["force_world"])


@pytest.mark.parametrize("name", list(ALL_WRAPPERS))
def test_every_wrapper_runs_on_the_toy_env_and_reports_in_info(name: str) -> None:
    env = ALL_WRAPPERS[name](ToyPointMassEnv(0.05))
    infos = run(env, 20)
    for info in infos:
        d = info["disturbance"]
        assert d["force_world"].shape == (3,) and d["torque_body"].shape == (3,)
        assert name in d["sources"]
    assert_allclose(infos[-1]["disturbance"]["force_world"], infos[-1]["external_force_world"])
    assert env.unwrapped.params == ToyPointMassEnv().params  # nominal never changes


def test_reset_clears_and_wrappers_reapply() -> None:
    env = WrenchSchedule(ToyPointMassEnv(0.1), table=[(0.0, (1.0, 2.0, 3.0))])
    run(env, 3)
    env.reset(seed=0)
    assert_allclose(env.unwrapped.external_wrench[0], 0.0)
    _, _, _, _, info = env.step(env.unwrapped.hover_action())
    assert_allclose(info["external_force_world"], [1.0, 2.0, 3.0])


# ------------------------------------------------------------------------ WrenchSchedule
def test_wrench_schedule_function_of_time_and_state() -> None:
    toy = ToyPointMassEnv(0.1)
    env = WrenchSchedule(toy, fn=lambda t, s: (-0.5 * s.velocity, np.array([0.0, 0.0, t])))
    env = WrenchSchedule(env, fn=lambda t: np.array([0.0, 0.0, 1.0, 0.1, 0.0, 0.0]))
    env.reset(seed=0)
    toy._v[:3] = (1.0, 2.0, 0.0)
    env.step(toy.hover_action())
    _, _, _, _, info = env.step(toy.hover_action())
    src = info["disturbance"]["sources"]
    v = src["WrenchSchedule"]["force_world"] / -0.5
    assert_allclose(src["WrenchSchedule"]["torque_body"], [0.0, 0.0, 0.1])
    assert_allclose(src["WrenchSchedule#2"]["force_world"], [0.0, 0.0, 1.0])
    assert_allclose(info["disturbance"]["torque_body"], [0.1, 0.0, 0.1])
    assert v[0] > 0.9  # velocity of the step start (the drag slowed it slightly)


def test_wrench_schedule_rejects_bad_output() -> None:
    env = WrenchSchedule(ToyPointMassEnv(), fn=lambda t: (np.inf, 0.0, 0.0))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="fn returned a non-finite or out-of-bounds wrench"):
        env.step(np.zeros(6))
    env = WrenchSchedule(ToyPointMassEnv(), fn=lambda t: np.zeros(4))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(3,\).*\(6,\)"):
        env.step(np.zeros(6))


# ------------------------------------------------------------------------ sensor noise
def test_sensor_noise_touches_only_x1_x2_with_the_given_statistics() -> None:
    std1, bias1 = np.array([0.01, 0.02, 0.03, 0.001, 0.002, 0.003]), np.array([0.0, 0.0, 0.05, 0.0, 0.0, 0.0])
    toy = ToyPointMassEnv(0.01)
    env = SensorNoise(toy, std_x1=std1, std_x2=0.1, bias_x1=bias1)
    env.reset(seed=0)
    noise = []
    for _ in range(4000):
        obs, _, _, _, info = env.step(toy.hover_action())
        clean = toy._obs()
        offset = info["disturbance"]["sources"]["SensorNoise"]["noise"]
        assert_allclose(obs[:12] - clean[:12], offset, atol=1e-12)
        assert_array_equal(obs[12:], clean[12:])
        noise.append(offset)
    noise = np.array(noise)
    assert np.all(np.abs(noise[:, X1].mean(axis=0) - bias1) < 4 * std1 / math.sqrt(len(noise)))
    assert_allclose(noise.std(axis=0), np.concatenate([std1, np.full(6, 0.1)]), rtol=0.06)
    assert_allclose(info["disturbance"]["force_world"], 0.0)
    assert X2.stop == 12


# ------------------------------------------------------------------------ randomization and faults
def test_parameter_randomization_changes_true_params_within_ranges() -> None:
    toy = ToyPointMassEnv()
    nominal = toy.params
    ranges = {"mass": 0.2, "inertia": 0.3, "k_f": 0.05, "sigma": 0.1, "motor_tau": 0.25}
    env = ParameterRandomization(toy, **ranges)
    masses = set()
    for seed in range(5):
        _, info = env.reset(seed=seed)
        true = toy.true_params
        assert info["disturbance"]["sources"]["ParameterRandomization"]["true_params"] == true
        assert toy.params is nominal and env.unwrapped.params == nominal
        assert abs(true.mass / nominal.mass - 1) <= ranges["mass"]
        assert np.all(np.abs(np.array(true.inertia) / nominal.inertia - 1) <= ranges["inertia"])
        assert abs(true.k_f / nominal.k_f - 1) <= ranges["k_f"]
        assert abs(true.sigma / nominal.sigma - 1) <= ranges["sigma"]
        assert_allclose(true.tau_up / nominal.tau_up, true.tau_down / nominal.tau_down)
        assert true.mass != nominal.mass
        masses.add(true.mass)
        env.step(toy.hover_action())
        assert toy.true_params == true  # held for the episode
    assert len(masses) == 5


def test_motor_fault_changes_effectiveness_from_start_and_leaves_nominal() -> None:
    dt = 0.1
    toy = ToyPointMassEnv(dt)
    env = MotorFault(toy, rotor=3, fraction=0.6, start=1.0, duration=1.0)
    infos = run(env, 30)
    assert_allclose(step_starting_at(infos, dt, 0.9)["disturbance"]["sources"]["MotorFault"]["rotor_effectiveness"], 1)
    during = step_starting_at(infos, dt, 1.0)["disturbance"]["sources"]["MotorFault"]
    assert during["active"]
    assert_allclose(during["rotor_effectiveness"], [1, 1, 1, 0.4, 1, 1])
    assert_allclose(toy.rotor_effectiveness, 1.0)  # restored after 2 s
    assert toy.params == toy.true_params == ToyPointMassEnv().params


# ------------------------------------------------------------------------ determinism and style
def stack(env: gym.Env) -> gym.Env:
    env = DrydenWind(env, w20=10.0)
    env = ParameterRandomization(env, mass=0.1, k_f=0.05)
    return SensorNoise(env)


def trace(env: gym.Env, seed: int) -> np.ndarray:
    rows = []
    for info in run(env, 200, seed=seed):
        d = info["disturbance"]
        p = d["sources"]["ParameterRandomization"]["true_params"]
        rows.append(np.concatenate([d["force_world"], d["sources"]["SensorNoise"]["noise"], [p.mass, p.k_f]]))
    return np.array(rows)


def test_same_seed_is_bit_identical_and_other_seeds_differ() -> None:
    a = trace(stack(ToyPointMassEnv(0.02)), seed=11)
    b = trace(stack(ToyPointMassEnv(0.02)), seed=11)
    assert_array_equal(a, b)
    env = stack(ToyPointMassEnv(0.02))
    assert_array_equal(trace(env, seed=11), a)  # a second episode of the same env, reseeded
    c = trace(env, seed=12)
    assert not np.any(np.all(a == c, axis=0)[:15])  # every disturbance channel differs


def test_record_constructor_args() -> None:
    env = MotorFault(WindShear(ToyPointMassEnv(), amplitude=0.7), rotor=2, fraction=0.1)
    assert env._saved_kwargs["rotor"] == 2 and env._saved_kwargs["fraction"] == 0.1
    assert env.env._saved_kwargs["amplitude"] == 0.7
    finder, runner = doctest.DocTestFinder(recurse=False), doctest.DocTestRunner()
    for name in ALL_WRAPPERS:
        cls = globals()[name]
        assert issubclass(cls, gym.utils.RecordConstructorArgs)
        (example,) = finder.find(cls, globs={})  # the class docstring's example, run for real
        assert example.examples, f"{name} has no docstring example"
        assert runner.run(example).failed == 0, f"{name}'s docstring example fails"


# ------------------------------------------------------------------------ random wind and payload episodes
def test_random_wind_and_payload_is_eqs_41_42_at_its_drawn_phase_and_draws_from_its_own_stream() -> None:
    from hexa_gym.wrappers import RandomWindAndPayload

    env = RandomWindAndPayload(ToyPointMassEnv(), max_wind_n=1.0, max_payload_n=6.0, p=1.0, horizon_s=8.0)
    env.reset(seed=4)
    base_draw = env.unwrapped.np_random.uniform()  # the env's own generator: untouched by the wrapper
    other = ToyPointMassEnv()
    other.reset(seed=4)
    assert base_draw == other.unwrapped.np_random.uniform()
    ep = env.episode
    inside = [t for t in np.arange(0.0, 8.0, 0.01) if ep.shear_start <= t <= ep.shear_start + ep.shear_duration]
    outside_all = [
        t
        for t in np.arange(0.0, 8.0, 0.01)
        if not any(s <= t <= s + d for s, d in ((ep.shear_start, ep.shear_duration), (ep.blow_start, ep.blow_duration),
                                                 (ep.payload_start, ep.payload_duration)))
    ]  # fmt: skip
    t = inside[len(inside) // 2]
    blow_on = ep.blow_start <= t <= ep.blow_start + ep.blow_duration
    payload_on = ep.payload_start <= t <= ep.payload_start + ep.payload_duration
    arg = t / 2 + float(ep.shear_phase)  # eq. 41 at w = 1/2 rad/s, shifted by the drawn phase
    barg = t / 2 + float(ep.blow_phase)
    expected = np.array(
        [
            ep.shear_amp[0] * np.sign(np.cos(arg)) + blow_on * ep.blow_amp[0] * np.cos(barg),
            ep.shear_amp[1] * np.sign(np.sin(arg)) + blow_on * ep.blow_amp[1] * np.sin(barg),
            payload_on * float(ep.payload_n),
        ]
    )
    force, torque = env.wrench(float(t), None)
    np.testing.assert_allclose(force, expected, atol=1e-12)
    np.testing.assert_array_equal(torque, np.zeros(3))
    for t in outside_all[:5]:
        np.testing.assert_array_equal(env.wrench(float(t), None)[0], np.zeros(3))
    again = RandomWindAndPayload(ToyPointMassEnv(), max_wind_n=1.0, max_payload_n=6.0, p=1.0, horizon_s=8.0)
    again.reset(seed=4)
    np.testing.assert_array_equal(again.episode.shear_amp, ep.shear_amp)  # a seed fixes the episode
