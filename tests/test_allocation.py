from dataclasses import replace

import numpy as np
import pytest

from hexa_gym.model.allocation import Allocator, allocation_matrix, geometry_from_params, tilted_rotor_geometry
from hexa_gym.model.params import GRAVITY, HexarotorParams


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
    # docs/paper-notes.md#e4: equal thrusts give [0, 0, 6 cos(alpha) f, 0, 0, 0].
    f = 3.0
    np.testing.assert_allclose(
        alloc.thrusts_to_wrench(np.full(6, f)), [0, 0, 6 * np.cos(params.alpha) * f, 0, 0, 0], atol=1e-12
    )


def test_rank_and_condition_number(alloc):
    assert np.linalg.matrix_rank(alloc.matrix) == 6
    np.testing.assert_allclose(alloc.condition_number, 14.7, atol=0.06)  # docs/paper-notes.md#e4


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


# ----------------------------------------------------------------------------- saturation-aware allocation
from hexa_gym.model.allocation import box_least_squares, brute_force_box_least_squares  # noqa: E402


def _random_wrenches(params, n, seed=0):
    rng = np.random.default_rng(seed)
    return np.column_stack(
        [
            rng.normal(0, 3, (n, 2)),
            rng.uniform(2, 3 * params.weight, n),
            rng.normal(0, 1.5, (n, 2)),
            rng.normal(0, 1, n),
        ]
    )


def test_feasible_wrench_gives_exactly_the_unconstrained_solution(alloc, params):
    U = _random_wrenches(params, 400)
    raw = U @ alloc.pinv.T
    feasible = (raw.min(axis=1) >= 0) & (raw.max(axis=1) <= params.max_thrust)
    assert feasible.sum() > 50
    np.testing.assert_array_equal(alloc.feasible_thrusts(U[feasible]), raw[feasible])
    for u in U[feasible][:20]:
        np.testing.assert_array_equal(alloc.feasible_thrusts(u), u @ alloc.pinv.T)


def test_infeasible_wrench_matches_brute_force_and_kkt(alloc, params):
    U = _random_wrenches(params, 400, seed=1)
    raw = U @ alloc.pinv.T
    bad = (raw.min(axis=1) < 0) | (raw.max(axis=1) > params.max_thrust)
    U = U[bad][:60]
    T = params.max_thrust
    # the weighted problem built independently: min || diag(w / scale) (F f - u) ||^2
    scale = np.array([params.weight] * 3 + [params.weight * params.arm_length] * 3)
    A = (alloc.priority / scale)[:, None] * alloc.matrix
    H = A.T @ A
    batch = alloc.feasible_thrusts(U)
    for u, fb in zip(U, batch):
        c = A.T @ ((alloc.priority / scale) * u)
        ref = brute_force_box_least_squares(H, c, T)
        np.testing.assert_allclose(fb, ref, atol=1e-7)
        np.testing.assert_allclose(alloc.feasible_thrusts(u), ref, atol=1e-7)
        g = H @ fb - c  # KKT: gradient >= 0 at 0, <= 0 at T_max, = 0 inside
        at0, atT = fb <= 1e-12, fb >= T - 1e-12
        assert at0.any() or atT.any()
        assert np.all(g[at0] >= -1e-6) and np.all(g[atT] <= 1e-6)
        np.testing.assert_allclose(g[~(at0 | atT)], 0.0, atol=1e-6)
        assert np.all(fb >= 0) and np.all(fb <= T)


def test_saturated_allocation_keeps_thrust_and_gives_up_yaw(alloc, params):
    """A yaw request beyond authority: per-rotor clipping changes fz; the prioritised solve keeps it."""
    u = np.array([0.0, 0.0, params.weight, 0.0, 0.0, 3.0])
    clipped = np.clip(u @ alloc.pinv.T, 0, params.max_thrust) @ alloc.matrix.T
    res = alloc.wrench_to_speeds(u)
    assert res.saturated.any()
    assert abs(clipped[2] - params.weight) > 1.0  # the naive clip distorts the thrust by > 1 N
    np.testing.assert_allclose(res.achieved_wrench[2], params.weight, atol=0.05)
    np.testing.assert_allclose(res.achieved_wrench[3:5], 0.0, atol=0.02)
    assert 0 < res.achieved_wrench[5] < 3.0  # yaw gives way
    np.testing.assert_array_equal(res.requested_wrench, u)


def test_box_least_squares_finishes_cycling_rows_with_the_active_set_method(alloc, params):
    U = _random_wrenches(params, 200, seed=2)
    raw = U @ alloc.pinv.T
    bad = (raw.min(axis=1) < 0) | (raw.max(axis=1) > params.max_thrust)
    C = raw[bad] @ alloc._AtA
    one_iteration = box_least_squares(alloc._H, C, params.max_thrust, raw[bad], max_iter=1)
    np.testing.assert_allclose(one_iteration, alloc.feasible_thrusts(U[bad]), atol=1e-7)


def test_bad_wrench_shape_raises(alloc):
    with pytest.raises(ValueError, match="wrench must have shape"):
        alloc.wrench_to_speeds(np.zeros(5))


def test_huge_and_non_finite_wrenches(alloc, params):
    """Issue 11 #3: [1e308, -1e308] * 3 overflowed the allocation into NaN speeds."""
    res = alloc.wrench_to_speeds(np.array([1e308, -1e308] * 3))
    assert np.all(np.isfinite(res.speeds)) and np.all((res.speeds >= 0) & (res.speeds <= params.omega_max))
    same = alloc.wrench_to_speeds(np.array([1e6, -1e6] * 3))  # the same direction at the limit
    np.testing.assert_allclose(res.speeds, same.speeds)
    with pytest.raises(ValueError, match="wrench must be finite"):
        alloc.wrench_to_speeds(np.array([np.nan, 0, 20.0, 0, 0, 0]))


@pytest.mark.parametrize("k", range(6))
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf], ids=["nan", "inf", "-inf"])
def test_a_non_finite_entry_anywhere_is_rejected(alloc, params, k, bad):
    """The one-wrench fast path checks finiteness in plain floats; a NaN or inf in any position still gets the
    ValueError (Python's min/max alone would miss a NaN that is not first), never NaN thrusts."""
    u = alloc.matrix @ np.full(params.n_rotors, 0.5 * params.max_thrust)  # comfortably feasible
    np.testing.assert_array_equal(alloc.feasible_thrusts(u), alloc.pinv @ u)
    u[k] = bad
    with pytest.raises(ValueError, match="wrench must be finite"):
        alloc.feasible_thrusts(u)
