"""The batched extras the maps need from the vector wrappers: one wind amplitude, one rotor fault and one payload
per vehicle, each equal to the scalar wrapper on a one-vehicle env."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from hexa_gym.vector import TiltedHexarotorVectorEnv
from hexa_gym.wrappers.vector import VectorMotorFault, VectorPayloadMass, VectorWindShear

HOVER = 653.8  # rad/s, about the nominal hover speed: the rotors' commands for both runs


def _fly(env, steps: int = 5) -> np.ndarray:
    """The true positions (N, 3) after ``steps`` control steps at the hover speed."""
    env.reset(seed=0)
    for _ in range(steps):
        env.step(np.full((env.num_envs, 6), HOVER))
    return _position(env)


def _position(env) -> np.ndarray:
    e = env
    while not hasattr(e, "true_state"):
        e = e.env
    return e.true_state.position


@pytest.mark.parametrize(
    ("make_many", "make_one"),
    [
        (
            lambda e: VectorWindShear(e, amplitude=np.array([0.0, 1.5]), start=0.0),
            [lambda e: VectorWindShear(e, amplitude=0.0, start=0.0), lambda e: VectorWindShear(e, 1.5, start=0.0)],
        ),
        (
            lambda e: VectorMotorFault(e, rotor=np.array([1, 4]), fraction=np.array([0.3, 0.9])),
            [lambda e: VectorMotorFault(e, 1, 0.3), lambda e: VectorMotorFault(e, 4, 0.9)],
        ),
        (
            lambda e: VectorPayloadMass(
                e, 0.0, mass=np.array([0.0, 2.0]), com_offset=np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
            ),
            [lambda e: e, lambda e: VectorPayloadMass(e, 0.0, mass=2.0, com_offset=(0.1, 0.0, 0.0))],
        ),
    ],
    ids=["wind", "fault", "payload"],
)
def test_per_vehicle_arguments_equal_one_scalar_wrapper_per_vehicle(make_many, make_one) -> None:
    both = _fly(make_many(TiltedHexarotorVectorEnv(2, duration=1.0)))
    for i, make in enumerate(make_one):
        alone = _fly(make(TiltedHexarotorVectorEnv(1, duration=1.0)))
        assert_allclose(both[i], alone[0], rtol=0, atol=1e-12)
    assert np.abs(both[1] - both[0]).max() > 1e-6  # the two vehicles' disturbances differ


def test_per_vehicle_arguments_are_checked_per_vehicle() -> None:
    env = TiltedHexarotorVectorEnv(2, duration=1.0)
    with pytest.raises(ValueError, match="fraction must be in"):
        VectorMotorFault(env, rotor=np.array([0, 1]), fraction=np.array([0.5, 1.5]))
    with pytest.raises(ValueError, match=r"amplitude per vehicle must have shape \(2,\)"):
        VectorWindShear(env, amplitude=np.array([0.1, 0.2, 0.3]))
    with pytest.raises(ValueError, match="rotor"):
        VectorMotorFault(env, rotor=np.array([0, 9]), fraction=np.array([0.5, 0.5]))
