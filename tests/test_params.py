from dataclasses import FrozenInstanceError, replace

import numpy as np
import pytest

from hexa_gym.model.params import GRAVITY, HexarotorParams


def test_defaults_are_corrected_table_1(params):
    assert params.mass == 2.1
    np.testing.assert_allclose(params.inertia, (0.0347563, 0.0458929, 0.0977))
    assert params.arm_length == 0.215 and params.alpha_deg == 20.0
    assert params.k_f == 8.54858e-6 and params.sigma == 0.01 and params.omega_max == 1500.0
    assert (params.tau_up, params.tau_down) == (0.0125, 0.025)
    assert params.g == GRAVITY == 9.81


def test_hover_numbers_match_notes(params):
    # docs/paper-notes.md#corrected-table-1: 3.654 N and 653.8 rad/s per rotor.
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


def test_numpy_scalars_are_stored_as_plain_numbers():
    p = HexarotorParams(mass=np.float32(2.5), n_rotors=np.int64(6), inertia=np.array([0.04, 0.05, 0.08]))
    assert type(p.mass) is float and p.mass == 2.5 and type(p.n_rotors) is int
    assert p == HexarotorParams(mass=2.5, inertia=(0.04, 0.05, 0.08))  # same value, same params
    np.testing.assert_allclose(p.weight, 2.5 * GRAVITY)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"mass": True}, TypeError, "mass must be a finite number > 0 kg, got bool"),
        ({"k_f": np.bool_(True)}, TypeError, "k_f must be"),
        ({"mass": "2.1"}, TypeError, "mass must be"),
        ({"alpha_deg": 20 + 0j}, TypeError, "alpha_deg must be"),
        ({"n_rotors": 6.0}, TypeError, "n_rotors must be an integer"),
        ({"n_rotors": 10**6}, ValueError, r"n_rotors must be an integer in \[6, 64\]"),
        ({"inertia": (0.01, 0.01, 1.0)}, ValueError, "I_zz = 1.0 is more than 2 times the sum of the other two"),
        ({"inertia": (1.0, 0.01, 0.02)}, ValueError, "I_xx = 1.0"),
        ({"inertia": ("a", "b", "c")}, TypeError, "inertia must hold real numbers"),
        ({"mass": 1e308, "g": 1e308}, ValueError, "non-finite hover speed"),
        ({"omega_max": 1e200}, ValueError, "non-finite rotor thrust"),
    ],
    ids=lambda v: str(v),
)
def test_non_numbers_and_unphysical_values_are_rejected(kwargs, error, match):
    with pytest.raises(error, match=match):
        HexarotorParams(**kwargs)


def test_table_1_inertia_breaks_the_triangle_inequality_but_is_kept(params):
    # I_zz = 0.0977 > I_xx + I_yy = 0.0806492 kg m^2: no rigid body has these principal moments (a flat plate
    # reaches equality). The paper's airframe stays usable; typos far beyond it are rejected (see the test above).
    Ixx, Iyy, Izz = params.inertia
    assert Izz > Ixx + Iyy
    np.testing.assert_allclose(Izz / (Ixx + Iyy), 1.2114, atol=1e-4)
    HexarotorParams(inertia=(0.05, 0.05, 0.1))  # a flat plate: I_zz = I_xx + I_yy exactly


def test_inertia_randomized_by_20_percent_per_axis_is_still_accepted(params):
    # The worst corner of a +-20 % per-axis randomization: I_zz up, the other two down (docs/paper-notes.md#inertia).
    Ixx, Iyy, Izz = params.inertia
    worst = (0.8 * Ixx, 0.8 * Iyy, 1.2 * Izz)
    np.testing.assert_allclose(worst[2] / (worst[0] + worst[1]), 1.2 * 0.0977 / (0.8 * 0.0806492), rtol=1e-6)  # 1.82
    assert HexarotorParams(inertia=worst).inertia == pytest.approx(worst)
