"""Base class of the classical policies: the stable-baselines3 ``predict`` interface.

A policy maps the env's observation (:mod:`hexa_gym.observation`) to rotor speed commands in
rad/s (or to a body wrench for envs built with ``action_mode="wrench"``). Every classical law
here computes a desired acceleration ``a`` (6,) in the paper's coordinates, turns it into the
body wrench ``u = B2(eta)^-1 a`` (eq. 23 and after) with the *nominal* params it was given, and
allocates it to rotor speeds (eqs. 38-39). Internal state (observer estimates, step counters)
lives in one "memory" per env, so a batch of observations from a vectorised env, shape
``(n_envs, 30)``, is handled env by env.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexa_gym.allocation import Allocator
from hexa_gym.observation import FIELD_NAMES, OBS_SIZE
from hexa_gym.params import HexarotorParams

Array = NDArray[np.float64]

DEFAULT_CONTROL_HZ = 250.0
"""The env's default control rate in Hz."""

_TWO_PI = 2.0 * math.pi


class ClassicalPolicy(ABC):
    """Deterministic policy with the stable-baselines3 ``predict`` signature.

    Parameters
    ----------
    params:
        Nominal airframe the controller believes in (default :class:`HexarotorParams()`); the
        env may simulate different true params.
    control_hz:
        Rate at which ``predict`` is called, Hz (default 250, the env's default). Ignored when
        ``control_dt`` is given.
    control_dt:
        Control period in s.
    action_mode:
        ``"speeds"`` (default): rotor speeds in rad/s, shape (n_rotors,). ``"wrench"``: the body
        wrench (N, N m), shape (6,), already limited to what the rotors can give.
    dtype:
        dtype of the returned action (default float64; :meth:`from_env` uses the env's).
    """

    def __init__(
        self,
        params: HexarotorParams | None = None,
        control_hz: float = DEFAULT_CONTROL_HZ,
        control_dt: float | None = None,
        action_mode: Literal["speeds", "wrench"] = "speeds",
        dtype: Any = np.float64,
    ) -> None:
        self.params = HexarotorParams() if params is None else params
        if not isinstance(self.params, HexarotorParams):
            raise TypeError(f"params must be a HexarotorParams, got {type(params).__name__}")
        if control_dt is None:
            hz = float(control_hz)
            dt = 1.0 / hz if math.isfinite(hz) and hz > 0.0 else float("nan")
        else:
            dt = float(control_dt)
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(
                f"the control period must be a finite number > 0 s, got control_dt={control_dt!r}, control_hz={control_hz!r}"
            )
        if action_mode not in ("speeds", "wrench"):
            raise ValueError(f"action_mode must be 'speeds' or 'wrench', got {action_mode!r}")
        self.control_dt = dt
        self.action_mode = action_mode
        self.dtype = np.dtype(dtype)
        self.allocator = Allocator(self.params)
        self._mass = float(self.params.mass)
        self._inertia = np.asarray(self.params.inertia, dtype=float)
        self._inertia_l = [float(v) for v in self.params.inertia]
        self._F = self.allocator.matrix
        self._inv_k_f = 1.0 / float(self.params.k_f)
        self._memories: list[Any] = [self._new_memory()]

    # --------------------------------------------------------------- construction
    @classmethod
    def from_env(cls, env: Any, **kwargs: Any) -> ClassicalPolicy:
        """Build a policy matched to ``env.unwrapped``'s control period, nominal params and action mode.

        Keyword arguments override (for example ``params=`` for a deliberately wrong model).
        """
        base = env.unwrapped if hasattr(env, "unwrapped") else env
        kwargs.setdefault("params", getattr(base, "params", None))
        kwargs.setdefault("control_dt", float(base.control_dt))
        kwargs.setdefault("action_mode", getattr(base, "action_mode", "speeds"))
        space = getattr(env, "action_space", None)
        if space is not None and getattr(space, "dtype", None) is not None:
            kwargs.setdefault("dtype", space.dtype)
        return cls(**kwargs)

    # --------------------------------------------------------------- interface
    def predict(
        self,
        observation: ArrayLike,
        state: Any = None,
        episode_start: ArrayLike | None = None,
        deterministic: bool = True,
    ) -> tuple[Array, Any]:
        """Action for ``observation`` (SB3 signature); returns ``(action, state)``.

        Parameters
        ----------
        observation:
            Shape (30,) for one env, or (n_envs, 30) for a vectorised env.
        state:
            Passed through unchanged (the policy keeps its own internal state).
        episode_start:
            Bool, scalar or shape (n_envs,): where True, that env's internal state is reset
            before acting.
        deterministic:
            Ignored: these policies are deterministic.

        Returns
        -------
        action:
            Rotor speeds in rad/s, shape (n_rotors,) or (n_envs, n_rotors) (or body wrenches of
            shape (6,) / (n_envs, 6) in wrench mode).
        state:
            ``state``, unchanged.
        """
        del deterministic
        obs = np.asarray(observation, dtype=np.float64)
        if obs.ndim == 1:
            if obs.shape[0] != OBS_SIZE:
                raise ValueError(f"observation must have shape ({OBS_SIZE},) or (n_envs, {OBS_SIZE}), got {obs.shape}")
            self._check_finite(obs)
            if len(self._memories) != 1:
                self._memories = [self._new_memory()]
            if episode_start is not None and bool(np.any(episode_start)):
                self._memories[0] = self._new_memory()
            return self._act(obs, self._memories[0]).astype(self.dtype, copy=False), state
        if obs.ndim != 2 or obs.shape[1] != OBS_SIZE:
            raise ValueError(f"observation must have shape ({OBS_SIZE},) or (n_envs, {OBS_SIZE}), got {obs.shape}")
        n = obs.shape[0]
        self._check_finite(obs)
        if len(self._memories) != n:
            self._memories = [self._new_memory() for _ in range(n)]
        starts = (
            np.zeros(n, dtype=bool) if episode_start is None else np.broadcast_to(np.asarray(episode_start, bool), (n,))
        )
        actions = []
        for i in range(n):
            if starts[i]:
                self._memories[i] = self._new_memory()
            actions.append(self._act(obs[i], self._memories[i]))
        return np.stack(actions).astype(self.dtype, copy=False), state

    def reset(self) -> None:
        """Clear the internal state of every env."""
        self._memories = [self._new_memory() for _ in self._memories]

    def __call__(self, observation: ArrayLike) -> Array:
        """``predict(observation)[0]``."""
        return self.predict(observation)[0]

    @property
    def memory(self) -> Any:
        """Internal state of the first (or only) env."""
        return self._memories[0]

    @property
    def last_wrench(self) -> Array:
        """Body wrench (N, N m) the law asked for at the last step of the first env, before saturation."""
        return np.array(self.memory.last_wrench)

    @property
    def requested_wrench(self) -> Array:
        """Same as :attr:`last_wrench`: the wrench (N, N m) requested at the last step of the first env."""
        return np.array(self.memory.last_wrench)

    @property
    def delivered_wrench(self) -> Array:
        """Body wrench (N, N m) the allocated thrusts give at the last step of the first env (after saturation)."""
        return np.array(self.memory.last_achieved)

    @property
    def saturated(self) -> bool:
        """Whether the rotors could not give the requested wrench at the last step of the first env."""
        req, got = self.memory.last_wrench, self.memory.last_achieved
        return bool(np.max(np.abs(np.subtract(req, got))) > 1e-9 * (1.0 + float(np.max(np.abs(req)))))

    # --------------------------------------------------------------- subclass hooks
    @abstractmethod
    def _new_memory(self) -> Any:
        """Fresh internal state for one env."""

    @abstractmethod
    def _act(self, obs: Array, memory: Any) -> Array:
        """Action for one validated observation of shape (30,)."""

    # --------------------------------------------------------------- shared math
    @staticmethod
    def _check_finite(obs: Array) -> None:
        if not math.isfinite(float(obs.sum())) and not np.all(np.isfinite(obs)):
            flat = obs.reshape(-1, OBS_SIZE)
            bad = [FIELD_NAMES[j] for j in sorted(set((np.flatnonzero(~np.isfinite(flat)) % OBS_SIZE).tolist()))]
            raise ValueError(f"observation has non-finite entries: {', '.join(bad)}")

    def _wrench_from_accel(self, a: list[float], eta: list[float]) -> tuple[list[float], tuple[float, ...]]:
        """``u = B2(eta)^-1 a = (m R_b^T a_p, I_b Omega a_eta)`` in N and N m (closed form, floats).

        Returns the wrench and a cache of ``R_b`` (row-major, 9 entries) and ``(sin phi, cos phi,
        sin theta, cos theta)`` for :meth:`_accel_from_wrench`.
        """
        phi, theta, psi = eta
        sf, cf = math.sin(phi), math.cos(phi)
        st, ct = math.sin(theta), math.cos(theta)
        sp, cp = math.sin(psi), math.cos(psi)
        r00, r01, r02 = cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf
        r10, r11, r12 = sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf
        r20, r21, r22 = -st, ct * sf, ct * cf
        m = self._mass
        I0, I1, I2 = self._inertia_l
        ax, ay, az, a4, a5, a6 = a
        u = [
            m * (r00 * ax + r10 * ay + r20 * az),
            m * (r01 * ax + r11 * ay + r21 * az),
            m * (r02 * ax + r12 * ay + r22 * az),
            I0 * (a4 - st * a6),
            I1 * (cf * a5 + ct * sf * a6),
            I2 * (-sf * a5 + ct * cf * a6),
        ]
        return u, (r00, r01, r02, r10, r11, r12, r20, r21, r22, sf, cf, st, ct)

    def _accel_from_wrench(self, u: list[float], cache: tuple[float, ...]) -> list[float]:
        """``B2(eta) u = (R_b u_f / m, Omega^-1 I_b^-1 u_tau)`` in m/s^2 and rad/s^2 (closed form)."""
        r00, r01, r02, r10, r11, r12, r20, r21, r22, sf, cf, st, ct = cache
        fx, fy, fz, tx, ty, tz = u
        inv_m = 1.0 / self._mass
        I0, I1, I2 = self._inertia_l
        p, q, r = tx / I0, ty / I1, tz / I2
        k = (q * sf + r * cf) / ct
        return [
            (r00 * fx + r01 * fy + r02 * fz) * inv_m,
            (r10 * fx + r11 * fy + r12 * fz) * inv_m,
            (r20 * fx + r21 * fy + r22 * fz) * inv_m,
            p + k * st,
            q * cf - r * sf,
            k,
        ]

    @staticmethod
    def _errors(ol: list[float]) -> tuple[list[float], list[float]]:
        """``x1~ = x1d - x1`` (angles wrapped to [-pi, pi)) and ``x2~ = x2d - x2`` from a listed observation."""
        e1 = [ol[12 + i] - ol[i] for i in range(6)]
        for i in (3, 4, 5):
            if not -math.pi <= e1[i] < math.pi:
                e1[i] -= _TWO_PI * math.floor((e1[i] + math.pi) / _TWO_PI)
        e2 = [ol[18 + i] - ol[6 + i] for i in range(6)]
        return e1, e2

    def _allocate(self, u: list[float] | Array) -> tuple[Array, Array]:
        """Action and the wrench the rotors actually give (eqs. 38-39, saturation-aware).

        The thrusts are :meth:`hexa_gym.allocation.Allocator.feasible_thrusts`: exactly ``F^+ u``
        when that lies in ``[0, T_max]``, else the prioritised box-constrained least-squares
        solution (thrust and roll/pitch kept first). Returns ``(action, achieved_wrench)``.
        """
        thrusts = self.allocator.feasible_thrusts(np.asarray(u, dtype=float))
        achieved = self._F @ thrusts
        if self.action_mode == "wrench":
            return achieved, achieved
        return np.sqrt(thrusts * self._inv_k_f), achieved
