"""Model mismatch as wrappers: random (:class:`ParameterRandomization`) or fixed (:class:`ModelMismatch`) true
airframe params at every reset, while the controller keeps nominal ones. Shells over
:class:`hexa_gym.disturbances.airframe.ParameterRandomizationModel` and
:class:`~hexa_gym.disturbances.airframe.ModelMismatchModel`."""

from __future__ import annotations

import copy
import dataclasses
from typing import Any

import gymnasium as gym
import numpy as np

from hexa_gym.disturbances.airframe import ModelMismatchModel, ParameterRandomizationModel
from hexa_gym.wrappers.base import ZERO3, Array, DisturbanceWrapper


class ParameterRandomization(DisturbanceWrapper, gym.utils.RecordConstructorArgs):
    """At every reset, draw the true mass, inertia, k_f, sigma and motor time constants.

    Each is its constructor value times a factor drawn uniformly in ``[1 - r, 1 + r]`` from
    this wrapper's own generator after the inner reset (so ``reset(seed=...)`` fixes the draw),
    and is set with ``set_true_params``. The env's nominal ``params``, which controllers use,
    are not touched: that mismatch is the point.

    Parameters
    ----------
    env:
        An env with the protocol members in ``requires``, on ``env.unwrapped`` or on any
        wrapper of its chain (:mod:`hexa_gym.protocol`).
    mass, inertia, k_f, sigma, motor_tau:
        Relative half-widths ``r`` in [0, 1) (0 keeps the value). ``inertia`` draws one factor
        per axis; ``motor_tau`` one factor for both ``tau_up`` and ``tau_down``. **Each defaults
        to 0: only the ranges you name are randomized** (a behaviour change: earlier versions
        randomized all five, with 0.1, 0.2, 0.05, 0.2 and 0.2, when only one was given).
    source:
        Key in ``info["disturbance"]["sources"]`` (default ``"ParameterRandomization"``), where
        ``"true_params"`` and ``"factors"`` of the episode are reported.

    Example
    -------
    >>> import gymnasium as gym, hexa_gym
    >>> from hexa_gym.wrappers import ParameterRandomization
    >>> env = ParameterRandomization(gym.make("TiltedHexarotor-v0"), mass=0.2, inertia=0.3)
    >>> obs, info = env.reset(seed=1)
    >>> true_mass = info["disturbance"]["sources"]["ParameterRandomization"]["true_params"].mass  # kg
    >>> abs(true_mass / env.unwrapped.params.mass - 1.0) <= 0.2
    True

    Needs ``true_params`` and ``set_true_params``; the params may be any object with the fields
    of the non-zero ranges, see :mod:`hexa_gym.disturbances.airframe`.
    """

    uses_state = False
    requires = ("true_params", "set_true_params")

    def __init__(
        self,
        env: gym.Env,
        mass: float = ParameterRandomizationModel.mass,
        inertia: float = ParameterRandomizationModel.inertia,
        k_f: float = ParameterRandomizationModel.k_f,
        sigma: float = ParameterRandomizationModel.sigma,
        motor_tau: float = ParameterRandomizationModel.motor_tau,
        source: str | None = None,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, mass=mass, inertia=inertia, k_f=k_f, sigma=sigma, motor_tau=motor_tau, source=source
        )
        DisturbanceWrapper.__init__(self, env, source)
        self.model = ParameterRandomizationModel(mass, inertia, k_f, sigma, motor_tau)
        self.model.check_airframe(self.base.true_params)
        self.true_params: Any = None
        self.factors: dict[str, Any] = {}
        self._array_factors: list[str] = []
        self._shared_params = False

    def on_reset(self) -> dict[str, Any]:
        self.true_params, self.factors = self.model.draw(self.base.true_params, self.rng)
        self._array_factors = [k for k, v in self.factors.items() if type(v) is np.ndarray]  # copied for each info
        # a frozen dataclass (HexarotorParams) is shared by every info: nobody can change it; other types are copied
        self._shared_params = (
            dataclasses.is_dataclass(self.true_params) and type(self.true_params).__dataclass_params__.frozen
        )  # type: ignore[attr-defined]
        self.base.set_true_params(self.true_params)
        return self.detail()

    def detail(self) -> dict[str, Any]:
        """The episode's true params and factors, for ``info`` (fresh arrays at every call)."""
        params = self.true_params if self._shared_params else copy.copy(self.true_params)
        factors = dict(self.factors)
        for k in self._array_factors:
            factors[k] = factors[k].copy()
        return {"true_params": params, "factors": factors}

    def apply(self, t: float, state: Any) -> tuple[Array, Array, dict[str, Any]]:
        return ZERO3, ZERO3, self.detail()


class ModelMismatch(DisturbanceWrapper, gym.utils.RecordConstructorArgs):
    """Fixed model mismatch: after every reset the true mass and inertia are scaled by the given factors.

    Controllers keep the env's nominal ``params``; the engine flies the scaled ones (``set_true_params``).
    :class:`ParameterRandomization` draws such factors at random instead.

    Parameters
    ----------
    env:
        An env with the protocol members in ``requires``, on ``env.unwrapped`` or on any
        wrapper of its chain (:mod:`hexa_gym.protocol`).
    mass_factor:
        True mass / nominal mass, in (0, 10], e.g. 1.2 for +20 %.
    inertia_factor:
        True inertia / nominal inertia, every axis, in (0, 10], e.g. 1.3 for +30 %.
    source:
        Key in ``info["disturbance"]["sources"]`` (default ``"ModelMismatch"``), where ``"true_mass_kg"`` is reported.

    Example
    -------
    >>> import gymnasium as gym, hexa_gym
    >>> from hexa_gym.wrappers import ModelMismatch
    >>> env = ModelMismatch(gym.make("TiltedHexarotor-v0"), mass_factor=1.2)
    >>> obs, info = env.reset(seed=0)
    >>> round(env.unwrapped.true_params.mass / env.unwrapped.params.mass, 6)
    1.2
    """

    uses_state = False
    requires = ("true_params", "set_true_params")

    def __init__(
        self,
        env: gym.Env,
        mass_factor: float = ModelMismatchModel.mass_factor,
        inertia_factor: float = ModelMismatchModel.inertia_factor,
        source: str | None = None,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, mass_factor=mass_factor, inertia_factor=inertia_factor, source=source
        )
        DisturbanceWrapper.__init__(self, env, source)
        self.model = ModelMismatchModel(mass_factor, inertia_factor)
        self.mass_factor, self.inertia_factor = self.model.mass_factor, self.model.inertia_factor
        self.true_params = self.model.true_params(self.base.true_params)

    def on_reset(self) -> dict[str, Any]:
        self.base.set_true_params(self.true_params)
        return {"true_mass_kg": self.true_params.mass}

    def apply(self, t: float, state: Any) -> tuple[Array, Array, dict[str, Any]]:
        return ZERO3, ZERO3, {"true_mass_kg": self.true_params.mass}
