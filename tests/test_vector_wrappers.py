"""Vector wrappers: the same disturbance as the single-env wrappers, per vehicle, each with its own stream."""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_allclose

from hexa_gym.disturbances.sensing import SensingModel
from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv
from hexa_gym.model.params import HexarotorParams
from hexa_gym.vector import TiltedHexarotorVectorEnv
from hexa_gym.wrappers import DrydenWind, ParameterRandomization, SensorNoise, WindShear
from hexa_gym.wrappers.vector import (
    VectorDrydenWind,
    VectorMotorFault,
    VectorParameterRandomization,
    VectorPayload,
    VectorSensorNoise,
    VectorWindBlow,
    VectorWindShear,
    VectorWrenchSchedule,
)

P = HexarotorParams()


def hover(n):
    return np.full((n, 6), P.hover_speed)


def test_wind_shear_pushes_like_the_single_env_wrapper():
    """Open loop at hover, eq. 41 from t = 0: both engines drift alike (same force at the same times)."""
    single = WindShear(TiltedHexarotorEnv(), start=0.0, duration=1.0)
    vector = VectorWindShear(TiltedHexarotorVectorEnv(2), start=0.0, duration=1.0)
    single.reset(seed=0)
    vector.reset(seed=0)
    for _ in range(50):
        o1, *_ = single.step(np.full(6, P.hover_speed))
        o2, *_ = vector.step(hover(2))
    assert_allclose(o2[:, :12], np.tile(o1[:12], (2, 1)), atol=1e-9)
    assert abs(o1[0]) > 1e-3  # 0.5 N for 0.2 s on 2.1 kg moves it about 5 mm
    single.close()


def test_schedules_follow_each_vehicles_own_time():
    """After an autoreset vehicle 1 is 3 steps behind vehicle 0; each sees the force of its own time."""
    envs = TiltedHexarotorVectorEnv(2, duration=1.0)
    wrapped = VectorWrenchSchedule(envs, lambda t: (t, 0.0, 0.0))
    wrapped.reset(seed=0)
    for _ in range(3):
        wrapped.step(hover(2))
    envs._state.steps[1] = 0  # as if vehicle 1 had just been reset
    wrapped.step(hover(2))
    assert_allclose(envs.external_wrench[0][:, 0], [3 / 250, 0.0])
    VectorWindBlow(envs).reset(seed=0)
    VectorPayload(envs, start=10.0).reset(seed=0)


def test_a_schedule_off_on_every_vehicle_keeps_its_zeros_without_evaluating_them(monkeypatch):
    """Eq. 42 on 0.1-0.2 s with vehicle 1 reset 10 steps behind: the force set each step is the formula at each
    vehicle's own time, inside the window, entering it and leaving it; the model is evaluated only on steps where
    some vehicle is in the window, and once after (its zeros), not on the other quiet steps."""
    from hexa_gym.disturbances.schedules import WindBlowModel, wind_blow_force

    envs = TiltedHexarotorVectorEnv(2, duration=10.0)
    wrapped = VectorWindBlow(envs, start=0.1, duration=0.1)
    calls = []
    real_step = WindBlowModel.step
    monkeypatch.setattr(WindBlowModel, "step", lambda self, *a: calls.append(a[1].copy()) or real_step(self, *a))
    wrapped.reset(seed=0)
    for k in range(80):
        if k == 10:
            envs._state.steps[1] = 0  # as if vehicle 1 had just been reset
        t = envs.sim_time.copy()
        wrapped.step(hover(2))
        assert_allclose(envs.external_wrench[0], wind_blow_force(t, 0.5, 0.1, 0.1), rtol=0, atol=0)
    in_window = [bool(((0.1 <= t) & (t <= 0.2)).any()) for t in calls]
    assert sum(in_window) == 36  # steps k = 25-60: vehicle 0 in the window on 25-50, vehicle 1 on 35-60
    assert len(calls) == 36 + 2  # the first step (quiet: zeros set) and the first quiet step after the window


def test_parameter_randomization_draws_what_a_single_env_with_seed_s_plus_i_draws():
    vector = VectorParameterRandomization(TiltedHexarotorVectorEnv(3), mass=0.2, inertia=0.3)
    vector.reset(seed=5)
    masses = vector.env.unwrapped.true_params.mass
    for i in range(3):
        single = ParameterRandomization(TiltedHexarotorEnv(), mass=0.2, inertia=0.3)
        _, info = single.reset(seed=5 + i)
        assert_allclose(masses[i], info["disturbance"]["sources"]["ParameterRandomization"]["true_params"].mass)
        single.close()
    assert len(set(masses.tolist())) == 3


def test_motor_fault_switches_on_and_off_at_its_times():
    envs = TiltedHexarotorVectorEnv(2)
    fault = VectorMotorFault(envs, rotor=2, fraction=0.4, start=0.02, duration=0.02)
    fault.reset(seed=0)
    eff = []
    for _ in range(12):
        fault.step(hover(2))
        eff.append(envs.rotor_effectiveness[:, 2].copy())
    eff = np.array(eff)
    # control step k starts at t = k / 250: on at k = 5 (t = 0.02 s), off after t > 0.04 s (k = 11)
    assert_allclose(eff[:5], 1.0)
    assert_allclose(eff[5:11], 0.6)
    assert_allclose(eff[11:], 1.0)


CLIMB = 1.02 * P.hover_speed  # rad/s: a slow climb, so that a delayed measurement differs from a fresh one


def single_run(env, steps):
    """Observations of a single env stepped ``steps`` times at ``CLIMB``, reset without a seed where the vector
    engine autoresets (the step after an episode ends: Gymnasium 1.x's next-step autoreset)."""
    out, done = [], False
    for _ in range(steps):
        if done:
            o, _ = env.reset()
            done = False
        else:
            o, _, terminated, truncated, _ = env.step(np.full(6, CLIMB))
            done = terminated or truncated
        out.append(o)
    return np.array(out)


def vector_run(env, steps):
    return np.array([env.step(np.full((env.num_envs, 6), CLIMB))[0] for _ in range(steps)]).transpose(1, 0, 2)


ROTORS_DELAYED = SensingModel.preset("rotors").replace(delay_s=0.008)  # 100 Hz with hold, 2 control steps late


def test_sensor_noise_rotors_preset_with_delay_matches_the_single_env_per_vehicle():
    """Vehicle i measures what SensorNoise on a single env reset with seed 7 + i measures, step by step,
    across two seedless autoresets (0.1 s episodes, 60 steps): the same rate, hold, delay and noise stream."""
    vector = VectorSensorNoise(TiltedHexarotorVectorEnv(3, duration=0.1), model=ROTORS_DELAYED)
    obs0, _ = vector.reset(seed=7)
    obs = vector_run(vector, 60)
    for i in range(3):
        single = SensorNoise(TiltedHexarotorEnv(duration=0.1), model=ROTORS_DELAYED)
        o0, _ = single.reset(seed=7 + i)
        assert_allclose(obs0[i], o0, atol=1e-9)
        assert_allclose(obs[i], single_run(single, 60), atol=1e-9)
        single.close()
    # 100 Hz at 250 Hz control: a measurement is held for 2 or 3 steps, so x changes on fewer than half the steps
    changes = np.count_nonzero(np.diff(obs[0, :25, 0]))
    assert 8 <= changes <= 12
    assert not np.allclose(obs[0, :, :12], obs[1, :, :12])


def test_sensor_noise_preset_and_per_vehicle_levels():
    """``preset=`` is the named model; an (N, 6) std gives vehicle i what a single env with row i gets."""
    envs = TiltedHexarotorVectorEnv(2)
    assert VectorSensorNoise(envs, preset="rotors").models[1] == SensingModel.preset("rotors")
    std_x1 = np.array([[0.01] * 6, [0.0] * 6])
    vector = VectorSensorNoise(TiltedHexarotorVectorEnv(2), std_x1=std_x1, std_x2=0.02, uniform_x2=0.01)
    vector.reset(seed=3)
    obs = vector_run(vector, 5)
    for i in range(2):
        single = SensorNoise(TiltedHexarotorEnv(), std_x1=std_x1[i], std_x2=0.02, uniform_x2=0.01)
        single.reset(seed=3 + i)
        assert_allclose(obs[i], single_run(single, 5), atol=1e-9)
        single.close()
    with np.testing.assert_raises(ValueError):
        VectorSensorNoise(envs, std_x1=np.zeros((3, 6)))
    with np.testing.assert_raises(ValueError):
        VectorSensorNoise(envs, model=[SensingModel(), SensingModel(rate_hz=50.0)])


def test_dryden_wind_matches_the_single_env_wrapper_per_vehicle():
    """Vehicle i under VectorDrydenWind flies as a single env under DrydenWind reset with seed s + i, with the
    airframe's own areas and drag coefficients, across a seedless autoreset (0.2 s episodes, 80 steps)."""
    kw = {"w20": 8.0, "area": (0.03, 0.05, 0.08), "drag_coefficients": (1.1, 0.9, 1.3)}
    vector = VectorDrydenWind(TiltedHexarotorVectorEnv(2, duration=0.2), **kw)
    vector.reset(seed=11)
    obs = vector_run(vector, 80)
    for i in range(2):
        single = DrydenWind(TiltedHexarotorEnv(duration=0.2), **kw)
        single.reset(seed=11 + i)
        assert_allclose(obs[i, :, :12], single_run(single, 80)[:, :12], atol=1e-9)
        single.close()
    assert np.linalg.norm(obs[0, 40, :3] - obs[1, 40, :3]) > 1e-3  # each vehicle its own gusts
    assert_allclose(vector.model.area, kw["area"])


def gusts(env, steps):
    env.reset(seed=21)
    out = []
    for _ in range(steps):
        env.step(hover(env.num_envs))
        out.append(env.gust_uvw.copy() if isinstance(env, VectorDrydenWind) else env.env.gust_uvw.copy())
    return np.array(out)


def test_adding_a_wrapper_leaves_the_other_wrappers_draws_bit_identical():
    """DrydenWind's gusts and SensorNoise's offsets do not depend on which other random wrappers are stacked."""
    alone = VectorDrydenWind(TiltedHexarotorVectorEnv(3))
    stacked = VectorSensorNoise(
        VectorDrydenWind(VectorParameterRandomization(TiltedHexarotorVectorEnv(3), mass=0.3)), std_x1=0.0, std_x2=0.0
    )
    g1, g2 = gusts(alone, 20), gusts(stacked, 20)
    np.testing.assert_array_equal(g1, g2)
    assert np.ptp(g1) > 0.0

    noise_alone = VectorSensorNoise(TiltedHexarotorVectorEnv(3))
    noise_stacked = VectorSensorNoise(
        VectorDrydenWind(VectorParameterRandomization(TiltedHexarotorVectorEnv(3), mass=0.1))
    )
    for env in (noise_alone, noise_stacked):
        env.reset(seed=4)
        env.step(hover(3))
    np.testing.assert_array_equal(noise_alone.noise, noise_stacked.noise)
    assert np.all(noise_alone.noise != 0.0)


def test_two_wrappers_of_one_kind_have_their_own_names_and_streams():
    inner = VectorDrydenWind(TiltedHexarotorVectorEnv(1))
    outer = VectorDrydenWind(inner)
    assert (inner.source, outer.source) == ("DrydenWind", "DrydenWind#2")
    outer.reset(seed=0)
    assert not np.allclose(inner.gust_uvw, outer.gust_uvw)


def test_wrappers_never_draw_from_the_engines_generators():
    envs = TiltedHexarotorVectorEnv(2, duration=0.05)
    wrapped = VectorSensorNoise(VectorDrydenWind(VectorParameterRandomization(envs, mass=0.1)))
    wrapped.reset(seed=1)
    before = [g.bit_generator.state for g in envs.np_randoms]
    vector_run(wrapped, 30)  # two autoresets
    wrapped.reset()
    assert [g.bit_generator.state for g in envs.np_randoms] == before


def test_seedless_reset_continues_each_vehicles_stream():
    """reset(seed=s) then reset(): vehicle i draws what a single env draws on reset(seed=s + i) then reset()."""
    vector = VectorParameterRandomization(TiltedHexarotorVectorEnv(2), mass=0.2)
    vector.reset(seed=5)
    vector.reset()
    masses = vector.env.unwrapped.true_params.mass
    for i in range(2):
        single = ParameterRandomization(TiltedHexarotorEnv(), mass=0.2)
        single.reset(seed=5 + i)
        _, info = single.reset()
        assert_allclose(masses[i], info["disturbance"]["sources"]["ParameterRandomization"]["true_params"].mass)
        single.close()


def test_sensor_noise_reset_mask_measures_only_the_reset_vehicles():
    """A masked reset takes a new (reset) measurement for the vehicles reset; the others keep what they showed."""
    vector = VectorSensorNoise(TiltedHexarotorVectorEnv(2))
    vector.reset(seed=0)
    shown, *_ = vector.step(np.full((2, 6), CLIMB))
    obs, _ = vector.reset(options={"reset_mask": np.array([True, False])})
    assert_allclose(obs[1], shown[1], atol=0.0)
    assert_allclose(obs[0, :3], [0.0, 0.0, 1.0], atol=0.05)  # the start pose plus 1 cm noise
    assert vector.measurement_age_s.tolist() == [0.0, 0.0]


def test_a_list_of_seeds_reseeds_some_vehicles_and_continues_the_others():
    """reset(seed=[3, None]) after reset(seed=0): vehicle 0 draws as a single env reset with seed 3, vehicle 1
    as a single env reset with seed 1 and then without a seed."""
    vector = VectorDrydenWind(TiltedHexarotorVectorEnv(2))
    vector.reset(seed=0)
    vector.reset(seed=[3, None])
    for i, seeds in enumerate(([3], [1, None])):
        single = DrydenWind(TiltedHexarotorEnv())
        for s in seeds:
            _, info = single.reset(seed=s)
        np.testing.assert_array_equal(vector.gust_uvw[i], info["disturbance"]["sources"]["DrydenWind"]["gust_uvw"])
        single.close()


def test_bad_arguments_name_the_argument():
    envs = TiltedHexarotorVectorEnv(2)
    for kwargs, name in (
        ({"area": (-1.0, 0.0, 0.0)}, "area"),
        ({"drag_coefficients": (1.0, 1.0)}, "drag_coefficients"),
        ({"w20": -1.0}, "w20"),
    ):
        with np.testing.assert_raises_regex(ValueError, name):
            VectorDrydenWind(envs, **kwargs)
    with np.testing.assert_raises_regex(TypeError, "relative_to_body"):
        VectorDrydenWind(envs, relative_to_body=1)
    with np.testing.assert_raises_regex(ValueError, "preset must be one of"):
        VectorSensorNoise(envs, preset="rotor", std_x1=0.1)
    with np.testing.assert_raises_regex(ValueError, "rate_hz"):
        VectorSensorNoise(envs, rate_hz=1000.0)  # above the 250 Hz control rate
    with np.testing.assert_raises_regex(ValueError, "mass"):
        VectorParameterRandomization(envs, mass=1.5)
    with np.testing.assert_raises_regex(TypeError, "VectorEnv"):
        VectorWindShear(TiltedHexarotorEnv())


def single_gusts(env, segments):
    """The gust of every step of a single env under DrydenWind (reset info on the autoreset steps), over segments
    ``(seed, steps)``: a reset with that seed (None: seedless), then that many steps."""
    out = []
    for seed, steps in segments:
        _, info = env.reset(seed=seed)
        done = False
        for _ in range(steps):
            if done:
                _, info = env.reset()
                done = False
            else:
                _, _, terminated, truncated, info = env.step(np.full(6, CLIMB))
                done = terminated or truncated
            out.append(info["disturbance"]["sources"]["DrydenWind"]["gust_uvw"])
    return np.array(out)


def test_batched_dryden_filter_gives_each_vehicle_the_single_env_gusts_across_blocks_and_resets():
    """The filter steps all vehicles as one array and reads each vehicle's normals in blocks of 64 steps: over
    150 steps (three blocks, five seedless autoresets), a seedless reset mid-block and 20 more steps, vehicle i's
    gusts are those of a single env reset with seed 4 + i, to 1e-12 m/s; a second reset(seed=4) starts every
    vehicle's stream over (the rows drawn ahead are dropped)."""
    vector = VectorDrydenWind(TiltedHexarotorVectorEnv(3, duration=0.1), w20=9.0)
    segments = ((4, 150), (None, 20))
    for _ in range(2):
        got = []
        for seed, steps in segments:
            vector.reset(seed=seed)
            got += [(vector.step(np.full((3, 6), CLIMB)), vector.gust_uvw.copy())[1] for _ in range(steps)]
        got = np.array(got)
        for i in range(3):
            single = DrydenWind(TiltedHexarotorEnv(duration=0.1), w20=9.0)
            want = single_gusts(single, [(4 + i if seed is not None else None, n) for seed, n in segments])
            assert_allclose(got[:, i], want, rtol=0.0, atol=1e-12)
            single.close()
    assert np.std(got[:, 0, 0]) > 0.1  # m/s: real turbulence (sigma_u of 9 m/s at 10 ft is about 1.7 m/s)
