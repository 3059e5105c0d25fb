"""Rotor geometry and control allocation for passively tilted multirotors.

The allocation is derived from the geometry (paper eqs. 31-34, NOTES E4), never typed in:
rotor ``k = 0..n-1`` sits at ``p_k = L R_z(zeta_k) e_x``, its thrust axis is
``a_k = R_z(zeta_k) R_x(s_k alpha) e_z`` with tilt sign ``s_k = (-1)^k``, and it spins with
sign ``c_k = (-1)^k``, so its reaction torque is ``c_k sigma f_k a_k``. The allocation matrix

.. math::  F = \\begin{bmatrix} a_0 & \\cdots & a_{n-1} \\\\
               p_0 \\times a_0 + c_0 \\sigma a_0 & \\cdots \\end{bmatrix}

maps rotor thrusts in N to the body wrench ``(force N, torque N m)`` (NOTES E5: ``k_f`` is not
inside ``F``; rotor speeds follow as ``omega = sqrt(f / k_f)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexa_gym.kinematics import rot_x, rot_z
from hexa_gym.params import HexarotorParams

Array = NDArray[np.float64]

DEFAULT_MAX_CONDITION = 1.0e3
"""Largest condition number of ``F`` accepted by :class:`Allocator` (default 14.7 at 20 deg)."""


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
    """Allocation matrix ``F`` (eq. 37 without ``k_f``, NOTES E4/E5), shape (6, n).

    ``F @ thrusts`` (N) gives the body wrench: force (N) then torque (N m), both in the body frame.
    """
    forces = geometry.axes.T  # (3, n)
    torques = np.cross(geometry.positions, geometry.axes).T + geometry.sigma * geometry.spin * forces
    return np.vstack([forces, torques])


@dataclass(frozen=True)
class AllocationResult:
    """Outcome of :meth:`Allocator.wrench_to_speeds`.

    Attributes
    ----------
    speeds:
        Rotor speeds in rad/s, shape (n,), within [0, omega_max].
    thrusts:
        Thrusts in N after clipping, shape (n,).
    saturated:
        Boolean mask, shape (n,): True where the unclipped thrust was below 0 or above the maximum.
    achieved_wrench:
        ``F @ thrusts``: the wrench the clipped thrusts actually give, shape (6,).
    """

    speeds: Array
    thrusts: Array
    saturated: NDArray[np.bool_]
    achieved_wrench: Array


class Allocator:
    """Wrench <-> thrust <-> rotor-speed maps for one airframe (eqs. 37-39, corrected).

    Raises ``ValueError`` if the allocation matrix is rank deficient or its condition number
    exceeds ``max_condition`` (for example ``alpha = 0``: coplanar rotors give no lateral force).

    Example
    -------
    >>> from hexa_gym.params import HexarotorParams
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
        self.matrix: Array = F
        self.condition_number = cond
        self.pinv: Array = np.linalg.pinv(F)
        self.k_f = params.k_f
        self.omega_max = params.omega_max
        self.max_thrust = params.max_thrust

    @property
    def n_rotors(self) -> int:
        return self.geometry.n_rotors

    def thrusts_to_wrench(self, thrusts: ArrayLike) -> Array:
        """Body wrench (force N, torque N m), shape (6,), from thrusts in N, shape (n,)."""
        return self.matrix @ np.asarray(thrusts, dtype=float)

    def speeds_to_wrench(self, speeds: ArrayLike) -> Array:
        """Body wrench from rotor speeds in rad/s: ``F (k_f omega^2)``."""
        w = np.asarray(speeds, dtype=float)
        return self.matrix @ (self.k_f * w * w)

    def wrench_to_thrusts(self, wrench: ArrayLike) -> Array:
        """Unclipped thrusts in N (possibly negative), shape (n,): ``F^+ wrench`` (eq. 38)."""
        return self.pinv @ np.asarray(wrench, dtype=float)

    def wrench_to_speeds(self, wrench: ArrayLike) -> AllocationResult:
        """Rotor speeds in rad/s for a body wrench, clipping thrusts to [0, k_f omega_max^2] (eq. 39)."""
        raw = self.pinv @ np.asarray(wrench, dtype=float)
        thrusts = np.clip(raw, 0.0, self.max_thrust)
        saturated = (raw < 0.0) | (raw > self.max_thrust)
        speeds = np.sqrt(thrusts / self.k_f)
        return AllocationResult(speeds, thrusts, saturated, self.matrix @ thrusts)
