from dataclasses import replace

import numpy as np
import pytest

from hexa_gym.allocation import Allocator, allocation_matrix, geometry_from_params, tilted_rotor_geometry
from hexa_gym.params import GRAVITY, HexarotorParams


@pytest.fixture
def alloc(params):
    return Allocator(params)


def test_geometry_follows_eqs_31_to_34(params):
    g = geometry_from_params(params)
    a = params.alpha
    np.testing.assert_allclose(np.linalg.norm(g.positions, axis=1), params.arm_length)
    np.testing.assert_allclose(np.linalg.norm(g.axes, axis=1), 1.0)
    # rotor 0 on +x tilted by +alpha about x: axis (0, -sin a, cos a); rotor 1 at 60 deg tilted by -alpha
    np.testing.assert_allclose(g.axes[0], [0.0, -np.sin(a), np.cos(a)], atol=1e-12)
    np.testing.assert_allclose(g.positions[1], params.arm_length * np.array([0.5, np.sqrt(3) / 2, 0]), atol=1e-12)
    np.testing.assert_allclose(g.spin, [1, -1, 1, -1, 1, -1])


def test_equal_thrusts_give_pure_vertical_force(alloc, params):
    # NOTES E4: equal thrusts give [0, 0, 6 cos(alpha) f, 0, 0, 0].
    f = 3.0
    np.testing.assert_allclose(
        alloc.thrusts_to_wrench(np.full(6, f)), [0, 0, 6 * np.cos(params.alpha) * f, 0, 0, 0], atol=1e-12
    )


def test_rank_and_condition_number(alloc):
    assert np.linalg.matrix_rank(alloc.matrix) == 6
    np.testing.assert_allclose(alloc.condition_number, 14.7, atol=0.06)  # NOTES E4


def test_torque_column_is_lever_arm_plus_drag(params):
    g = geometry_from_params(params)
    F = allocation_matrix(g)
    k = 3
    expected = np.cross(g.positions[k], g.axes[k]) + g.spin[k] * params.sigma * g.axes[k]
    np.testing.assert_allclose(F[3:, k], expected)


def test_hover_wrench_gives_hover_speeds(alloc, params):
    res = alloc.wrench_to_speeds([0, 0, params.mass * GRAVITY, 0, 0, 0])
    np.testing.assert_allclose(res.speeds, params.hover_speed, rtol=1e-12)
    assert not res.saturated.any()


def test_round_trip_wrench_speeds(alloc):
    wrench = np.array([0.4, -0.3, 21.0, 0.2, -0.1, 0.05])
    res = alloc.wrench_to_speeds(wrench)
    np.testing.assert_allclose(alloc.speeds_to_wrench(res.speeds), wrench, atol=1e-9)
    np.testing.assert_allclose(res.achieved_wrench, wrench, atol=1e-9)


def test_saturation_is_clipped_and_reported(alloc, params):
    res = alloc.wrench_to_speeds([0, 0, 21.0, 50.0, 0, 0])  # far more roll torque than the rotors have
    assert res.saturated.any()
    assert np.all(res.speeds >= 0) and np.all(res.speeds <= params.omega_max)
    assert np.all(res.thrusts >= 0) and np.all(res.thrusts <= params.max_thrust + 1e-9)


def test_alpha_zero_geometry_is_singular(params):
    g = tilted_rotor_geometry(6, params.arm_length, 0.0, params.sigma)
    with pytest.raises(ValueError, match="rank 4 < 6"):
        Allocator(params, geometry=g)


def test_badly_conditioned_geometry_raises(params):
    with pytest.raises(ValueError, match="badly conditioned"):
        Allocator(replace(params, alpha_deg=0.001))


def test_other_rotor_counts_work():
    p8 = HexarotorParams(n_rotors=8)
    alloc = Allocator(p8)
    assert alloc.matrix.shape == (6, 8)
    res = alloc.wrench_to_speeds([0, 0, p8.weight, 0, 0, 0])
    np.testing.assert_allclose(res.speeds, p8.hover_speed, rtol=1e-9)
