"""Classical controllers of the paper as deterministic policies (SB3 ``predict`` signature).

* :class:`ADRCPolicy`: ADRC (eq. 29) with the SMESO (eq. 30) or a linear ESO.
* :class:`SMCPolicy`: sliding-mode control (eq. 43), sign or boundary layer.
* :class:`PDPolicy`: PD with gravity/Coriolis compensation (eqs. 23-24), no observer.

Each constructs with no arguments for the default airframe and the env's 250 Hz control rate;
``Policy.from_env(env)`` matches an env's rate, nominal params and action mode, and
``ADRCPolicy.for_sensing(model)`` / ``SMCPolicy.for_sensing(model)`` tune the observer time scale /
boundary layer for a :class:`hexa_gym.disturbances.sensing.SensingModel` (:mod:`~hexa_gym.controllers.tuning`,
from the noise propagation of :mod:`~hexa_gym.controllers.noise`).
"""

from hexa_gym.controllers.adrc import ADRCPolicy
from hexa_gym.controllers.base import ClassicalPolicy
from hexa_gym.controllers.gains import FeedbackGains, ObserverGains, SMCGains
from hexa_gym.controllers.observers import SMESO, LinearESO
from hexa_gym.controllers.pd import PDPolicy
from hexa_gym.controllers.smc import SMCPolicy

__all__ = [
    "ADRCPolicy",
    "ClassicalPolicy",
    "FeedbackGains",
    "LinearESO",
    "ObserverGains",
    "PDPolicy",
    "SMCGains",
    "SMCPolicy",
    "SMESO",
]
