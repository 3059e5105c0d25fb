"""Airframe params as wrappers see them: any object with the fields a wrapper needs.

The wrappers that read or change ``true_params`` (:class:`~hexa_gym.wrappers.PayloadMass`,
:class:`~hexa_gym.wrappers.ParameterRandomization`) never require a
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
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Sequence
from typing import Any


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
