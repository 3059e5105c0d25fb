"""Shared fixtures."""

from __future__ import annotations

import numpy as np
import pytest

import hexa_gym  # noqa: F401  (registers TiltedHexarotor-v0)
from hexa_gym.params import HexarotorParams


@pytest.fixture
def params() -> HexarotorParams:
    return HexarotorParams()


@pytest.fixture
def hover_action(params: HexarotorParams) -> np.ndarray:
    return np.full(params.n_rotors, params.hover_speed)
