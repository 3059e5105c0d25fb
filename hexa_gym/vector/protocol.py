"""The wrapper protocol (:mod:`hexa_gym.protocol`) in batched form, for :class:`TiltedHexarotorVectorEnv`.

Every member takes or returns one entry per vehicle (a leading axis of N); setters take ``env_ids`` (indices
or an (N,) mask; default all vehicles) where a per-vehicle subset makes sense.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexa_gym.model.kinematics import euler_from_matrix, euler_rates_from_body_components
from hexa_gym.model.params import HexarotorParams
from hexa_gym.protocol import State
from hexa_gym.vector.params import BatchParams

Array = NDArray[np.float64]


class BatchedProtocol:
    """Mixin: the batched protocol members over the vector env's arrays (``_state``, ``_ext_f``, ...)."""

    def _ids(self, env_ids: ArrayLike | None) -> NDArray[np.intp]:
        if env_ids is None:
            return np.arange(self.num_envs)
        ids = np.asarray(env_ids)
        if ids.dtype == bool:
            if ids.shape != (self.num_envs,):
                raise ValueError(f"env_ids as a mask must have shape ({self.num_envs},), got {ids.shape}")
            return np.flatnonzero(ids)
        ids = ids.astype(np.intp).reshape(-1)
        if ids.size and (ids.min() < 0 or ids.max() >= self.num_envs):
            raise ValueError(f"env_ids must be in [0, {self.num_envs}), got {env_ids!r}")
        return ids

    def _per_env(self, name: str, value: ArrayLike, width: int) -> Array:
        """``value`` as a finite (width, N) array; (width,) broadcasts to every vehicle."""
        v = np.asarray(value, dtype=float)
        if v.shape == (width,):
            v = np.broadcast_to(v[:, None], (width, self.num_envs))
        elif v.shape == (self.num_envs, width):
            v = v.T
        else:
            raise ValueError(f"{name} must have shape ({width},) or ({self.num_envs}, {width}), got {v.shape}")
        if not np.all(np.isfinite(v)):
            raise ValueError(f"{name} must be finite")
        return np.ascontiguousarray(v)

    @property
    def sim_time(self) -> Array:
        """Simulated time in s of each vehicle since its last reset, shape (N,)."""
        return self._steps * self.control_dt

    def set_external_wrench(
        self, source: str, force_world: ArrayLike = (0, 0, 0), torque_body: ArrayLike = (0, 0, 0)
    ) -> None:
        """Set the external force (N, world) and torque (N m, body) from ``source``: (N, 3) per vehicle or (3,) for all.

        It persists until this source sets it again or :meth:`clear_external_wrench` (or the vehicle resets);
        the wrenches of different sources add up.
        """
        f = self._per_env("force_world", force_world, 3).copy()
        t = self._per_env("torque_body", torque_body, 3).copy()
        self._wrench_sources[str(source)] = (f, t)
        self._sum_wrench()

    def clear_external_wrench(self, source: str | None = None) -> None:
        """Remove the wrench of ``source``, or of every source when ``source`` is None."""
        if source is None:
            self._wrench_sources.clear()
        else:
            self._wrench_sources.pop(str(source), None)
        self._sum_wrench()

    def _sum_wrench(self) -> None:
        self._ext_f = np.zeros((3, self.num_envs))
        self._ext_t = np.zeros((3, self.num_envs))
        for f, t in self._wrench_sources.values():
            self._ext_f += f
            self._ext_t += t

    def source_wrench(self, source: str) -> tuple[Array, Array]:
        """The ``(force_world N, torque_body N m)`` that ``source`` set, (N, 3) each (zero rows where none)."""
        f, t = self._wrench_sources.get(str(source), (None, None))
        if f is None:
            return np.zeros((self.num_envs, 3)), np.zeros((self.num_envs, 3))
        return f.T.copy(), t.T.copy()

    @property
    def external_wrench(self) -> tuple[Array, Array]:
        """Summed ``(force_world N, torque_body N m)``, shape (N, 3) each."""
        return self._ext_f.T.copy(), self._ext_t.T.copy()

    def _euler(self) -> tuple:
        return euler_from_matrix(self._state.rotation_matrix())

    @property
    def true_state(self) -> State:
        """The true body states (no sensor noise), every field with a leading axis of N."""
        s = self._state
        r = s.rotation_matrix()
        phi, theta, psi = euler_from_matrix(r)
        rates = euler_rates_from_body_components(phi, theta, *s.omega_body)
        return State(
            position=s.position.T.copy(),
            euler=np.stack([phi, theta, psi], axis=1),
            velocity=s.velocity.T.copy(),
            euler_rates=np.stack(rates, axis=1),
            angular_velocity_body=s.omega_body.T.copy(),
            rotation=np.stack(r, axis=1).reshape(self.num_envs, 3, 3),
        )

    @property
    def true_velocity(self) -> Array:
        """``true_state.velocity`` (m/s, world, (N, 3)) without computing the rest of the state."""
        return self._state.velocity.T.copy()

    @property
    def true_params(self) -> BatchParams:
        """The params each vehicle simulates now."""
        return self._true

    def set_true_params(
        self, params: HexarotorParams | Sequence[HexarotorParams] | BatchParams, env_ids: ArrayLike | None = None
    ) -> None:
        """Change the simulated airframe of the vehicles ``env_ids`` until their next reset.

        ``params``: one :class:`HexarotorParams` for all of them, a sequence of one per id, or a
        :class:`BatchParams` of len(ids) or N vehicles (``BatchParams.from_arrays`` builds one from arrays).
        """
        ids = self._ids(env_ids)
        if isinstance(params, BatchParams):
            if params.num_envs not in (len(ids), self.num_envs):
                raise ValueError(f"params must hold {len(ids)} or {self.num_envs} vehicles, got {params.num_envs}")
            batch = params
        else:
            batch = BatchParams.from_params(params, len(ids))
        if (batch.n_rotors, batch.omega_max) != (self.params.n_rotors, self.params.omega_max):
            raise ValueError("true params must keep the nominal n_rotors and omega_max")
        self._apply_params(batch, ids)

    @property
    def rotor_effectiveness(self) -> Array:
        """Per-rotor thrust factor in [0, 1], shape (N, n)."""
        return self._effectiveness.T.copy()

    def set_rotor_effectiveness(self, values: ArrayLike, env_ids: ArrayLike | None = None) -> None:
        """Scale each rotor's thrust (and drag torque) of the vehicles ``env_ids`` until their next reset.

        ``values``: (n,) for every selected vehicle, or (len(ids), n); entries in [0, 1].
        """
        ids = self._ids(env_ids)
        n = self.params.n_rotors
        v = np.asarray(values, dtype=float)
        if v.shape == (n,):
            v = np.broadcast_to(v, (len(ids), n))
        if v.shape != (len(ids), n) or not np.all(np.isfinite(v)) or np.any(v < 0) or np.any(v > 1):
            raise ValueError(
                f"rotor effectiveness must be ({n},) or ({len(ids)}, {n}) values in [0, 1], got shape {v.shape}"
            )
        self._effectiveness[:, ids] = v.T
        self._model.gain = self._k_f * self._effectiveness
