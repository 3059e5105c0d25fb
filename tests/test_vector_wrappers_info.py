"""Vector wrappers report their disturbance as SyncVectorEnv reports the single-env twins' (vector-info masks)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from numpy.testing import assert_allclose

from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv
from hexa_gym.model.params import HexarotorParams
from hexa_gym.vector import TiltedHexarotorVectorEnv
from hexa_gym.wrappers import DrydenWind, MotorFault, ParameterRandomization, SensorNoise, WindShear
from hexa_gym.wrappers.vector import (
    VectorDrydenWind,
    VectorMotorFault,
    VectorParameterRandomization,
    VectorSensorNoise,
    VectorWindShear,
)

CLIMB = 1.02 * HexarotorParams().hover_speed  # rad/s
N, DURATION_S, STEPS = 2, 0.1, 30  # 25 steps an episode: the autoreset step and a few after it

PAIRS = {  # single-env twin, vector wrapper, shared arguments
    "DrydenWind": (DrydenWind, VectorDrydenWind, {"w20": 9.0}),
    "WindShear": (WindShear, VectorWindShear, {"start": 0.0, "amplitude": 0.7, "period": 0.05}),
    "SensorNoise": (SensorNoise, VectorSensorNoise, {"std_x1": 0.01, "std_x2": 0.02, "rate_hz": 100.0}),
    "ParameterRandomization": (ParameterRandomization, VectorParameterRandomization, {"mass": 0.2}),
    "MotorFault": (MotorFault, VectorMotorFault, {"rotor": 3, "fraction": 0.4, "start": 0.02, "duration": 0.03}),
}


def assert_same_info(got, want, path="info"):
    """Same keys (masks included) and, entry by entry, the same values (floats to 1e-9: the two engines)."""
    assert isinstance(got, dict), path
    assert set(got) == set(want), f"{path}: keys {sorted(got)} != {sorted(want)}"
    for key, w in want.items():
        g = got[key]
        if isinstance(w, dict):
            assert_same_info(g, w, f"{path}[{key!r}]")
        elif w.dtype == object:
            assert list(g) == list(w), f"{path}[{key!r}]"
        else:
            assert g.shape == w.shape and g.dtype.kind == w.dtype.kind, f"{path}[{key!r}]: {g.dtype}{g.shape}"
            assert_allclose(g, w, rtol=0, atol=1e-9, err_msg=f"{path}[{key!r}]")


@pytest.mark.parametrize("name", list(PAIRS))
def test_info_disturbance_is_what_sync_vector_env_makes_of_the_single_env_infos(name):
    """Reset with seed 3, then 30 steps across a next-step autoreset: ``info["disturbance"]`` (arrays (N, ...)
    and their ``_key`` masks, nested) equals SyncVectorEnv's over the single-env twin, vehicle by vehicle."""
    single, vector, kwargs = PAIRS[name]
    sync = gym.vector.SyncVectorEnv([lambda: single(TiltedHexarotorEnv(duration=DURATION_S), **kwargs)] * N)
    vec = vector(TiltedHexarotorVectorEnv(N, duration=DURATION_S), **kwargs)
    infos = [(sync.reset(seed=3)[1], vec.reset(seed=3)[1])]
    action = np.full((N, 6), CLIMB)
    for _ in range(STEPS):
        infos.append((sync.step(action)[4], vec.step(action)[4]))
    for k, (want, got) in enumerate(infos):
        assert_same_info(
            {"disturbance": got["disturbance"], "_disturbance": got["_disturbance"]},
            {"disturbance": want["disturbance"], "_disturbance": want["_disturbance"]},
            f"step {k}",
        )
    force = np.array([want["disturbance"]["force_world"] for want, _ in infos])
    if name == "WindShear":  # eq. 41 at 0.7 N switches sign every 0.025 s; zero on resets and at sin(0)
        assert set(np.round(force[..., :2], 9).ravel().tolist()) == {-0.7, 0.0, 0.7}
    sync.close()


def test_stacked_wrappers_sum_their_wrenches_and_a_masked_reset_marks_only_the_reset_vehicles():
    envs = TiltedHexarotorVectorEnv(3)
    wrapped = VectorDrydenWind(VectorWindShear(envs, start=0.0, amplitude=0.5))
    wrapped.reset(seed=0)
    _, _, _, _, info = wrapped.step(np.full((3, 6), CLIMB))
    d = info["disturbance"]
    assert_allclose(
        d["force_world"], d["sources"]["WindShear"]["force_world"] + d["sources"]["DrydenWind"]["force_world"]
    )
    assert_allclose(d["force_world"], envs.external_wrench[0])  # the env's own summed external force
    _, info = wrapped.reset(options={"reset_mask": np.array([False, True, False])})
    assert info["_disturbance"].tolist() == [False, True, False]
    assert info["disturbance"]["sources"]["_DrydenWind"].tolist() == [False, True, False]
    assert_allclose(info["disturbance"]["force_world"][1], 0.0)  # reset: no wrench yet
