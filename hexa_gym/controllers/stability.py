"""Linear discrete-time stability checks for one control channel: pure numpy.

Each of the six channels (x, y, z, roll, pitch, yaw) is, after the ``B2^-1`` inversion of
eqs. 23-29, a double integrator driven through the motors' first-order lag. The controller runs
at ``dt`` with a zero-order hold. :func:`channel_spectral_radius` builds that sampled loop,
optionally with the linear part of the extended-state observer as the policies discretise it
(propagated over the last interval with the measurement interpolated between its last two samples
and the last applied command held),
and returns the spectral radius of its transition matrix: below 1 means stable. This is the
analysis behind docs/paper-notes.md#e9 and behind the default gains.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from hexa_gym.model.linalg import expm

Array = NDArray[np.float64]


def zoh_discretize(A: Array, B: Array, h: float) -> tuple[Array, Array]:
    """Exact zero-order-hold discretisation of ``x_dot = A x + B u`` over ``h`` s: ``(Ad, Bd)``."""
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    n, m = B.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n] = A
    big[:n, n:] = B
    E = expm(big * h)
    return E[:n, :n], E[:n, n:]


def observer_matrices(beta: tuple[float, float, float]) -> tuple[Array, Array]:
    """Continuous linear part of eq. 30 for one channel: ``z_dot = Ao z + Bo [y, b u, sign(e)]``.

    ``Ao`` is 3x3 and ``Bo`` is 3x3 with columns for the measurement ``y``, the input acceleration
    ``B2 u`` and the sign term (the last column is filled by the caller's sign gains).
    """
    b1, b2, b3 = beta
    Ao = np.array([[-b1, 1.0, 0.0], [-b2, 0.0, 1.0], [-b3, 0.0, 0.0]])
    Bo = np.array([[b1, 0.0, 0.0], [b2, 1.0, 0.0], [b3, 0.0, 0.0]])
    return Ao, Bo


@lru_cache(maxsize=512)
def observer_step(dt: float, beta: tuple[float, float, float]) -> tuple[Array, Array, Array]:
    """The linear ESO over ``dt``: ``Phi``, ``G`` (zero-order hold of (y, u)) and ``Gr`` (first-order hold of y)."""
    Ao, Bo = observer_matrices(beta)
    Phi, G = zoh_discretize(Ao, Bo[:, :2], dt)
    big = np.zeros((5, 5))
    big[:3, :3] = Ao
    big[:3, 3] = Bo[:, 0]
    big[3, 4] = 1.0
    Gr = expm(big * dt)[:3, 4] / dt
    for a in (Phi, G, Gr):
        a.setflags(write=False)
    return Phi, G, Gr


@lru_cache(maxsize=512)
def channel_spectral_radius(
    kp: float,
    kd: float,
    dt: float,
    tau: float,
    beta: tuple[float, float, float] | None = None,
    gain_ratio: float = 1.0,
) -> float:
    """Spectral radius of one sampled channel loop; < 1 means the loop is stable.

    Parameters
    ----------
    kp, kd:
        Proportional (1/s^2) and derivative (1/s) gains of ``v = kp e + kd e_dot``.
    dt:
        Control period in s (zero-order hold).
    tau:
        Motor time constant in s (first-order lag of the applied acceleration).
    beta:
        Observer gains ``(beta1, beta2, beta3)`` of eq. 30 (linear part); ``None`` for no observer
        (PD with exact cancellation).
    gain_ratio:
        True over nominal input effectiveness (1 = the model is right).
    """
    Ap = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0 / tau]])
    Bp = np.array([[0.0], [0.0], [gain_ratio / tau]])
    Ad, Bd = zoh_discretize(Ap, Bp, dt)
    K = np.array([kp, kd, 0.0])
    if beta is None:
        return float(np.max(np.abs(np.linalg.eigvals(Ad - np.outer(Bd[:, 0], K)))))
    Phi, G, Gr = observer_step(float(dt), tuple(float(b) for b in beta))  # Gr: first-order hold of the measurement
    # augmented state [plant x_k (3), observer z_{k-1} (3), u_{k-1}, y_{k-1}]
    Z = np.zeros((3, 8))
    Z[:, 3:6] = Phi
    Z[:, 7] += G[:, 0] - Gr  # y_{k-1}
    Z[:, 0] += Gr  # y_k = position
    Z[:, 6] += G[:, 1]  # last applied command
    U = np.zeros(8)
    U[0:3] = -K
    U -= Z[2]  # u_k = -K x_k - z3_k
    T = np.zeros((8, 8))
    T[0:3, 0:3] = Ad
    T[0:3] += np.outer(Bd[:, 0], U)
    T[3:6] = Z
    T[6] = U
    T[7, 0] = 1.0
    return float(np.max(np.abs(np.linalg.eigvals(T))))


def worst_spectral_radius(
    kp: float,
    kd: float,
    dt: float,
    taus: tuple[float, ...],
    beta: tuple[float, float, float] | None = None,
) -> float:
    """Largest :func:`channel_spectral_radius` over the motor time constants ``taus``."""
    return max(channel_spectral_radius(float(kp), float(kd), float(dt), float(t), beta) for t in taus)
