"""Base class of the classical policies: the stable-baselines3 ``predict`` interface.

A policy maps the env's observation (:mod:`hexa_gym.task.observation`) to rotor speed commands in
rad/s (or to a body wrench for envs built with ``action_mode="wrench"``). Every classical law
here computes a desired acceleration ``a`` (6,) in the paper's coordinates, turns it into the
body wrench ``u = B2(eta)^-1 a`` (eq. 23 and after) with the *nominal* params it was given, and
allocates it to rotor speeds (eqs. 38-39, saturation-aware). Internal state (observer estimates,
step counters) lives in a "memory": one observation (30,) uses a memory of floats, a batch from a
vectorised env, shape ``(n_envs, 30)``, one memory of arrays with a leading (or channel-stacked)
env axis, so a batch costs array operations, not a Python loop over envs.

**One formula for both.** The laws are written once, on "columns": ``o[k]`` is observation entry
``k``, a float for one env (a list of floats) or an array of shape (n_envs,) (rows of ``obs.T``).
Only ``+ - * /``, the functions of :mod:`hexa_gym.controllers.law_ops` (``math`` for floats, numpy for arrays) and the component
kernels of :mod:`hexa_gym.model.kinematics` and :mod:`hexa_gym.model.dynamics` (``R_b``, ``B2``, ``B2^-1``, ``delta_1``)
appear in them, so the same lines serve a single env (fast scalar Python) and a batch.
"""

from __future__ import annotations

import copy
import math
import operator
from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexa_gym import validation
from hexa_gym.controllers.law_ops import SCALAR_OPS
from hexa_gym.controllers.policy_io import list_memory, observation_batch, renew_memory
from hexa_gym.model.allocation import Allocator
from hexa_gym.model.dynamics import acceleration_from_wrench, wrench_from_acceleration
from hexa_gym.model.kinematics import euler_sincos, matrix_from_sincos, stack_components
from hexa_gym.model.params import DEFAULT_CONTROL_HZ, HexarotorParams
from hexa_gym.task.observation import EULER, REF_POSE, REF_VEL, X1, X2

try:  # the batch step's wrench and acceleration in compiled loops over the same kernels (pip install numba)
    from hexa_gym.controllers import _numba
except ImportError:  # pragma: no cover - depends on the environment
    _numba = None  # type: ignore[assignment]

Array = NDArray[np.float64]


MAX_CONTROL_DT_S = 1.0
"""Longest control period a policy accepts, s (1 Hz: far slower than any loop that can fly this airframe)."""
MIN_CONTROL_DT_S = 1e-6
"""Shortest control period a policy accepts, s (1 MHz)."""


def resolve_params(params: Any) -> HexarotorParams:
    """``params`` (None: the nominal :class:`HexarotorParams`), else ``TypeError`` naming it."""
    if params is None:
        return HexarotorParams()
    if not isinstance(params, HexarotorParams):
        raise TypeError(
            f"params must be a HexarotorParams or None, got {type(params).__name__} {params!r} "
            "(for a dict use HexarotorParams(**d))"
        )
    return params


def control_period(control_hz: Any, control_dt: Any) -> float:
    """The control period in s from ``control_dt`` (s) if given, else ``1 / control_hz``; errors name the argument.

    Allowed: ``control_dt`` in [:data:`MIN_CONTROL_DT_S`, :data:`MAX_CONTROL_DT_S`] s, or ``control_hz`` with
    ``1 / control_hz`` in that range.
    """
    lo, hi = MIN_CONTROL_DT_S, MAX_CONTROL_DT_S
    if control_dt is not None:
        return validation.check_range("control_dt (the control period)", control_dt, lo, hi, "s")
    hz = validation.as_real("control_hz", control_hz, "Hz")
    if not (math.isfinite(hz) and 1.0 / hi <= hz <= 1.0 / lo):
        raise ValueError(
            f"control_hz must be in [{1.0 / hi:g}, {1.0 / lo:g}] Hz (the control period 1/control_hz in "
            f"[{lo:g}, {hi:g}] s), got {control_hz!r}"
        )
    return 1.0 / hz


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
        self.params = resolve_params(params)
        self.control_dt = control_period(control_hz, control_dt)
        if action_mode not in ("speeds", "wrench"):
            raise ValueError(f"action_mode must be 'speeds' or 'wrench', got {action_mode!r}")
        self.action_mode = action_mode
        try:
            self.dtype = np.dtype(dtype)
        except TypeError as exc:
            raise TypeError(f"dtype must be a floating-point dtype (float32, float64), got {dtype!r}") from exc
        if not np.issubdtype(self.dtype, np.floating):
            raise TypeError(
                f"dtype must be a floating-point dtype (float32, float64), got {self.dtype}: "
                "rotor speeds of up to 1500 rad/s would wrap around or be truncated"
            )
        self.allocator = Allocator(self.params)
        self._mass = float(self.params.mass)
        self._inertia = np.asarray(self.params.inertia, dtype=float)
        self._inertia_l = [float(v) for v in self.params.inertia]
        self._F = self.allocator.matrix
        self._inv_k_f = 1.0 / float(self.params.k_f)
        self._one_memory = list_memory(self._new_memory)  # (new, reset) of the single-env memory list
        self._memories: list[Any] = [self._new_memory()]
        self._batch: Any = None  # memory of arrays for a batch of observations
        self._batched = False  # whether the last call was a batch
        self.stacked_from: tuple[ClassicalPolicy, ...] | None = None  # set by stack: one policy per vehicle

    # --------------------------------------------------------------- construction
    @classmethod
    def from_env(cls, env: Any, **kwargs: Any) -> ClassicalPolicy:
        """Build a policy matched to ``env.unwrapped``'s control period, nominal params and action mode.

        Keyword arguments override (for example ``params=`` for a deliberately wrong model). ``ADRCPolicy`` and
        ``SMCPolicy`` also tune for the sensing model of a ``SensorNoise`` in the chain (their ``from_env``).
        """
        return cls._matched_to(env, **kwargs)

    @classmethod
    def _matched_to(cls, env: Any, **kwargs: Any) -> ClassicalPolicy:
        """The policy of :meth:`from_env` without reading the env's sensor: its rate, params, action mode, dtype."""
        base = env.unwrapped if hasattr(env, "unwrapped") else env
        kwargs.setdefault("params", getattr(base, "params", None))
        kwargs.setdefault("control_dt", float(base.control_dt))
        kwargs.setdefault("action_mode", getattr(base, "action_mode", "speeds"))
        space = getattr(env, "action_space", None)
        if space is not None and getattr(space, "dtype", None) is not None:
            kwargs.setdefault("dtype", space.dtype)
        return cls(**kwargs)

    @classmethod
    def stack(cls, policies: Sequence[ClassicalPolicy]) -> ClassicalPolicy:
        """One policy for a batch of ``len(policies)`` vehicles: vehicle ``i`` is flown by ``policies[i]``'s gains.

        Each vehicle keeps what its policy was built with (feedback gains; for ADRC the observer's time scales,
        sliding gains and the time it switches on; for SMC the boundary layer and surface), so that
        ``stacked.predict(obs)`` gives, row by row, what ``policies[i].predict(obs[i:i+1])`` would (to rounding),
        in one call for all vehicles. The same policy may appear several times (several vehicles alike).

        All must be of this class (or of one subclass of it, when called on the base) and agree on what the
        vehicles share: nominal params, control period, action mode, dtype and the kind of law (observer
        kind, switching, feed-forward); else ``ValueError`` naming it. The result only takes batches of
        ``(len(policies), 30)``; its descriptive attributes (``gains``, ``tuning``...) are those of
        ``policies[0]``, and :attr:`stacked_from` lists the policies, one per vehicle.

        Example
        -------
        >>> from hexa_gym.controllers import ADRCPolicy, ObserverGains
        >>> slow, fast = ADRCPolicy(observer_gains=ObserverGains(eps=0.06)), ADRCPolicy()
        >>> both = ADRCPolicy.stack([slow, fast, fast])
        >>> both.predict(np.zeros((3, 30)), episode_start=True)[0].shape
        (3, 6)
        """
        members = list(policies)
        if not members:
            raise ValueError("stack needs at least one policy, got none")
        first = members[0]
        kind = type(first)
        for i, p in enumerate(members):
            if not isinstance(p, cls) or type(p) is not kind:
                raise ValueError(
                    f"policies[{i}] is a {type(p).__name__}; stack takes policies of one class "
                    f"({kind.__name__} here, as policies[0])"
                )
            for what, mine, theirs in (
                ("params", p.params, first.params),
                ("control_dt", p.control_dt, first.control_dt),
                ("action_mode", p.action_mode, first.action_mode),
                ("dtype", p.dtype, first.dtype),
            ) + p._shared_settings(first):
                if not mine == theirs:
                    raise ValueError(
                        f"policies[{i}] has {what} {mine!r} where policies[0] has {theirs!r}: "
                        "stacked vehicles share it (stack alike policies, or fly them apart)"
                    )
        out = copy.copy(first)
        out.stacked_from = tuple(members)
        out._stack_gains(members)
        out._memories = [out._new_memory()]
        out._batch, out._batched = None, False
        return out

    def _shared_settings(self, first: ClassicalPolicy) -> tuple[tuple[str, Any, Any], ...]:
        """``(name, mine, first's)`` of the settings stacked policies must share beyond the common ones."""
        del first
        return ()

    def _stack_gains(self, members: list[ClassicalPolicy]) -> None:
        """Turn this copy's per-law numbers into per-vehicle arrays (n,) from ``members`` (one per vehicle)."""
        self._kp_l = [np.array([p._kp_l[i] for p in members]) for i in range(6)]  # type: ignore[attr-defined]
        self._kd_l = [np.array([p._kd_l[i] for p in members]) for i in range(6)]  # type: ignore[attr-defined]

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
        batch, starts, single = observation_batch(observation, episode_start)
        if self.stacked_from is not None and (single or batch.shape[0] != len(self.stacked_from)):
            raise ValueError(
                f"this policy is stacked for {len(self.stacked_from)} vehicles (ClassicalPolicy.stack): observation "
                f"must have shape ({len(self.stacked_from)}, 30), got {np.shape(observation)}"
            )
        if single:
            self._memories = renew_memory(None if self._batched else self._memories, starts, *self._one_memory)
            self._batched = False
            return self._act(batch[0], self._memories[0]).astype(self.dtype, copy=False), state
        memory = self._batch if self._batched else None
        self._batch = renew_memory(memory, starts, self._new_batch, self._reset_batch, self._batch_size)
        self._batched = True
        return self._act_batch(batch, self._batch).astype(self.dtype, copy=False), state

    def reset(self) -> None:
        """Clear the internal state of every env."""
        self._memories = [self._new_memory()]
        if self._batch is not None:
            self._batch = self._new_batch(self._batch_size(self._batch))

    def __call__(self, observation: ArrayLike) -> Array:
        """``predict(observation)[0]``."""
        return self.predict(observation)[0]

    @property
    def memory(self) -> Any:
        """Internal state of the first (or only) env (a view of env 0 of the batch after a batched call)."""
        return self._batch_view(self._batch) if self._batched else self._memories[0]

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

    @abstractmethod
    def _new_batch(self, n: int) -> Any:
        """Fresh internal state for ``n`` envs (arrays)."""

    @abstractmethod
    def _reset_batch(self, batch: Any, mask: NDArray[np.bool_]) -> None:
        """Reset the envs where ``mask`` (n,) is True."""

    @abstractmethod
    def _act_batch(self, obs: Array, batch: Any) -> Array:
        """Actions (n, n_rotors) for validated observations (n, 30)."""

    @staticmethod
    def _batch_size(batch: Any) -> int:
        return int(batch.last_wrench.shape[0])

    def _batch_view(self, batch: Any) -> Any:
        """What :attr:`memory` shows after a batched call: env 0's entries."""
        return _View(last_wrench=batch.last_wrench[0], last_achieved=batch.last_achieved[0])

    # --------------------------------------------------------------- shared math
    @staticmethod
    def _attitude(o: Any) -> tuple[tuple[Any, ...], tuple[Any, ...]]:
        """``(r, sc)`` of the observed attitude ``eta = o[EULER]``: ``R_b``'s 9 entries and the Euler sines/cosines.

        What :meth:`_wrench` and :meth:`_accel` (and :func:`hexa_gym.model.dynamics.delta_1_components`) take, computed
        once per step; floats or arrays (n,) like the observation columns ``o``.
        """
        sc = euler_sincos(*o[EULER])
        return matrix_from_sincos(sc), sc

    def _wrench(self, a: Any, attitude: tuple[Any, ...]) -> tuple[Any, ...]:
        """``u = B2(eta)^-1 a`` in N and N m with the nominal params (:func:`hexa_gym.model.dynamics.wrench_from_acceleration`)."""
        return wrench_from_acceleration(attitude[0], attitude[1], a, self._mass, self._inertia_l)

    def _accel(self, u: Any, attitude: tuple[Any, ...]) -> tuple[Any, ...]:
        """``B2(eta) u`` in m/s^2 and rad/s^2 with the nominal params (:func:`hexa_gym.model.dynamics.acceleration_from_wrench`)."""
        return acceleration_from_wrench(attitude[0], attitude[1], u, self._mass, self._inertia_l)

    def _wrench_rows(self, a: Any, o: Array) -> Array:
        """:meth:`_wrench` for a batch, (n, 6): the law's accelerations ``a`` (6 rows (n,)) at the attitudes of the
        observation columns ``o`` (30, n). Where numba is installed, one compiled loop over the same kernels (the
        same numbers to the bit, about 25 numpy calls fewer)."""
        if _numba is not None:
            return _numba.wrench_rows(o[EULER], np.asarray(a, dtype=float), self._mass, *self._inertia_l)
        return stack_components(self._wrench(a, self._attitude(o)))

    def _accel_rows(self, u: Array, o: Array) -> Array:
        """:meth:`_accel` for a batch, (n, 6): the wrenches ``u`` (n, 6) at the attitudes of ``o`` (30, n)
        (compiled as :meth:`_wrench_rows`)."""
        if _numba is not None:
            return _numba.acceleration_rows(o[EULER], u, self._mass, *self._inertia_l)
        return stack_components(self._accel(u.T, self._attitude(o)))

    @staticmethod
    def _errors(o: Any, ops: Any = SCALAR_OPS) -> tuple[list[Any], list[Any]]:
        """``x1~ = x1d - x1`` (angles wrapped to (-pi, pi]) and ``x2~ = x2d - x2`` from observation columns ``o``
        (6 floats each, or for a batch (6, n) rows)."""
        e1 = ops.rows(operator.sub, o[REF_POSE], o[X1])
        e1[3:] = ops.rows(ops.wrap, e1[3:])
        return e1, ops.rows(operator.sub, o[REF_VEL], o[X2])

    def _allocate(self, u: list[float] | Array) -> tuple[Array, Array]:
        """Action and the wrench the rotors actually give (eqs. 38-39, saturation-aware).

        The thrusts are :meth:`hexa_gym.model.allocation.Allocator.feasible_thrusts`: exactly ``F^+ u``
        when that lies in ``[0, T_max]``, else the prioritised box-constrained least-squares
        solution (thrust and roll/pitch kept first). Returns ``(action, achieved_wrench)``.
        """
        thrusts = self.allocator.feasible_thrusts(np.asarray(u, dtype=float))
        achieved = thrusts @ self._F.T
        if self.action_mode == "wrench":
            return achieved, achieved
        return np.sqrt(thrusts * self._inv_k_f), achieved


class _View:
    """Env 0 of a batch memory, with the attribute names of a single-env memory."""

    def __init__(self, **values: Any) -> None:
        self.__dict__.update(values)
