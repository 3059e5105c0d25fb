"""Per-vehicle true parameters of the vector engine, held as arrays.

:class:`BatchParams` is the batched form of :class:`~hexa_gym.model.params.HexarotorParams`: one entry per
vehicle for every field the engine simulates (mass, inertia, arm length, tilt, ``k_f``, ``sigma``, motor
lags). Its constructor checks the kind and shape of every array (real numbers, one entry per vehicle);
:meth:`BatchParams.validate`, which :meth:`~BatchParams.from_arrays` runs, checks every vehicle's values by
building its :class:`HexarotorParams` (one validation rule).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields, replace

import numpy as np
from numpy.typing import NDArray

from hexa_gym.model.allocation import allocation_matrix, tilted_rotor_geometry
from hexa_gym.model.params import GRAVITY, HexarotorParams, hover_speed
from hexa_gym.validation import integer, real, real_array

Array = NDArray[np.float64]

_SHAPES = {"inertia": 3}  # trailing size; every other field is one number per vehicle


@dataclass(frozen=True)
class BatchParams:
    """True params of N vehicles. Fields as in :class:`HexarotorParams`, shape (N,) (``inertia``: (N, 3)).

    ``n_rotors``, ``omega_max`` and ``g`` are shared by the batch (they set the action space and the world).
    A batch is a value: make a new one (:meth:`replaced`, :meth:`assigned`) rather than change its arrays in place.
    """

    mass: Array
    inertia: Array
    arm_length: Array
    alpha_deg: Array
    k_f: Array
    sigma: Array
    tau_up: Array
    tau_down: Array
    n_rotors: int = 6
    omega_max: float = 1500.0
    g: float = GRAVITY

    def __post_init__(self) -> None:
        n_rotors = integer("BatchParams.n_rotors", self.n_rotors, 1, 10**6)
        object.__setattr__(self, "n_rotors", n_rotors)
        object.__setattr__(self, "omega_max", real("BatchParams.omega_max", self.omega_max))
        object.__setattr__(self, "g", real("BatchParams.g", self.g))
        mass = np.asarray(self.mass)
        if mass.ndim != 1 or len(mass) < 1:
            raise ValueError(f"BatchParams.mass must have shape (N,) with N >= 1, got shape {mass.shape}")
        num = len(mass)
        for name in self.field_names():
            value = getattr(self, name)
            arr = np.asarray(value)
            if arr.dtype.kind not in "fiu":
                raise TypeError(f"BatchParams.{name} must hold real numbers, got dtype {arr.dtype}")
            shape = (num, _SHAPES[name]) if name in _SHAPES else (num,)
            if arr.shape != shape:
                raise ValueError(f"BatchParams.{name} must have shape {shape} (one entry per vehicle), got {arr.shape}")
            if arr.dtype != np.float64 or arr is not value:
                object.__setattr__(self, name, arr.astype(np.float64))
        # each vehicle's HexarotorParams once known (built by params(i), or given to from_params): the arrays are
        # never changed in place (replaced, assigned and select make new batches), so a known object stays right
        object.__setattr__(self, "_objects", [None] * num)

    @property
    def num_envs(self) -> int:
        return int(self.mass.shape[0])

    @classmethod
    def from_params(cls, params: HexarotorParams | Sequence[HexarotorParams], num_envs: int) -> BatchParams:
        """One :class:`HexarotorParams` for every vehicle, or a sequence of ``num_envs`` of them."""
        num_envs = integer("num_envs", num_envs, 1, 2**31 - 1)
        items = [params] * num_envs if isinstance(params, HexarotorParams) else list(params)
        if len(items) != num_envs or not all(isinstance(p, HexarotorParams) for p in items):
            raise ValueError(
                f"params must be a HexarotorParams or a sequence of {num_envs} of them, got {params!r:.200}"
            )
        first = items[0]
        for p in items:
            if (p.n_rotors, p.omega_max, p.g) != (first.n_rotors, first.omega_max, first.g):
                raise ValueError("params must share n_rotors, omega_max and g across the batch")
        arrays = {
            f.name: np.array([getattr(p, f.name) for p in items], dtype=float)
            for f in fields(cls)
            if f.name not in ("n_rotors", "omega_max", "g")
        }
        batch = cls(**arrays, n_rotors=first.n_rotors, omega_max=first.omega_max, g=first.g)
        batch._objects[:] = items
        return batch

    @classmethod
    def from_arrays(cls, base: HexarotorParams, num_envs: int, **arrays: object) -> BatchParams:
        """``base`` for every vehicle, with the fields named in ``arrays`` given per vehicle.

        Each array must have shape (N,) (``inertia``: (N, 3)); a wrong shape or an invalid value raises
        ``ValueError`` naming the field.
        """
        batch = cls.from_params(base, num_envs)
        return batch.replaced(**arrays)

    def replaced(self, **arrays: object) -> BatchParams:
        """A copy with the named fields replaced by per-vehicle arrays (validated)."""
        n = self.num_envs
        out = {}
        for name, value in arrays.items():
            if name not in {f.name for f in fields(self)} or name in ("n_rotors", "omega_max", "g"):
                raise ValueError(f"unknown per-vehicle parameter {name!r}; allowed: {self.field_names()}")
            shape = (n, _SHAPES[name]) if name in _SHAPES else (n,)
            arr = real_array(name, value, allow_inf=True)  # complex, bool and str refused; NaN/inf: validate()
            if arr.shape != shape:
                raise ValueError(f"{name} must have shape {shape} (one entry per vehicle), got {arr.shape}")
            out[name] = arr.copy()
        batch = replace(self, **out)
        batch.validate()
        return batch

    @classmethod
    def field_names(cls) -> list[str]:
        return [f.name for f in fields(cls) if f.name not in ("n_rotors", "omega_max", "g")]

    def params(self, i: int) -> HexarotorParams:
        """Vehicle ``i`` as a :class:`HexarotorParams` (validated; built once per batch and vehicle)."""
        known = self._objects[i]
        if known is None:
            known = self._objects[i] = self._build(i)
        return known

    def _build(self, i: int) -> HexarotorParams:
        return HexarotorParams(
            mass=float(self.mass[i]),
            inertia=tuple(float(v) for v in self.inertia[i]),
            arm_length=float(self.arm_length[i]),
            alpha_deg=float(self.alpha_deg[i]),
            k_f=float(self.k_f[i]),
            sigma=float(self.sigma[i]),
            omega_max=self.omega_max,
            tau_up=float(self.tau_up[i]),
            tau_down=float(self.tau_down[i]),
            n_rotors=self.n_rotors,
            g=self.g,
        )

    def validate(self) -> None:
        """``ValueError`` naming the vehicle and field of the first invalid entry."""
        for i in range(self.num_envs):
            try:
                self.params(i)
            except ValueError as exc:
                raise ValueError(f"params of vehicle {i}: {exc}") from None

    def assigned(self, ids: NDArray[np.intp], other: BatchParams) -> BatchParams:
        """A copy with the vehicles ``ids`` taken from ``other`` (a batch of len(ids), already validated)."""
        merged = {name: getattr(self, name).copy() for name in self.field_names()}
        for name, arr in merged.items():
            arr[ids] = getattr(other, name)
        out = replace(self, **merged)
        out._objects[:] = self._objects
        for j, i in enumerate(np.arange(self.num_envs)[ids].tolist()):  # indices or a mask
            out._objects[i] = other._objects[j]
        return out

    def select(self, ids: NDArray[np.intp]) -> BatchParams:
        """The vehicles ``ids`` as a smaller batch."""
        out = replace(self, **{name: getattr(self, name)[ids] for name in self.field_names()})
        out._objects[:] = [self._objects[i] for i in np.arange(self.num_envs)[ids].tolist()]
        return out

    @property
    def hover_speed(self) -> Array:
        """Level-hover rotor speed per vehicle in rad/s (:attr:`HexarotorParams.hover_speed`'s float arithmetic,
        without building and validating a params object per vehicle)."""
        n, g = self.n_rotors, self.g
        return np.array([
            hover_speed(m, g, n, a, k) for m, a, k in zip(self.mass.tolist(), self.alpha_deg.tolist(), self.k_f.tolist())
        ])  # fmt: skip


def allocation_matrices(batch: BatchParams) -> Array:
    """Per-vehicle allocation matrices ``F`` (thrusts N -> body wrench), shape (N, 6, n_rotors).

    Built from the geometry (:func:`hexa_gym.model.allocation.allocation_matrix`), once per distinct airframe.
    """
    cache: dict[tuple[float, float, float], Array] = {}
    out = np.empty((batch.num_envs, 6, batch.n_rotors))
    for i, key in enumerate(zip(batch.arm_length.tolist(), batch.alpha_deg.tolist(), batch.sigma.tolist())):
        F = cache.get(key)
        if F is None:
            L, alpha_deg, sigma = key
            F = cache[key] = allocation_matrix(tilted_rotor_geometry(batch.n_rotors, L, math.radians(alpha_deg), sigma))
        out[i] = F
    return out
