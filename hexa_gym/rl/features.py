"""The residual's observation features and action mapping, as array functions: one vehicle or N at once.

One formula serves the single-env :class:`~hexa_gym.rl.residual.ResidualActionWrapper`, the batched
:class:`~hexa_gym.rl.vector_residual.VectorResidualWrapper` and :class:`~hexa_gym.rl.policy.ResidualPolicy`:
every function takes observations of shape (30,) or (N, 30) and returns the matching leading shape.

- :func:`leaky_integral`: the leaky integral of the position error, ``I <- exp(-dt / tau) I + dt e_p``.
- :func:`residual_features`: the 21 normalised, clipped features (layout in :data:`FEATURE_NAMES`).
- :func:`applied_residual`: the policy's residual clipped to its scale and shrunk by the dead band.
- :func:`residual_speeds`: base rotor speeds plus a residual wrench (world force N, body torque N m), added in
  wrench space and allocated back with the same clipping as every other policy (eqs. 38-39).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexa_gym.model.kinematics import matrix_from_euler, rotate_back, wrap_angle
from hexa_gym.rl.config import ResidualConfig
from hexa_gym.task.observation import EULER, EULER_RATES, OBS_SIZE, POSITION, REF_ACC, REF_POSE, REF_VEL, VELOCITY

try:  # a batch's rotation in one compiled loop over the same kernels (pip install numba)
    from hexa_gym.model import _numba_kernels as _compiled
except ImportError:  # pragma: no cover - depends on the environment
    _compiled = None  # type: ignore[assignment]

if TYPE_CHECKING:
    from hexa_gym.model.allocation import Allocator

Array = NDArray[np.float64]

FEATURE_NAMES: tuple[str, ...] = (
    *(f"e_{q}" for q in ("x", "y", "z", "phi", "theta", "psi")),
    *(f"e_d{q}" for q in ("x", "y", "z", "phi", "theta", "psi")),
    "phi",
    "theta",
    "sin_e_psi",
    *(f"ref_dd{q}" for q in ("x", "y", "z")),
    *(f"int_e_{q}" for q in ("x", "y", "z")),
)
"""Name of each feature, in order: pose error (yaw wrapped), pose-rate error, roll and pitch, the yaw error's
sine, the reference acceleration and the leaky integral of the position error."""

N_FEATURES = len(FEATURE_NAMES)

ERROR_FEATURES: tuple[bool, ...] = tuple(n.startswith(("e_", "int_e_", "sin_e_")) for n in FEATURE_NAMES)
"""Which features are tracking errors (pose and rate errors, the yaw error's sine, the integral of the position
error): all zero when the base tracks perfectly. The others (roll, pitch, reference acceleration) are context."""


def _observations(obs: ArrayLike) -> Array:
    o = np.asarray(obs, dtype=np.float64)
    if o.shape[-1:] != (OBS_SIZE,) or o.ndim > 2:
        raise ValueError(f"observation must have shape ({OBS_SIZE},) or (n_envs, {OBS_SIZE}), got {o.shape}")
    return o


def position_error(obs: ArrayLike) -> Array:
    """Reference minus measured position in m, shape (3,) or (N, 3)."""
    o = _observations(obs)
    return o[..., REF_POSE][..., :3] - o[..., POSITION]


def leaky_integral(integral: ArrayLike, obs: ArrayLike, dt: float, tau_s: float) -> Array:
    """The leaky integral of the position error advanced by ``dt`` s: ``exp(-dt / tau_s) I + dt e_p`` (m s)."""
    return math.exp(-dt / tau_s) * np.asarray(integral, dtype=np.float64) + dt * position_error(obs)


def residual_features(obs: ArrayLike, integral: ArrayLike, config: ResidualConfig) -> NDArray[np.float32]:
    """The residual's input (:data:`FEATURE_NAMES`), each quantity over its scale in ``config``, clipped to
    ``+-config.clip``; float32 of shape (21,) for an observation (30,), (N, 21) for (N, 30).

    ``integral`` is the leaky integral of the position error (:func:`leaky_integral`), (3,) or (N, 3).
    """
    o = _observations(obs)
    c = config
    ref = o[..., REF_POSE]
    e_eta = wrap_angle(ref[..., 3:] - o[..., EULER])
    f = np.concatenate(
        [
            (ref[..., :3] - o[..., POSITION]) / c.position_scale_m,
            e_eta / c.attitude_scale_rad,
            (o[..., REF_VEL][..., :3] - o[..., VELOCITY]) / c.velocity_scale_ms,
            (o[..., REF_VEL][..., 3:] - o[..., EULER_RATES]) / c.rate_scale_rads,
            o[..., EULER][..., :2] / c.attitude_scale_rad,
            np.sin(e_eta[..., 2:3]),
            o[..., REF_ACC][..., :3] / c.accel_scale_ms2,
            np.asarray(integral, dtype=np.float64) / c.integral_scale_ms,
        ],
        axis=-1,
    )
    return np.clip(f, -c.clip, c.clip).astype(np.float32)


def world_to_body(force: ArrayLike, euler: ArrayLike) -> Array:
    """``R_b(eta)^T f``: world vectors (3,) or (N, 3) in body axes, for Euler angles (3,) or (N, 3) in rad."""
    f = np.asarray(force, dtype=np.float64)
    e = np.asarray(euler, dtype=np.float64)
    if _compiled is not None and f.ndim == 2 and e.shape == f.shape and f.shape[1] == 3:  # the same kernels, one loop
        return _compiled.rotate_back_rows(e, f)
    r = matrix_from_euler(e[..., 0], e[..., 1], e[..., 2])
    return np.stack(rotate_back(r, f[..., 0], f[..., 1], f[..., 2]), axis=-1)


def applied_residual(residual: ArrayLike, config: ResidualConfig) -> Array:
    """The residual wrench applied for the policy's ``residual`` (world force N, body torque N m), (6,) or (N, 6).

    Clipped to ``+-config.scale``, then shrunk by the dead band ``d = config.deadband`` (a fraction of the
    scale): ``sign(r) max(|r| - d scale, 0) / (1 - d)``, so a small output is exactly zero (the base alone) and
    full scale stays full scale. ``d = 0``: the clipped residual.
    """
    scale = np.asarray(config.scale, dtype=np.float64)
    r = np.clip(np.asarray(residual, dtype=np.float64), -scale, scale)
    d = config.deadband
    if d == 0.0:
        return r
    return np.sign(r) * np.maximum(np.abs(r) - d * scale, 0.0) / (1.0 - d)


def residual_speeds(
    allocator: Allocator,
    base_speeds: ArrayLike | None,
    residual: ArrayLike,
    euler: ArrayLike,
    base_wrench: ArrayLike | None = None,
) -> tuple[Array, Array]:
    """Rotor speeds for ``base`` plus ``residual`` added in wrench space (one vehicle or N).

    Parameters
    ----------
    allocator:
        The nominal allocation.
    base_speeds:
        The base policy's rotor speeds in rad/s, (n,) or (N, n); ignored when ``base_wrench`` is given.
    residual:
        World force (N, 3) and body torque (N m, 3) in physical units, (6,) or (N, 6).
    euler:
        Current attitude (phi, theta, psi) in rad, (3,) or (N, 3), to rotate the world force into the body frame.
    base_wrench:
        The base's body wrench (N, N m), (6,) or (N, 6), for a base that gives one
        (:class:`~hexa_gym.rl.feedforward.GravityFeedforward`): no round trip through rotor speeds.

    Returns
    -------
    speeds, wrench:
        The allocated rotor speeds (rad/s) and the body wrench they were allocated for (base wrench + residual),
        (n,) / (6,) or (N, n) / (N, 6).
    """
    r = np.asarray(residual, dtype=np.float64)
    if base_wrench is None:
        wrench = allocator.speeds_to_wrench(base_speeds)
    else:
        wrench = np.array(base_wrench, dtype=np.float64)
    wrench[..., :3] += world_to_body(r[..., :3], euler)
    wrench[..., 3:] += r[..., 3:]
    return allocator.wrench_to_speeds(wrench).speeds, wrench
