"""A payload as a change of the simulated airframe, not a pure force.

:class:`PayloadMass` adds a point mass ``m_p`` to the true params for a time window (through
``set_true_params``), so gravity, the inertia and the response to thrust all change as with a
real load. An optional offset ``r`` of the load from the centre of mass (body frame) is realised
as the gravity torque of the load about the original centre of mass,

.. math:: \\tau_b = r \\times (R_b^T \\, m_p \\, (0, 0, -g)),

set through ``set_external_wrench``; its inertia about that point, ``m_p (|r|^2 I - r r^T)``,
adds its diagonal to the true inertia (the protocol's inertia is diagonal). The small shift of
the centre of mass itself, and the inertial torques of an off-centre load under acceleration,
are neglected.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike

from hexa_gym.model.params import GRAVITY
from hexa_gym.protocol import State
from hexa_gym.validation import check_range, check_vector3
from hexa_gym.wrappers.base import ZERO3, Array, WrenchWrapper
from hexa_gym.wrappers.params import check_params_fields, replace_fields
from hexa_gym.wrappers.schedules import active_window, check_window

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
    weight_body = rotation.T @ np.array([0.0, 0.0, -mass * g])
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


class PayloadMass(WrenchWrapper, gym.utils.RecordConstructorArgs):
    """The payload of section 5.2 as extra mass in the engine for a time window.

    The default ``mass`` is 5 N / g = 0.51 kg, the load whose weight is the paper's -5 N (a
    quarter of the weight of its 2.1 kg hexarotor: give your airframe's load). At the
    start of the window the wrapper reads the current true params, adds the load (see
    :func:`payload_params`) and sets them; at its end it takes the load off again. The
    controller's nominal params are untouched.

    Parameters
    ----------
    env:
        An env whose ``unwrapped`` implements :mod:`hexa_gym.protocol`.
    start:
        Time the load is picked up, s.
    duration:
        How long it is carried, s (>= 0, default 12 s).
    mass:
        Load mass in kg, in (0, 1e6].
    com_offset:
        Load position relative to the centre of mass, m, body frame, shape (3,), each within
        +-100 m; default at the centre of mass (no torque).

    Needs ``sim_time``, ``set_external_wrench``, ``true_state``, ``true_params`` and
    ``set_true_params``; the params may be of any type with ``mass`` and ``inertia`` (and ``g``,
    else :data:`hexa_gym.model.params.GRAVITY`), see :mod:`hexa_gym.wrappers.params`.
    source:
        Name of this wrapper's external-wrench source (default ``"PayloadMass"``).

    ``info["disturbance"]["sources"][source]`` holds ``added_mass_kg`` and
    ``gravity_force_world`` (N, the load's weight while carried: what an observer should see,
    though it is not an external force of the protocol), beside the torque actually set.

    Example
    -------
    >>> import gymnasium as gym, hexa_gym
    >>> from hexa_gym.wrappers import PayloadMass
    >>> env = PayloadMass(gym.make("TiltedHexarotor-v0"), start=15.0, com_offset=(0.05, 0.0, -0.1))
    """

    requires = ("sim_time", "set_external_wrench", "true_state", "true_params", "set_true_params")

    def __init__(
        self,
        env: gym.Env,
        start: float,
        duration: float = 12.0,
        mass: float = 5.0 / GRAVITY,
        com_offset: ArrayLike = (0.0, 0.0, 0.0),
        source: str | None = None,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, start=start, duration=duration, mass=mass, com_offset=com_offset, source=source
        )
        WrenchWrapper.__init__(self, env, source)
        self._start, self._duration = check_window(start, duration)
        self._mass, self._offset = check_payload(self.base.true_params, mass, com_offset)
        self._before: Any = None
        self._loaded: Any = None

    @property
    def carrying(self) -> bool:
        """True while the load is on."""
        return self._loaded is not None

    def on_reset(self) -> dict[str, Any]:
        # env.reset restored the constructor params: the load is off.
        self._before = self._loaded = None
        return self.wrench_detail()

    def wrench(self, t: float, state: State) -> tuple[Array, Array]:
        on = active_window(t, self._start, self._duration)
        if on and self._loaded is None:
            self._before = self.base.true_params
            self._loaded = payload_params(self._before, self._mass, self._offset)
            self.base.set_true_params(self._loaded)
        elif not on and self._loaded is not None:
            current = self.base.true_params
            if current == self._loaded:
                self.base.set_true_params(self._before)
            else:  # someone else changed the params meanwhile: take off only the load
                self.base.set_true_params(payload_params(current, -self._mass, self._offset))
            self._before = self._loaded = None
        if self._loaded is None or not np.any(self._offset):
            return ZERO3, ZERO3
        return ZERO3, payload_torque_body(state.rotation, self._mass, self._offset, gravity_of(self._loaded))

    def wrench_detail(self) -> dict[str, Any]:
        m = self._mass if self.carrying else 0.0
        g = gravity_of(self.base.true_params)
        return {"added_mass_kg": m, "gravity_force_world": np.array([0.0, 0.0, -m * g])}
