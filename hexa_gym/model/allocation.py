"""Rotor geometry and control allocation for passively tilted multirotors.

The allocation is derived from the geometry (paper eqs. 31-34, docs/paper-notes.md#e4), never typed in:
rotor ``k = 0..n-1`` sits at ``p_k = L R_z(zeta_k) e_x``, its thrust axis is
``a_k = R_z(zeta_k) R_x(s_k alpha) e_z`` with tilt sign ``s_k = (-1)^k``, and it spins with
sign ``c_k = (-1)^k``, so its reaction torque is ``c_k sigma f_k a_k``. The allocation matrix

.. math::  F = \\begin{bmatrix} a_0 & \\cdots & a_{n-1} \\\\
               p_0 \\times a_0 + c_0 \\sigma a_0 & \\cdots \\end{bmatrix}

maps rotor thrusts in N to the body wrench ``(force N, torque N m)`` (docs/paper-notes.md#e5: ``k_f`` is not
inside ``F``; rotor speeds follow as ``omega = sqrt(f / k_f)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexa_gym.model.box_qp import BoxQP, box_least_squares, brute_force_box_least_squares  # noqa: F401 (importable from here)
from hexa_gym.model.kinematics import rot_x, rot_z
from hexa_gym.model.params import HexarotorParams

Array = NDArray[np.float64]


DEFAULT_MAX_CONDITION = 1.0e3
"""Largest condition number of ``F`` accepted by :class:`Allocator` (default 14.7 at 20 deg)."""

DEFAULT_PRIORITY: tuple[float, float, float, float, float, float] = (1.0, 1.0, 100.0, 30.0, 30.0, 0.3)
"""Weights of the saturated allocation on the *normalised* wrench error (fx, fy, fz, tx, ty, tz).

The wrench is normalised by the weight ``m g`` (forces) and ``m g L`` (torques), so each weight
compares like with like. When the rotors cannot give the requested wrench, the thrust (z force)
is kept first, then roll and pitch torque (they hold the attitude, hence every force direction),
then the lateral force; the yaw torque, whose authority is smallest and least urgent, gives way first."""
WRENCH_LIMIT = 1.0e6
"""Largest wrench component (N or N m) passed to the constrained solve; larger requests are scaled to it."""


@dataclass(frozen=True)
class RotorGeometry:
    """Where the rotors are and where they point, in the body frame.

    Attributes
    ----------
    positions:
        Rotor hub positions in m, shape (n, 3).
    axes:
        Unit thrust axes, shape (n, 3).
    spin:
        Spin signs (+1 or -1), shape (n,); the reaction torque is ``spin * sigma * thrust * axis``.
    sigma:
        Drag-torque-to-thrust ratio in m.
    """

    positions: Array
    axes: Array
    spin: Array
    sigma: float

    @property
    def n_rotors(self) -> int:
        return int(self.positions.shape[0])


def tilted_rotor_geometry(
    n_rotors: int,
    arm_length: float,
    alpha: float,
    sigma: float,
    arm_angles: ArrayLike | None = None,
    tilt_signs: ArrayLike | None = None,
    spin_signs: ArrayLike | None = None,
) -> RotorGeometry:
    """Geometry of a passively tilted multirotor (eqs. 31-34).

    Parameters
    ----------
    n_rotors:
        Number of rotors.
    arm_length:
        Arm length ``L`` in m.
    alpha:
        Tilt magnitude in rad, about each rotor's radial arm.
    sigma:
        Drag-torque-to-thrust ratio in m.
    arm_angles:
        Arm angles ``zeta_k`` in rad, shape (n,). Default ``k 2 pi / n``.
    tilt_signs, spin_signs:
        Signs, shape (n,). Default ``(-1)^k`` for both.
    """
    k = np.arange(n_rotors)
    alternating = np.where(k % 2 == 0, 1.0, -1.0)
    zeta = k * 2.0 * math.pi / n_rotors if arm_angles is None else np.asarray(arm_angles, float)
    tilt = alternating if tilt_signs is None else np.asarray(tilt_signs, float)
    spin = alternating if spin_signs is None else np.asarray(spin_signs, float)
    for name, arr in (("arm_angles", zeta), ("tilt_signs", tilt), ("spin_signs", spin)):
        if arr.shape != (n_rotors,):
            raise ValueError(f"{name} must have shape ({n_rotors},), got {arr.shape}")
    positions = np.empty((n_rotors, 3))
    axes = np.empty((n_rotors, 3))
    e_x, e_z = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    for i in range(n_rotors):
        Rz = rot_z(float(zeta[i]))
        positions[i] = arm_length * (Rz @ e_x)
        axes[i] = Rz @ rot_x(float(tilt[i]) * alpha) @ e_z
    return RotorGeometry(positions=positions, axes=axes, spin=spin, sigma=float(sigma))


def geometry_from_params(params: HexarotorParams) -> RotorGeometry:
    """The default alternating-tilt geometry for ``params``."""
    return tilted_rotor_geometry(params.n_rotors, params.arm_length, params.alpha, params.sigma)


def allocation_matrix(geometry: RotorGeometry) -> Array:
    """Allocation matrix ``F`` (eq. 37 without ``k_f``, docs/paper-notes.md#e4, #e5), shape (6, n).

    ``F @ thrusts`` (N) gives the body wrench: force (N) then torque (N m), both in the body frame.
    """
    forces = geometry.axes.T  # (3, n)
    torques = np.cross(geometry.positions, geometry.axes).T + geometry.sigma * geometry.spin * forces
    return np.vstack([forces, torques])


@dataclass(frozen=True)
class AllocationResult:
    """Outcome of :meth:`Allocator.wrench_to_speeds`, for one wrench (shapes below) or a batch (a leading ``m``).

    Attributes
    ----------
    speeds:
        Rotor speeds in rad/s, shape (n,), within [0, omega_max].
    thrusts:
        Thrusts in N, shape (n,), within [0, T_max]: the unconstrained ``F^+ u`` when it is
        feasible, else the prioritised box-constrained least-squares solution.
    saturated:
        Boolean mask, shape (n,): True where a rotor sits at 0 or at ``T_max``.
    achieved_wrench:
        ``F @ thrusts``: the wrench the rotors actually give, shape (6,).
    requested_wrench:
        The wrench asked for, shape (6,).
    """

    speeds: Array
    thrusts: Array
    saturated: NDArray[np.bool_]
    achieved_wrench: Array
    requested_wrench: Array


class Allocator:
    """Wrench <-> thrust <-> rotor-speed maps for one airframe (eqs. 37-39, corrected), saturation-aware.

    A requested wrench ``u`` maps to ``F^+ u`` (eq. 38) when those thrusts lie in ``[0, T_max]``.
    Otherwise the rotors get the thrusts that minimise the prioritised wrench error

    .. math:: \\min_{0 \\le f \\le T_{max}} \\; \\| W N^{-1} (F f - u) \\|^2

    (``N`` normalises forces by ``m g`` and torques by ``m g L``, ``W = diag(priority)``,
    :data:`DEFAULT_PRIORITY`), solved exactly by :class:`~hexa_gym.model.box_qp.BoxQP`. Clipping each rotor
    on its own instead (eq. 39) distorts the wrench: a roll request that drives one rotor below
    zero also adds a net upward force. Both one wrench (6,) and a batch (m, 6) are accepted.

    Raises ``ValueError`` if the allocation matrix is rank deficient or its condition number
    exceeds ``max_condition`` (for example ``alpha = 0``: coplanar rotors give no lateral force).

    Example
    -------
    >>> from hexa_gym.model.params import HexarotorParams
    >>> alloc = Allocator(HexarotorParams())
    >>> result = alloc.wrench_to_speeds([0, 0, 2.1 * 9.81, 0, 0, 0])
    >>> round(float(result.speeds[0]), 1)
    653.8
    """

    def __init__(
        self,
        params: HexarotorParams,
        geometry: RotorGeometry | None = None,
        max_condition: float = DEFAULT_MAX_CONDITION,
        priority: ArrayLike = DEFAULT_PRIORITY,
    ) -> None:
        self.params = params
        self.geometry = geometry_from_params(params) if geometry is None else geometry
        F = allocation_matrix(self.geometry)
        rank = np.linalg.matrix_rank(F)
        if rank < 6:
            raise ValueError(
                f"the allocation matrix has rank {rank} < 6: this geometry cannot make every body force "
                "and torque (coplanar rotors, alpha = 0, are singular); use a tilt in (0, 90) deg"
            )
        cond = float(np.linalg.cond(F))
        if not cond <= max_condition:
            raise ValueError(
                f"the allocation matrix is badly conditioned (condition number {cond:.3g} > "
                f"{max_condition:.3g}); increase the tilt angle "
                "or pass a larger max_condition"
            )
        w = np.asarray(priority, dtype=float)
        if w.shape != (6,) or not np.all(np.isfinite(w)) or not np.all(w > 0.0):
            raise ValueError(f"priority must be 6 finite weights > 0 (fx, fy, fz, tx, ty, tz), got {priority!r}")
        self.matrix: Array = F
        self.condition_number = cond
        self.pinv: Array = np.linalg.pinv(F)
        self.k_f = params.k_f
        self.omega_max = params.omega_max
        self.max_thrust = float(params.max_thrust)
        weight = params.mass * params.g
        scale = np.array([weight] * 3 + [weight * params.arm_length] * 3)
        self.priority = w
        A = (w / scale)[:, None] * F  # weighted, normalised wrench error per unit thrust
        n = F.shape[1]
        # more rotors than wrench components: a tiny pull towards F^+ u makes the solution unique
        self._H: Array = A.T @ A + (1e-9 * np.trace(A.T @ A) / n * np.eye(n) if n > 6 else 0.0)
        self._AtA = A.T @ A
        self._qp = BoxQP(self._H, self.max_thrust)  # remembers the active-set patterns it meets
        self._FtW = F.T * (w / scale) ** 2  # F^T diag(w / scale)^2: a wrench to the QP linear term

    @property
    def n_rotors(self) -> int:
        return self.geometry.n_rotors

    def thrusts_to_wrench(self, thrusts: ArrayLike) -> Array:
        """Body wrench (force N, torque N m), shape (6,) or (m, 6), from thrusts in N, shape (n,) or (m, n)."""
        return np.asarray(thrusts, dtype=float) @ self.matrix.T

    def speeds_to_wrench(self, speeds: ArrayLike) -> Array:
        """Body wrench from rotor speeds in rad/s: ``F (k_f omega^2)``."""
        w = np.asarray(speeds, dtype=float)
        return (self.k_f * w * w) @ self.matrix.T

    def wrench_to_thrusts(self, wrench: ArrayLike) -> Array:
        """Unclipped thrusts in N (possibly negative), shape (n,) or (m, n): ``F^+ wrench`` (eq. 38)."""
        return np.asarray(wrench, dtype=float) @ self.pinv.T

    def feasible_thrusts(self, wrench: ArrayLike) -> Array:
        """Thrusts in N within ``[0, T_max]`` that give ``wrench`` or, if none can, the prioritised nearest wrench.

        Exactly ``F^+ wrench`` where that is feasible. ``wrench``: shape (6,) or (m, 6).
        """
        u = np.asarray(wrench, dtype=float)
        T = self.max_thrust
        if u.ndim == 1:
            # fast path in plain floats: a finite wrench within WRENCH_LIMIT (so F^+ u cannot overflow, no errstate)
            # whose F^+ u is already within [0, T_max]; it buys more than 5 % of an unsaturated predict of PD or
            # ADRC (experiments/fastpath_check.py), and costs a saturated one a few list checks
            ul = u.tolist()
            if len(ul) == 6 and math.isfinite(sum(ul)) and -WRENCH_LIMIT <= min(ul) and max(ul) <= WRENCH_LIMIT:
                raw = self.pinv.dot(u)
                rl = raw.tolist()
                if 0.0 <= min(rl) and max(rl) <= T:
                    return raw
            with np.errstate(over="ignore", invalid="ignore"):
                raw = self.pinv.dot(u)  # dot: a third of matmul's overhead for one vector
            if raw.min() >= 0.0 and raw.max() <= T:  # NaN fails both: handled below
                return raw
            u, raw = self._bounded(u, raw)
            return self._qp.solve(self._c(raw, u), raw if self.n_rotors == 6 else None)
        with np.errstate(over="ignore", invalid="ignore"):
            raw = self.pinv @ u.T  # (n, m): columns, where the per-env min and max are fast
        bad = np.flatnonzero(~((raw.min(axis=0) >= 0.0) & (raw.max(axis=0) <= T)))
        if bad.size:
            uT, raw = self._bounded(u.T, raw)
            if self.n_rotors == 6:
                x0 = raw[:, bad]
                raw[:, bad] = self._qp.solve_columns(self._AtA @ x0, x0)
            else:
                raw[:, bad] = self._qp.solve_columns(self._FtW @ uT[:, bad])
        return np.ascontiguousarray(raw.T)

    def _bounded(self, u: Array, raw: Array) -> tuple[Array, Array]:
        """``ValueError`` for a non-finite wrench (6,) or wrenches (6, m); one beyond :data:`WRENCH_LIMIT` is
        scaled down to it (far outside what the rotors give, so the allocation is the same as for the limit's
        direction). Returns the wrench and ``F^+`` of it."""
        if np.abs(u).max() <= WRENCH_LIMIT:  # False for NaN too
            return u, raw
        if not np.isfinite(u).all():
            bad = u if u.ndim == 1 else u.T[~np.isfinite(u).all(axis=0)][0]
            raise ValueError(f"wrench must be finite (force N, torque N m), got {bad.tolist()}")
        u = u * np.minimum(1.0, WRENCH_LIMIT / np.abs(u).max(axis=0))
        return u, self.pinv @ u

    def _c(self, raw: Array, u: Array) -> Array:
        """Linear term ``A^T W u`` of the allocation QP (``= H F^+ u`` when F is square), for one wrench (6,) or
        the columns of (6, m)."""
        return self._AtA.dot(raw) if self.n_rotors == 6 else self._FtW.dot(u)

    def wrench_to_speeds(self, wrench: ArrayLike) -> AllocationResult:
        """Rotor speeds in rad/s for a body wrench (6,) or a batch (m, 6): :meth:`feasible_thrusts`, then
        ``omega = sqrt(f / k_f)`` (eq. 39)."""
        u = np.asarray(wrench, dtype=float)
        if u.shape[-1:] != (6,) or u.ndim > 2:
            raise ValueError(f"wrench must have shape (6,) or (m, 6) (force N, torque N m), got {u.shape}")
        thrusts = self.feasible_thrusts(u)
        saturated = (thrusts <= 0.0) | (thrusts >= self.max_thrust)
        speeds = np.sqrt(thrusts / self.k_f)
        return AllocationResult(speeds, thrusts, saturated, thrusts @ self.matrix.T, u)
