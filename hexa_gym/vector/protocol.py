"""The wrapper protocol (:mod:`hexa_gym.protocol`) in batched form, for :class:`TiltedHexarotorVectorEnv`.

Every member takes or returns one entry per vehicle (a leading axis of N); setters take ``env_ids`` (indices
or an (N,) mask; default all vehicles) where a per-vehicle subset makes sense.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexa_gym.model.kinematics import euler_from_matrix, euler_rates_from_body_components, stack_components
from hexa_gym.model.params import HexarotorParams
from hexa_gym.protocol import State
from hexa_gym.task.episodes import vehicle_ids
from hexa_gym.validation import real_array
from hexa_gym.vector.params import BatchParams

Array = NDArray[np.float64]


class BatchedProtocol:
    """Mixin: the batched protocol members over the vector env's :class:`~hexa_gym.vector.engine.BatchState`."""

    def _per_env(self, name: str, value: ArrayLike, width: int) -> Array:
        """``value`` as a finite (width, N) array of real numbers; (width,) broadcasts to every vehicle."""
        v = real_array(name, value)
        if v.shape == (width,):
            v = np.broadcast_to(v[:, None], (width, self.num_envs))
        elif v.shape == (self.num_envs, width):
            v = v.T
        else:
            raise ValueError(f"{name} must have shape ({width},) or ({self.num_envs}, {width}), got {v.shape}")
        return np.ascontiguousarray(v)

    @property
    def sim_time(self) -> Array:
        """Simulated time in s of each vehicle since its last reset, shape (N,)."""
        return self._state.steps * self.control_dt

    def set_external_wrench(
        self, source: str, force_world: ArrayLike = (0, 0, 0), torque_body: ArrayLike = (0, 0, 0)
    ) -> None:
        """Set the external force (N, world) and torque (N m, body) from ``source``: (N, 3) per vehicle or (3,) for all.

        It persists until this source sets it again or :meth:`clear_external_wrench` (or the vehicle resets);
        the wrenches of different sources add up. Real, finite numbers only (``TypeError`` / ``ValueError``).
        """
        if not isinstance(source, str):
            raise TypeError(f"source must be a string, got {source!r}")
        f = self._per_env(f"force_world of {source!r}", force_world, 3).copy()
        t = self._per_env(f"torque_body of {source!r}", torque_body, 3).copy()
        self._wrench_sources[source] = (f, t)

    def set_checked_external_wrench(
        self, source: str, force_world: Array, torque_body: Array, env_ids: NDArray[np.intp] | None = None
    ) -> None:
        """:meth:`set_external_wrench` for hexa_gym's vector wrappers, whose models compute the wrench from checked
        arguments: finite float64 arrays of shape (N, 3), set without checking them again at every step.

        ``env_ids`` (distinct indices, for a :class:`~hexa_gym.wrappers.vector.VectorSubset`): the rows are those
        vehicles' (k, 3), and the source's wrench is zero on every other vehicle."""
        n = self.num_envs
        if env_ids is None:
            if force_world.shape != (n, 3) or torque_body.shape != (n, 3):
                return self.set_external_wrench(source, force_world, torque_body)  # (3,) for all: the general path
            self._wrench_sources[source] = (np.ascontiguousarray(force_world.T), np.ascontiguousarray(torque_body.T))
            return None
        f, t = np.zeros((3, n)), np.zeros((3, n))
        f[:, env_ids] = force_world.T if force_world.ndim == 2 else force_world[:, None]  # (k, 3), or (3,) for all
        t[:, env_ids] = torque_body.T if torque_body.ndim == 2 else torque_body[:, None]
        self._wrench_sources[source] = (f, t)
        return None

    def clear_external_wrench(self, source: str | None = None) -> None:
        """Remove the wrench of ``source``, or of every source when ``source`` is None."""
        if source is None:
            self._wrench_sources.clear()
        else:
            self._wrench_sources.pop(str(source), None)

    def _summed_wrench(self) -> tuple[Array, Array]:
        """The sum of the sources' wrenches, (3, N) each (new arrays; summed in the order the sources were set)."""
        force, torque = np.zeros((3, self.num_envs)), np.zeros((3, self.num_envs))
        for f, t in self._wrench_sources.values():
            force += f
            torque += t
        return force, torque

    def _sum_wrench(self) -> None:
        """Write the sources' sum into the state (its one writer, called where a step or a reset begins to use it:
        the setters only record their source, so a step sums once however many sources set a wrench)."""
        s = self._state
        s.force_world, s.torque_body = self._summed_wrench()

    def source_wrench(self, source: str) -> tuple[Array, Array]:
        """The ``(force_world N, torque_body N m)`` that ``source`` set, (N, 3) each (zero rows where none)."""
        f, t = self._wrench_sources.get(str(source), (None, None))
        if f is None:
            return np.zeros((self.num_envs, 3)), np.zeros((self.num_envs, 3))
        return f.T.copy(), t.T.copy()

    @property
    def external_wrench(self) -> tuple[Array, Array]:
        """Summed ``(force_world N, torque_body N m)``, shape (N, 3) each (what the next step applies)."""
        force, torque = self._summed_wrench()
        return force.T.copy(), torque.T.copy()

    @property
    def true_state(self) -> State:
        """The true body states (no sensor noise), every field with a leading axis of N."""
        self._require_open()
        s = self._state
        r = s.rotation()
        phi, theta, psi = euler_from_matrix(r)
        rates = euler_rates_from_body_components(phi, theta, *s.omega_body)
        return State(
            position=s.position.T.copy(),
            euler=stack_components((phi, theta, psi)),
            velocity=s.velocity.T.copy(),
            euler_rates=stack_components(rates),
            angular_velocity_body=s.omega_body.T.copy(),
            rotation=stack_components(r).reshape(self.num_envs, 3, 3),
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
        ``env_ids``: integer indices or an (N,) bool mask (:func:`~hexa_gym.task.episodes.vehicle_ids`); ``[]``
        changes nothing.
        """
        self._require_open()
        ids = vehicle_ids(env_ids, self.num_envs)
        if isinstance(params, BatchParams):
            if params.num_envs not in (len(ids), self.num_envs):
                raise ValueError(f"params must hold {len(ids)} or {self.num_envs} vehicles, got {params.num_envs}")
            batch = params
        elif isinstance(params, HexarotorParams) or (isinstance(params, Sequence) and not isinstance(params, str)):
            if len(ids) == 0:
                return
            batch = BatchParams.from_params(params, len(ids))
        else:
            raise TypeError(
                f"params must be a HexarotorParams, a sequence of them or a BatchParams, got {type(params).__name__}"
            )
        if (batch.n_rotors, batch.omega_max) != (self.params.n_rotors, self.params.omega_max):
            raise ValueError("true params must keep the nominal n_rotors and omega_max")
        if len(ids):
            self._apply_params(batch, ids)

    @property
    def rotor_effectiveness(self) -> Array:
        """Per-rotor thrust factor in [0, 1], shape (N, n)."""
        return self._state.effectiveness.T.copy()

    def set_rotor_effectiveness(self, values: ArrayLike, env_ids: ArrayLike | None = None) -> None:
        """Scale each rotor's thrust (and drag torque) of the vehicles ``env_ids`` until their next reset.

        ``values``: (n,) for every selected vehicle, or (len(ids), n); entries in [0, 1].
        """
        ids = vehicle_ids(env_ids, self.num_envs)
        n = self.params.n_rotors
        v = real_array("rotor effectiveness", values)
        if v.shape == (n,):
            v = np.broadcast_to(v, (len(ids), n))
        if v.shape != (len(ids), n) or np.any(v < 0) or np.any(v > 1):
            raise ValueError(
                f"rotor effectiveness must be ({n},) or ({len(ids)}, {n}) values in [0, 1], got shape {v.shape}"
            )
        self._state.effectiveness[:, ids] = v.T
