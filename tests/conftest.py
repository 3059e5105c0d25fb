"""Shared fixtures and the hypothesis profile of the fuzz suite."""

from __future__ import annotations

import os
from datetime import timedelta

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

import hexa_gym  # noqa: F401  (registers TiltedHexarotor-v0)
from hexa_gym.model.params import HexarotorParams

# CI (the default): the same examples on every run, a bounded number of them, and 1 s per example at most.
# ``HYPOTHESIS_PROFILE=explore`` searches with fresh random examples, ten times as many.
_COMMON = {
    "deadline": timedelta(seconds=1),
    "suppress_health_check": [HealthCheck.too_slow, HealthCheck.data_too_large],
    "print_blob": True,
}
settings.register_profile("ci", derandomize=True, database=None, max_examples=100, **_COMMON)
settings.register_profile("explore", derandomize=False, max_examples=1000, **_COMMON)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture
def params() -> HexarotorParams:
    return HexarotorParams()


@pytest.fixture
def hover_action(params: HexarotorParams) -> np.ndarray:
    return np.full(params.n_rotors, params.hover_speed)
