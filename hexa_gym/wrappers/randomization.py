"""Model mismatch: random (or fixed) true airframe params at every reset; the controller keeps nominal ones."""

from __future__ import annotations

import copy
from typing import Any

import gymnasium as gym
import numpy as np

from hexa_gym.validation import check_range
from hexa_gym.wrappers.base import Array, DisturbanceWrapper
from hexa_gym.wrappers.params import check_params_fields, replace_fields

FIELDS_OF_RANGE = {
    "mass": ("mass",),
    "inertia": ("inertia",),
    "k_f": ("k_f",),
    "sigma": ("sigma",),
    "motor_tau": ("tau_up", "tau_down"),
}
"""Params fields that each relative range scales (a zero range needs no field)."""


def _check_relative(name: str, value: Any) -> float:
    return check_range(name, value, 0.0, 1.0, "(a relative half-width)", high_open=True)


def relative_ranges(mass: Any, inertia: Any, k_f: Any, sigma: Any, motor_tau: Any) -> dict[str, float]:
    """The checked relative half-widths of :class:`ParameterRandomization`, each in [0, 1), by field name."""
    ranges = {"mass": mass, "inertia": inertia, "k_f": k_f, "sigma": sigma, "motor_tau": motor_tau}
    return {name: _check_relative(name, value) for name, value in ranges.items()}


def check_randomizable(params: Any, ranges: dict[str, float], who: str = "ParameterRandomization") -> None:
    """Check that ``params`` has the fields the non-zero ``ranges`` scale and that the heaviest airframe with
    the weakest rotors the ranges allow can still hover (the params' own check); else an error naming them."""
    needed = [f for name, r in ranges.items() if r > 0.0 for f in FIELDS_OF_RANGE[name]]
    check_params_fields(params, needed, who, hint="; give a range of 0 to leave it out")
    worst = {}
    if ranges["mass"]:
        worst["mass"] = params.mass * (1 + ranges["mass"])
    if ranges["k_f"]:
        worst["k_f"] = params.k_f * (1 - ranges["k_f"])
    try:
        replace_fields(params, **worst)
    except ValueError as err:
        raise ValueError(f"mass and k_f ranges allow an airframe that cannot hover: {err}") from err


def randomize_params(
    params: Any,
    rng: np.random.Generator,
    mass: float,
    inertia: float,
    k_f: float,
    sigma: float,
    motor_tau: float,
) -> tuple[Any, dict[str, Any]]:
    """Scale ``params`` by factors drawn uniformly in ``[1 - r, 1 + r]`` for each relative range.

    One factor each for the mass, k_f, sigma and both motor time constants (tau_up and tau_down
    scale together, one motor), and one per inertia axis. Draws exactly 7 uniforms from ``rng``,
    in this order: mass, I_xx, I_yy, I_zz, k_f, sigma, motor tau, whatever the ranges. Only the
    fields of non-zero ranges (:data:`FIELDS_OF_RANGE`) are read and changed, so ``params`` may be
    any object with those (see :mod:`hexa_gym.wrappers.params`). Returns the new params and the
    factors.
    """
    u = rng.uniform(-1.0, 1.0, size=7)
    f_mass = 1.0 + mass * float(u[0])
    f_inertia = 1.0 + inertia * u[1:4]
    f_kf = 1.0 + k_f * float(u[4])
    f_sigma = 1.0 + sigma * float(u[5])
    f_tau = 1.0 + motor_tau * float(u[6])
    changes: dict[str, Any] = {}
    if mass:
        changes["mass"] = params.mass * f_mass
    if inertia:
        changes["inertia"] = tuple(float(i * f) for i, f in zip(params.inertia, f_inertia))
    if k_f:
        changes["k_f"] = params.k_f * f_kf
    if sigma:
        changes["sigma"] = params.sigma * f_sigma
    if motor_tau:
        changes["tau_up"] = params.tau_up * f_tau
        changes["tau_down"] = params.tau_down * f_tau
    factors = {
        "mass": f_mass,
        "inertia": f_inertia.copy(),
        "k_f": f_kf,
        "sigma": f_sigma,
        "motor_tau": f_tau,
    }
    return (replace_fields(params, **changes) if changes else params), factors


class ParameterRandomization(DisturbanceWrapper, gym.utils.RecordConstructorArgs):
    """At every reset, draw the true mass, inertia, k_f, sigma and motor time constants.

    Each is its constructor value times a factor drawn uniformly in ``[1 - r, 1 + r]`` from
    this wrapper's own generator after the inner reset (so ``reset(seed=...)`` fixes the draw),
    and is set with ``set_true_params``. The env's nominal ``params``, which controllers use,
    are not touched: that mismatch is the point.

    Parameters
    ----------
    env:
        An env whose ``unwrapped`` implements :mod:`hexa_gym.protocol`.
    mass, inertia, k_f, sigma, motor_tau:
        Relative half-widths ``r`` in [0, 1) (0 keeps the value). ``inertia`` draws one factor
        per axis; ``motor_tau`` one factor for both ``tau_up`` and ``tau_down``.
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
    of the non-zero ranges (:data:`FIELDS_OF_RANGE`), see :mod:`hexa_gym.wrappers.params`.
    """

    uses_state = False
    requires = ("true_params", "set_true_params")

    def __init__(
        self,
        env: gym.Env,
        mass: float = 0.1,
        inertia: float = 0.2,
        k_f: float = 0.05,
        sigma: float = 0.2,
        motor_tau: float = 0.2,
        source: str | None = None,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, mass=mass, inertia=inertia, k_f=k_f, sigma=sigma, motor_tau=motor_tau, source=source
        )
        DisturbanceWrapper.__init__(self, env, source)
        self._ranges = relative_ranges(mass, inertia, k_f, sigma, motor_tau)
        check_randomizable(self.base.true_params, self._ranges)
        self.true_params: Any = None
        self.factors: dict[str, Any] = {}

    def on_reset(self) -> dict[str, Any]:
        self.true_params, self.factors = randomize_params(self.base.true_params, self.rng, **self._ranges)
        self.base.set_true_params(self.true_params)
        return self.detail()

    def detail(self) -> dict[str, Any]:
        """The episode's true params and factors, for ``info``."""
        factors = {k: np.array(v) if isinstance(v, np.ndarray) else v for k, v in self.factors.items()}
        return {"true_params": copy.copy(self.true_params), "factors": factors}  # fresh objects every call

    def apply(self, t: float, state: Any) -> tuple[Array, Array, dict[str, Any]]:
        return np.zeros(3), np.zeros(3), self.detail()


MAX_MISMATCH_FACTOR = 10.0
"""Largest factor :class:`ModelMismatch` accepts (true / nominal)."""


def check_mismatch(mass_factor: Any, inertia_factor: Any) -> tuple[float, float]:
    """The checked ``(mass_factor, inertia_factor)`` of :class:`ModelMismatch` and its twin, each in (0, 10]."""
    return tuple(  # type: ignore[return-value]
        check_range(name, v, 0.0, MAX_MISMATCH_FACTOR, "(true / nominal)", low_open=True)
        for name, v in (("mass_factor", mass_factor), ("inertia_factor", inertia_factor))
    )


def mismatch_params(nominal: Any, mass_factor: float, inertia_factor: float, where: str = "") -> Any:
    """``nominal`` with its mass and each inertia axis scaled by the factors (same type; its own checks run)."""
    check_params_fields(nominal, ("mass", "inertia"), "ModelMismatch")
    try:
        return replace_fields(
            nominal,
            mass=nominal.mass * mass_factor,
            inertia=tuple(float(i) * inertia_factor for i in nominal.inertia),
        )
    except ValueError as err:
        raise ValueError(
            f"{where}mass_factor={mass_factor!r}, inertia_factor={inertia_factor!r} give an airframe the params "
            f"reject: {err}"
        ) from err


class ModelMismatch(DisturbanceWrapper, gym.utils.RecordConstructorArgs):
    """Fixed model mismatch: after every reset the true mass and inertia are scaled by the given factors.

    Controllers keep the env's nominal ``params``; the engine flies the scaled ones (``set_true_params``).
    :class:`ParameterRandomization` draws such factors at random instead.

    Parameters
    ----------
    env:
        An env whose ``unwrapped`` implements :mod:`hexa_gym.protocol`.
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
        self, env: gym.Env, mass_factor: float = 1.2, inertia_factor: float = 1.3, source: str | None = None
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, mass_factor=mass_factor, inertia_factor=inertia_factor, source=source
        )
        DisturbanceWrapper.__init__(self, env, source)
        self.mass_factor, self.inertia_factor = check_mismatch(mass_factor, inertia_factor)
        self.true_params = mismatch_params(self.base.true_params, self.mass_factor, self.inertia_factor)

    def on_reset(self) -> dict[str, Any]:
        self.base.set_true_params(self.true_params)
        return {"true_mass_kg": self.true_params.mass}

    def apply(self, t: float, state: Any) -> tuple[Array, Array, dict[str, Any]]:
        return np.zeros(3), np.zeros(3), {"true_mass_kg": self.true_params.mass}
