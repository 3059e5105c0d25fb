"""Defaults that know their airframe (issue 22, item 7).

``DrydenWind``'s areas and ``PayloadMass``'s load are sized for the 2.1 kg hexarotor: on an airframe more than
3 x lighter or heavier, a default the user did not give is scaled from the params, with one warning that says
so. ``ParameterRandomization`` randomizes only the ranges it is given. ``SensorNoise`` points a (1, n)
observation to ``ReshapeObservation`` and lets explicit arguments override a preset.
"""

from __future__ import annotations

import dataclasses
import warnings

import gymnasium as gym
import numpy as np
import pytest
from numpy.testing import assert_allclose
from toy_env import ToyPointMassEnv

from hexa_gym.disturbances.airframe import REFERENCE_MASS_KG
from hexa_gym.disturbances.sensing import SensingModel
from hexa_gym.disturbances.wind import DEFAULT_AREA_M2
from hexa_gym.model.params import GRAVITY, HexarotorParams
from hexa_gym.vector import TiltedHexarotorVectorEnv
from hexa_gym.wrappers import DrydenWind, ParameterRandomization, PayloadMass, SensorNoise
from hexa_gym.wrappers import vector as vw


def light(mass: float) -> HexarotorParams:
    """The hexarotor's geometry at another mass (the thrust to lift it is there: lighter is always flyable)."""
    return dataclasses.replace(HexarotorParams(), mass=mass)


def no_warning(make):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return make()


def test_dryden_areas_scale_to_a_light_airframe_with_one_warning():
    mass = 0.4137  # 5.1 x lighter than the reference; a mass no other test uses (the warning is once per mass)
    with pytest.warns(UserWarning, match=r"DrydenWind: the airframe weighs 0.4137 kg.*area=") as record:
        env = DrydenWind(ToyPointMassEnv(params=light(mass)))
    assert len(record) == 1 and len(str(record[0].message)) < 300
    assert_allclose(env.area, np.array(DEFAULT_AREA_M2) * (mass / REFERENCE_MASS_KG) ** (2 / 3), rtol=1e-12)
    again = no_warning(lambda: DrydenWind(ToyPointMassEnv(params=light(mass))))  # once: the second one is quiet
    assert_allclose(again.area, env.area)
    given = no_warning(lambda: DrydenWind(ToyPointMassEnv(params=light(0.4)), area=(0.01, 0.01, 0.02)))
    assert_allclose(given.area, (0.01, 0.01, 0.02))  # a value the user gave is kept


def test_dryden_keeps_its_defaults_within_3x_of_the_reference():
    for mass in (REFERENCE_MASS_KG, 0.8, 6.0):
        env = no_warning(lambda m=mass: DrydenWind(ToyPointMassEnv(params=light(m))))
        assert_allclose(env.area, DEFAULT_AREA_M2)


def test_the_vector_twin_scales_its_areas_as_the_single_wrapper():
    mass = 0.4241
    with pytest.warns(UserWarning, match="VectorDrydenWind"):
        envs = vw.VectorDrydenWind(TiltedHexarotorVectorEnv(2, params=light(mass)))
    with pytest.warns(UserWarning, match="DrydenWind"):
        single = DrydenWind(ToyPointMassEnv(params=light(mass)))
    assert_allclose(envs.model.area, single.area, rtol=1e-12)


def test_payload_load_is_a_quarter_of_a_light_airframes_weight():
    mass = 0.5173
    with pytest.warns(UserWarning, match=r"PayloadMass: .*mass=") as record:
        env = PayloadMass(ToyPointMassEnv(params=light(mass)), start=0.0)
    assert len(record) == 1
    assert_allclose(env.model.mass * GRAVITY, 5.0 * mass / REFERENCE_MASS_KG, rtol=1e-12)  # N: the paper's 5 N, scaled
    assert_allclose(no_warning(lambda: PayloadMass(ToyPointMassEnv(), start=0.0)).model.mass, 5.0 / GRAVITY)
    with pytest.warns(UserWarning, match="VectorPayloadMass"):
        twin = vw.VectorPayloadMass(TiltedHexarotorVectorEnv(1, params=light(mass)), start=0.0)
    assert twin.model.mass == env.model.mass


def test_parameter_randomization_draws_only_the_ranges_given():
    nominal = HexarotorParams()
    env = ParameterRandomization(ToyPointMassEnv(), mass=0.1)
    for seed in range(5):
        _, info = env.reset(seed=seed)
        drawn = info["disturbance"]["sources"]["ParameterRandomization"]["true_params"]
        assert abs(drawn.mass / nominal.mass - 1.0) <= 0.1
        assert drawn.inertia == nominal.inertia and drawn.k_f == nominal.k_f and drawn.sigma == nominal.sigma
        assert (drawn.tau_up, drawn.tau_down) == (nominal.tau_up, nominal.tau_down)
    assert env.model.ranges == {"mass": 0.1, "inertia": 0.0, "k_f": 0.0, "sigma": 0.0, "motor_tau": 0.0}
    assert (
        vw.VectorParameterRandomization(TiltedHexarotorVectorEnv(1)).model.ranges
        == ParameterRandomization(ToyPointMassEnv()).model.ranges
    )  # the twin has the same (zero) defaults


class RowObservation(gym.ObservationWrapper):
    """A (1, 30) observation, as gym-pybullet-drones gives one drone's (float64 kept)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        space = env.observation_space
        self.observation_space = gym.spaces.Box(space.low[None], space.high[None], dtype=space.dtype)

    def observation(self, observation):
        return observation[None]


def test_sensor_noise_on_a_row_observation_suggests_reshape_observation():
    row = RowObservation(ToyPointMassEnv())
    with pytest.raises(ValueError, match=r"ReshapeObservation\(env, \(30,\)\)") as err:
        SensorNoise(row)
    assert "FlattenObservation" not in str(err.value) and len(str(err.value)) < 300
    flat = gym.wrappers.ReshapeObservation(row, (30,))  # the advice works, and keeps float64
    env = SensorNoise(flat, x1_indices=slice(0, 6), x2_indices=slice(6, 12))
    obs, _ = env.reset(seed=0)
    assert obs.shape == (30,) and obs.dtype == np.float64


def test_a_preset_with_explicit_delay_and_rate_composes():
    env = SensorNoise(gym.make("TiltedHexarotor-v0"), preset="rotors", delay_s=0.02, rate_hz=50)
    rotors = SensingModel.preset("rotors")
    assert_allclose(env.model.std_x1, rotors.std_x1)
    assert_allclose(env.model.std_x2, rotors.std_x2)
    assert (env.model.delay_s, env.model.rate_hz) == (0.02, 50.0)
    assert SensorNoise(gym.make("TiltedHexarotor-v0"), preset="rotors", std_x1=0.002).model.std_x1[0] == 0.002
    twin = vw.VectorSensorNoise(TiltedHexarotorVectorEnv(1), preset="rotors", delay_s=0.02, rate_hz=50)
    assert twin.models[0] == env.model
