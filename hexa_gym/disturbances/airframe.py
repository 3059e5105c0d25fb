"""The airframe disturbances: a payload mass, a motor fault, parameter randomization and model mismatch.

They change the simulated airframe (``set_true_params``, ``set_rotor_effectiveness``) instead of setting a
wrench. Each is a frozen dataclass holding its arguments, defaults and the checks that need no env
(:class:`PayloadMassModel`, :class:`MotorFaultModel`, :class:`ParameterRandomizationModel`,
:class:`ModelMismatchModel`); the checks against the env's airframe (a rotor index, a load the airframe can
still lift) are methods, and the changes are pure functions of the params (:func:`payload_params`,
:func:`randomize_params`, :func:`mismatch_params`). The single-env wrappers and their vector twins call
the same ones.

Airframe params as these see them: any object with the fields a disturbance needs. The  never require a
:class:`~hexa_gym.model.params.HexarotorParams`. They state the fields they use and check them at
construction (:func:`check_params_fields`); a new value is made with :func:`replace_fields`,
which keeps the params' own type (a dataclass, frozen or not, a ``NamedTuple``, or any object
that can be copied and have its attributes set). Fields and units:

=============  ==========================================================  ======================
field          meaning                                                     used by
=============  ==========================================================  ======================
``mass``       total mass, kg                                              PayloadMass, ParameterRandomization
``inertia``    diagonal inertia (I_xx, I_yy, I_zz), kg m^2                 PayloadMass, ParameterRandomization
``g``          gravity magnitude, m/s^2 (optional: GRAVITY when absent)    PayloadMass
``k_f``        rotor thrust coefficient, N s^2 / rad^2                     ParameterRandomization
``sigma``      rotor drag-to-thrust ratio, m                               ParameterRandomization
``tau_up``,    motor time constants, s                                     ParameterRandomization
``tau_down``
=============  ==========================================================  ======================

A load at an offset ``r`` from the centre of mass (body frame) adds the gravity torque of the load about the
original centre of mass,

.. math:: \\tau_b = r \\times (R_b^T \\, m_p \\, (0, 0, -g)),

and its inertia about that point, ``m_p (|r|^2 I - r r^T)``, adds its diagonal to the true inertia (the
protocol's inertia is diagonal). The small shift of the centre of mass itself, and the inertial torques of an
off-centre load under acceleration, are neglected.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexa_gym.disturbances.base import ZERO3, Array, is_scalar, set_fields
from hexa_gym.disturbances.schedules import active_window, check_window
from hexa_gym.model.params import GRAVITY
from hexa_gym.validation import check_finite, check_nonnegative, check_range, check_vector3, integer

# --- defaults sized for hexa_gym's airframe ------------------------------------------------------------------

REFERENCE_MASS_KG = 2.1
"""Mass of hexa_gym's hexarotor (:class:`~hexa_gym.model.params.HexarotorParams`), kg: the airframe that the
defaults of ``DrydenWind`` (areas) and ``PayloadMass`` (load) are sized for."""
SCALE_OUTSIDE = 3.0
"""A default is scaled to the airframe when its mass differs from :data:`REFERENCE_MASS_KG` by more than this
factor (either way); within it the default is kept as it is."""
AREA_RULE = "the areas of a similar airframe grow as mass^(2/3)"
"""Why ``DrydenWind``'s default areas are scaled by ``(mass / 2.1)^(2/3)`` (:func:`airframe_default`)."""
LOAD_RULE = "the same quarter of its weight as the paper's 5 N load"
"""Why ``PayloadMass``'s default load is scaled by ``mass / 2.1`` (:func:`airframe_default`)."""
_WARNED: set[tuple[str, str, float]] = set()


def airframe_default(who: str, argument: str, default: ArrayLike, mass: Any, exponent: float, rule: str) -> Any:
    """The default ``default`` of ``who``'s ``argument``, scaled to an airframe of ``mass`` kg when needed.

    Within a factor :data:`SCALE_OUTSIDE` of the 2.1 kg reference the default is returned as it is. Outside it
    the default is multiplied by ``(mass / 2.1) ** exponent`` (``rule`` says why, e.g. "area grows as mass^(2/3)
    for a similar airframe"), and a ``UserWarning`` says so, once per wrapper, argument and mass. ``mass`` may be
    None (the env has no ``true_params``: nothing to scale from) or one value per vehicle (their mean is used).
    """
    if mass is None:
        return default
    m = float(np.mean(np.asarray(mass, dtype=float)))
    ratio = m / REFERENCE_MASS_KG
    if not (math.isfinite(ratio) and ratio > 0) or 1.0 / SCALE_OUTSIDE <= ratio <= SCALE_OUTSIDE:
        return default
    scaled = np.asarray(default, dtype=float) * ratio**exponent
    value = float(scaled) if scaled.ndim == 0 else tuple(float(v) for v in scaled)
    key = (who, argument, round(m, 9))
    if key not in _WARNED:
        _WARNED.add(key)
        shown = f"{value:.4g}" if scaled.ndim == 0 else "(" + ", ".join(f"{v:.3g}" for v in scaled) + ")"
        warnings.warn(
            f"{who}: the airframe weighs {m:.4g} kg, {ratio:.3g} x the 2.1 kg hexarotor its default {argument} is "
            f"sized for; using {argument}={shown} ({rule}). Pass {argument}= to set your airframe's.",
            UserWarning,
            stacklevel=4,
        )
    return value


# --- params of any type -------------------------------------------------------------------------------------


def check_params_fields(params: Any, fields: Sequence[str], who: str, hint: str = "") -> None:
    """``TypeError`` naming the fields in ``fields`` that ``params`` lacks (``who`` needs them)."""
    missing = [f for f in fields if not hasattr(params, f)]
    if missing:
        raise TypeError(
            f"{who} needs the airframe params fields {', '.join(fields)}, but the env's true_params "
            f"({type(params).__name__}) has no {', '.join(missing)}{hint} (see hexa_gym.wrappers.params)"
        )


def replace_fields(params: Any, **changes: Any) -> Any:
    """A copy of ``params`` with ``changes``, of the same type (validated by its own constructor
    for dataclasses and named tuples)."""
    if dataclasses.is_dataclass(params) and not isinstance(params, type):
        return dataclasses.replace(params, **changes)
    if isinstance(params, tuple) and hasattr(params, "_replace"):
        return params._replace(**changes)
    new = copy.copy(params)
    try:
        for name, value in changes.items():
            setattr(new, name, value)
    except (AttributeError, TypeError) as err:
        raise TypeError(
            f"cannot change {', '.join(changes)} of {type(params).__name__}: give the env a dataclass or "
            f"NamedTuple as true_params, or an object whose attributes can be set ({err})"
        ) from None
    return new


# --- payload mass -------------------------------------------------------------------------------------------

PARAMS_FIELDS = ("mass", "inertia")
"""Fields of the airframe params that :class:`PayloadMass` reads (``g`` too if present; see
:mod:`hexa_gym.wrappers.params`)."""


def gravity_of(params: Any) -> float:
    """``params.g`` in m/s^2 if the params have it, else :data:`hexa_gym.model.params.GRAVITY`."""
    return float(getattr(params, "g", GRAVITY))


def payload_params(params: Any, mass: float, com_offset: ArrayLike = ZERO3) -> Any:
    """``params`` carrying a point mass ``mass`` (kg) at ``com_offset`` (m, body frame) from the
    centre of mass: the mass adds up and the diagonal of ``mass (|r|^2 I - r r^T)`` adds to the
    inertia (kg m^2). ``params``: any object with ``mass`` and ``inertia`` (3 values); the
    result has its type."""
    r = np.asarray(com_offset, dtype=float)
    extra = mass * (np.dot(r, r) - r * r)
    inertia = tuple(float(i + e) for i, e in zip(params.inertia, extra))
    return replace_fields(params, mass=params.mass + mass, inertia=inertia)


def payload_torque_body(rotation: Array, mass: float, com_offset: Array, g: float = GRAVITY) -> Array:
    """Gravity torque in N m (body frame) of a point mass ``mass`` (kg) at ``com_offset`` (m,
    body frame): ``r x (R^T m (0, 0, -g))`` with ``rotation`` the body-to-world matrix."""
    weight_body = rotation.T.dot(np.array([0.0, 0.0, -mass * g]))
    return np.cross(com_offset, weight_body)


MAX_LOAD_KG = 1e6
"""Largest load :class:`PayloadMass` accepts, kg (a sanity bound)."""
MAX_OFFSET_M = 100.0
"""Largest centre-of-mass offset per axis :class:`PayloadMass` accepts, m (a sanity bound)."""


def check_payload(params: Any, mass: Any, com_offset: Any, who: str = "PayloadMass") -> tuple[float, Array]:
    """The checked ``(mass kg, com_offset (3,) m)`` of :class:`PayloadMass` (and its vector twin) for an airframe
    ``params`` (any object with ``mass`` and 3 diagonal ``inertia`` values) that must still fly with the load."""
    m = check_range("mass", mass, 0.0, MAX_LOAD_KG, "kg", low_open=True)
    offset = check_vector3("com_offset", com_offset, "m", bound=MAX_OFFSET_M)
    check_params_fields(params, PARAMS_FIELDS, who)
    if np.shape(params.inertia) != (3,):
        raise TypeError(f"{who} needs true_params.inertia as 3 diagonal values (kg m^2), got {params.inertia!r}")
    try:
        payload_params(params, m, offset)  # the params' own checks, e.g. still able to hover
    except ValueError as err:
        raise ValueError(f"mass {mass!r} kg at com_offset {offset.tolist()} m is not flyable: {err}") from None
    return m, offset


def payload_torque_batch(rotation: Array, weight_world: Array, com_offset: Array) -> Array:
    """:func:`payload_torque_body` for n vehicles: ``rotation`` (n, 3, 3), the load's weight (n, 3) N (world)."""
    weight_body = np.einsum("nji,nj->ni", rotation, weight_world)
    return np.cross(com_offset, weight_body)


@dataclass(frozen=True)
class PayloadMassModel:
    """A point mass ``mass`` (kg, in (0, 1e6], default 5 N / g: the paper's -5 N load) carried on
    ``start <= t <= start + duration`` s (``start`` required, ``duration`` default 12 s) at ``com_offset``
    (m, body frame, each within +-100 m; default the centre of mass). :meth:`check_airframe` checks an
    airframe can carry it."""

    start: float
    duration: float = 12.0
    mass: float = 5.0 / GRAVITY
    com_offset: ArrayLike = (0.0, 0.0, 0.0)
    name: ClassVar[str] = "PayloadMass"

    def __post_init__(self) -> None:
        start, duration = check_window(self.start, self.duration)
        mass = check_range("mass", self.mass, 0.0, MAX_LOAD_KG, "kg", low_open=True)
        offset = check_vector3("com_offset", self.com_offset, "m", bound=MAX_OFFSET_M)
        set_fields(self, start=start, duration=duration, mass=mass, com_offset=offset)

    def check_airframe(self, params: Any, who: str = "PayloadMass") -> Any:
        """``TypeError``/``ValueError`` unless ``params`` (``mass``, 3 diagonal ``inertia``) still fly with the load;
        returns them with the load on (:meth:`loaded`)."""
        check_params_fields(params, PARAMS_FIELDS, who)
        if np.shape(params.inertia) != (3,):
            raise TypeError(f"{who} needs true_params.inertia as 3 diagonal values (kg m^2), got {params.inertia!r}")
        try:
            return payload_params(params, self.mass, self.com_offset)  # the params' own checks, e.g. can hover
        except ValueError as err:
            raise ValueError(
                f"mass {self.mass!r} kg at com_offset {self.com_offset.tolist()} m is not flyable: {err}"  # type: ignore[union-attr]
            ) from None

    def carried(self, t: ArrayLike) -> Any:
        """Whether the load is on at ``t`` s (a bool, or one per vehicle)."""
        return active_window(t, self.start, self.duration)

    def loaded(self, params: Any) -> Any:
        """``params`` with the load on."""
        return payload_params(params, self.mass, self.com_offset)

    def unloaded(self, current: Any, before: Any, loaded: Any) -> Any:
        """The params once the load is off: ``before`` if nobody changed ``loaded`` meanwhile, else ``current``
        with only the load taken off."""
        return before if current == loaded else payload_params(current, -self.mass, self.com_offset)


# --- motor fault --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class MotorFaultModel:
    """Rotor ``rotor`` (0-based, default 0) loses ``fraction`` (in [0, 1], default 0.5) of its thrust from the
    first control step starting at or after ``start`` s (default 0) for ``duration`` s (>= 0, default inf)."""

    rotor: int = 0
    fraction: float = 0.5
    start: float = 0.0
    duration: float = math.inf
    name: ClassVar[str] = "MotorFault"

    def __post_init__(self) -> None:
        set_fields(
            self,
            rotor=integer("rotor", self.rotor, -(2**63), 2**63 - 1),  # the range: check_rotors
            fraction=check_range("fraction", self.fraction, 0.0, 1.0),
            start=check_finite("start", self.start, "s"),
            duration=check_nonnegative("duration", self.duration, "s", allow_inf=True),
        )

    def check_rotors(self, n_rotors: int) -> None:
        """``ValueError`` unless ``rotor`` is one of ``n_rotors`` rotors."""
        integer("rotor", self.rotor, 0, n_rotors - 1)

    def init(self, n: int | None = None) -> FaultState:
        """The state of a fresh episode: no fault yet, for one vehicle (``n`` None) or ``n`` vehicles."""
        if n is None:
            return FaultState(math.nan, False)
        return FaultState(np.full(n, np.nan), np.zeros(n, dtype=bool))

    def reset(self, state: FaultState, ids: NDArray[np.intp]) -> None:
        """Fresh episodes for the vehicles ``ids`` of a batched state."""
        state.before[ids] = np.nan
        state.done[ids] = False

    def transition(self, state: FaultState, t: ArrayLike) -> tuple[Any, Any]:
        """``(begin, end)`` at the control step starting at ``t`` s: the fault begins (not active, not done yet,
        ``t >= start``) or ends (active and ``t > start + duration``); bools, or one per vehicle."""
        if is_scalar(t):
            active = state.before == state.before  # not NaN
            return (not state.done and not active and t >= self.start), (active and t > self.start + self.duration)
        t = np.asarray(t)
        active = ~np.isnan(state.before)
        return ~state.done & ~active & (t >= self.start), active & (t > self.start + self.duration)

    def change(
        self, state: FaultState, effectiveness: ArrayLike, begin: Any, end: Any, rotor: Any = None, fraction: Any = None
    ) -> Array:
        """The new rotor effectiveness, (n_rotors,) or (n, n_rotors), where the fault ``begin``s or ``end``s: the
        rotor's value is multiplied by ``1 - fraction`` (so faults stack), and the value found is put back at the
        end. ``state`` records it. A batch may give each vehicle its own ``rotor`` and ``fraction`` ((n,) arrays,
        checked by the caller); by default every vehicle has the model's."""
        eff = np.array(effectiveness, dtype=float)
        if is_scalar(state.before):
            if begin:
                state.before = float(eff[self.rotor])
                eff[self.rotor] *= 1.0 - self.fraction
            elif end:
                eff[self.rotor] = state.before
                state.before, state.done = math.nan, True
            return eff
        rows = np.arange(len(eff))
        rotor = np.broadcast_to(self.rotor if rotor is None else rotor, rows.shape)
        fraction = np.broadcast_to(self.fraction if fraction is None else fraction, rows.shape)
        state.before[begin] = eff[rows[begin], rotor[begin]]
        eff[rows[begin], rotor[begin]] *= 1.0 - fraction[begin]
        eff[rows[end], rotor[end]] = state.before[end]
        state.before[end] = np.nan
        state.done |= end
        return eff


@dataclass
class FaultState:
    """A :class:`MotorFaultModel` episode: the rotor's effectiveness found when the fault began (NaN while it is
    not on) and whether it has ended; a float and a bool for one vehicle, (n,) arrays for n."""

    before: Any
    done: Any

    @property
    def active(self) -> Any:
        """True while the fault is on (a bool, or one per vehicle)."""
        return self.before == self.before if is_scalar(self.before) else ~np.isnan(self.before)


# --- parameter randomization and model mismatch -------------------------------------------------------------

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


@dataclass(frozen=True)
class ParameterRandomizationModel:
    """Relative half-widths ``r`` in [0, 1) of the true mass, inertia (one factor per axis), k_f, sigma and motor
    time constants (one factor for both), drawn uniformly in ``[1 - r, 1 + r]`` at every reset
    (:func:`randomize_params`). Every range defaults to 0: only the ones named are randomized (before
    issue 22 the unnamed ones defaulted to 0.1, 0.2, 0.05, 0.2 and 0.2). :meth:`check_airframe` checks the airframe has the fields and still hovers."""

    mass: float = 0.0
    inertia: float = 0.0
    k_f: float = 0.0
    sigma: float = 0.0
    motor_tau: float = 0.0
    name: ClassVar[str] = "ParameterRandomization"

    def __post_init__(self) -> None:
        set_fields(self, **relative_ranges(self.mass, self.inertia, self.k_f, self.sigma, self.motor_tau))

    @property
    def ranges(self) -> dict[str, float]:
        """The half-widths by name."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    def check_airframe(self, params: Any, who: str = "ParameterRandomization") -> None:
        check_randomizable(params, self.ranges, who)

    def draw(self, params: Any, rng: np.random.Generator) -> tuple[Any, dict[str, Any]]:
        """:func:`randomize_params` of ``params`` (7 uniforms from ``rng``)."""
        return randomize_params(params, rng, **self.ranges)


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


@dataclass(frozen=True)
class ModelMismatchModel:
    """Fixed factors (true / nominal, each in (0, 10]) of the mass (default 1.2) and of every inertia axis (1.3)."""

    mass_factor: float = 1.2
    inertia_factor: float = 1.3
    name: ClassVar[str] = "ModelMismatch"

    def __post_init__(self) -> None:
        m, i = check_mismatch(self.mass_factor, self.inertia_factor)
        set_fields(self, mass_factor=m, inertia_factor=i)

    def true_params(self, nominal: Any, where: str = "") -> Any:
        """:func:`mismatch_params` of ``nominal``."""
        return mismatch_params(nominal, self.mass_factor, self.inertia_factor, where)
