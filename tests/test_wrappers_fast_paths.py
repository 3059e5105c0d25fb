"""The single-env wrappers' shortcuts give the numbers of the plain path, bit for bit: the blocks of standard
normals (``StreamNormals``), the sensor's block of offsets, DrydenWind's read of ``true_velocity`` instead of the
whole ``true_state``, and the gust's matrices found by ``dt``."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from hexa_gym.disturbances.sensing import SensingModel
from hexa_gym.disturbances.sensor_noise import SensorNoiseModel
from hexa_gym.disturbances.turbulence import DrydenGust, dryden_low_altitude
from hexa_gym.disturbances.wind import DrydenWindModel, StreamNormals
from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv
from hexa_gym.protocol import State
from hexa_gym.wrappers import DrydenWind, SensorNoise
from hexa_gym.wrappers.base import stream_seed


def test_stream_normals_are_the_per_call_draws_and_a_new_generator_drops_the_block() -> None:
    rows = StreamNormals(5, block=8)
    a, b = np.random.default_rng(1), np.random.default_rng(1)
    for _ in range(20):  # across block boundaries
        assert_array_equal(rows.take(a), b.standard_normal(5))
    c, d = np.random.default_rng(2), np.random.default_rng(2)
    for _ in range(3):  # the rows left of `a` are not served for `c`
        assert_array_equal(rows.take(c), d.standard_normal(5))


def test_sensor_offsets_in_blocks_are_the_per_step_draws() -> None:
    sensor = SensorNoiseModel((SensingModel(std_x1=0.01, std_x2=0.05, bias_x1=0.1),))
    gens = [np.random.default_rng(7), np.random.default_rng(7)]
    blocks = sensor.init(lambda i: gens[0], 1)
    plain = sensor.init(lambda i: gens[1], 1)
    assert blocks.offsets_one is not None
    plain.offsets_one = None  # the plain path: one draw of 12 normals per step
    x = np.linspace(-1.0, 1.0, 12)
    for _ in range(150):
        shown, offset, age = sensor.observe_one(blocks, x)
        shown_p, offset_p, age_p = sensor.observe_one(plain, x)
        assert_array_equal(shown, shown_p)
        assert_array_equal(offset, offset_p)
        assert age == age_p == 0.0


def _observations(env, seeds: list[int | None], steps: int) -> list[np.ndarray]:
    hover = np.full(6, env.unwrapped.params.hover_speed)
    out = []
    for seed in seeds:
        out.append(env.reset(seed=seed)[0])
        out += [env.step(hover)[0] for _ in range(steps)]
    return out


def test_sensor_noise_blocks_follow_seeded_and_unseeded_resets() -> None:
    fast = SensorNoise(TiltedHexarotorEnv(duration=1e6))
    plain = SensorNoise(TiltedHexarotorEnv(duration=1e6))
    plain._state.offsets_one = None
    seeds = [3, None, 4, None, 3]  # 70 draws per episode: a reseed and a continued stream, mid-block
    for a, b in zip(_observations(fast, seeds, 70), _observations(plain, seeds, 70), strict=True):
        assert_array_equal(a, b)


@pytest.mark.parametrize("relative", [True, False])
def test_dryden_reads_true_velocity_with_the_numbers_of_true_state(relative: bool) -> None:
    fast = DrydenWind(TiltedHexarotorEnv(duration=1e6), w20=10.0, relative_to_body=relative)
    plain = DrydenWind(TiltedHexarotorEnv(duration=1e6), w20=10.0, relative_to_body=relative)
    assert fast._fast_velocity and fast.uses_state == relative  # relative: the drag reads true_velocity
    plain._fast_velocity = False  # read the whole true_state, as before
    hover = np.full(6, fast.unwrapped.params.hover_speed)
    for env in (fast, plain):
        env.reset(seed=5)
    for _ in range(200):
        a, b = fast.step(hover), plain.step(hover)
        assert_array_equal(a[0], b[0])
        for key in ("force_world", "wind_world", "gust_uvw"):
            assert_array_equal(
                a[4]["disturbance"]["sources"]["DrydenWind"][key], b[4]["disturbance"]["sources"]["DrydenWind"][key]
            )


def test_true_velocity_is_a_new_copy_of_the_true_states() -> None:
    env = TiltedHexarotorEnv()
    env.reset(seed=0)
    env.step(np.full(6, env.params.hover_speed * 1.01))
    v = env.true_velocity
    assert_array_equal(v, env.true_state.velocity)
    assert v is not env.true_velocity
    v[0] = 99.0
    assert env.true_velocity[0] != 99.0


def test_gust_matrices_found_by_dt_are_the_rounded_ones() -> None:
    s = dryden_low_altitude(2.0, 7.72)
    gust = DrydenGust(s["sigma"], s["length"], s["mean_wind"])
    for dt in (0.004, 0.004 + 1e-18, 0.0040000000000000036, 0.01):
        ad_t, lq_t, ad, lq = gust._matrices(dt)
        ref = DrydenGust(s["sigma"], s["length"], s["mean_wind"])._discretize(dt)
        assert_array_equal(ad_t, ref[0])
        assert_array_equal(lq_t, ref[1])
        for m, m_t in ((ad, ad_t), (lq, lq_t)):  # transposed views, as advance used to make them at each step
            assert np.shares_memory(m, m_t) and m.strides == m_t.T.strides


@pytest.mark.parametrize("relative", [True, False])
def test_dryden_one_vehicle_drag_is_the_array_drag(relative: bool) -> None:
    model = DrydenWindModel(w20=12.0, direction_deg=30.0, relative_to_body=relative)
    one = model.init(np.random.default_rng(3))
    g = np.random.default_rng(3)
    batch = model.init(lambda i: g, 1)  # the same stream, through the array path
    rng = np.random.default_rng(0)
    for k in range(1, 150):
        v = rng.normal(0.0, 3.0, 3)
        truth = State(np.zeros(3), np.zeros(3), v, np.zeros(3), np.zeros(3), np.eye(3))
        batched = State(
            *(np.asarray(f)[None] for f in (truth.position, truth.euler, v)),
            np.zeros((1, 3)),
            np.zeros((1, 3)),
            np.eye(3)[None],
        )
        one, force, torque, detail = model.step(one, k * 0.004, truth)
        batch, force_b, torque_b, detail_b = model.step(batch, np.array([k * 0.004]), batched)
        v_rel = detail["wind_world"] - v if relative else detail["wind_world"]
        assert_array_equal(force, model.drag * np.abs(v_rel) * v_rel)  # the array formula, on this step's wind
        assert_array_equal(force, force_b[0])
        assert_array_equal(torque, torque_b[0])
        assert_array_equal(detail["wind_world"], detail_b["wind_world"][0])


def test_dryden_blocks_of_normals_follow_seeded_and_unseeded_resets() -> None:
    env = DrydenWind(TiltedHexarotorEnv(duration=1e6), w20=10.0)
    hover = np.full(6, env.unwrapped.params.hover_speed)
    gusts, expected = [], []
    for seed in (2, None, 9, None):  # 70 steps an episode: the resets fall mid-block
        env.reset(seed=seed)
        gusts += [env.step(hover)[4]["disturbance"]["sources"]["DrydenWind"]["gust_uvw"] for _ in range(70)]
    # the same gusts from per-step draws of 5 normals (DrydenGust's own one-vehicle path)
    gust, dt = env.model.gust, env.unwrapped.control_dt
    for seed in (2, None, 9, None):
        if seed is not None:
            rng = np.random.default_rng(stream_seed(seed, "DrydenWind"))
        gust.reset(rng)
        for k in range(70):
            expected.append(gust.output() if k == 0 else gust.step(dt, rng))
    for a, b in zip(gusts, expected, strict=True):
        assert_array_equal(a, b)
