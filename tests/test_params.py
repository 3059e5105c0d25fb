from dataclasses import FrozenInstanceError, replace

import numpy as np
import pytest

from hexa_gym.params import GRAVITY, HexarotorParams


def test_defaults_are_corrected_table_1(params):
    assert params.mass == 2.1
    np.testing.assert_allclose(params.inertia, (0.0347563, 0.0458929, 0.0977))
    assert params.arm_length == 0.215 and params.alpha_deg == 20.0
    assert params.k_f == 8.54858e-6 and params.sigma == 0.01 and params.omega_max == 1500.0
    assert (params.tau_up, params.tau_down) == (0.0125, 0.025)
    assert params.g == GRAVITY == 9.81


def test_hover_numbers_match_notes(params):
    # NOTES "Units and defaults": 3.654 N and 653.8 rad/s per rotor.
    np.testing.assert_allclose(params.hover_thrust, 3.654, atol=5e-4)
    np.testing.assert_allclose(params.hover_speed, 653.8, atol=0.05)
    np.testing.assert_allclose(6 * params.hover_thrust * np.cos(params.alpha), params.mass * GRAVITY)


def test_frozen(params):
    with pytest.raises(FrozenInstanceError):
        params.mass = 3.0


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("mass", -1.0, "mass must be"),
        ("mass", 0.0, "mass must be"),
        ("mass", float("nan"), "mass must be"),
        ("inertia", (0.03, -0.04, 0.09), r"inertia\[I_yy\]"),
        ("inertia", (0.03, 0.04), "3 diagonal entries"),
        ("alpha_deg", 0.0, r"alpha_deg must be in \(0, 90\)"),
        ("alpha_deg", 90.0, r"alpha_deg must be in \(0, 90\)"),
        ("omega_max", 600.0, "must exceed the hover speed"),
        ("k_f", 0.0, "k_f must be"),
        ("tau_up", -0.01, "tau_up must be"),
        ("sigma", -0.1, "sigma must be"),
    ],
    ids=lambda v: str(v),
)
def test_invalid_params_raise(params, field, value, match):
    with pytest.raises(ValueError, match=match):
        replace(params, **{field: value})


def test_rpm_omega_max_is_rejected_with_a_hint():
    with pytest.raises(ValueError, match="rad/s, not rpm"):
        HexarotorParams(omega_max=1500 * 2 * np.pi / 60)
