"""Every scenario of the evaluation, in report order, and :func:`get_scenario` by name.

==========================  ===================================================================
name                        set-up
==========================  ===================================================================
``paper_tracking``          take off, go to the start, one loop of eq. 40 at a flyable f_t
                            (picked with :meth:`Lemniscate.feasibility`, docs/paper-notes.md#e8), hover
``paper_tracking_stress``   the same at the paper's f_t = 0.5 Hz (41 m/s^2: saturates, docs/paper-notes.md#e8)
``paper_wind_shear``        take off to (1, 1, 2) m, eq. 41 (0.5 N square waves, 31-45 s)
``paper_wind_blow``         take off to (1, 1, 2) m, eq. 42 (0.5 N rotating, 22-32 s)
``paper_payload``           take off to 2 m with the observer out of the loop until 10 s,
                            then -5 N in z on 20-32 s
``paper_smc_comparison``    take off to (0, 0, 2) m with 10 deg yaw, 20 s
``realistic_tracking``      ``paper_tracking`` with RotorS-like odometry (``SensorNoise(preset="rotors")``)
``realistic_wind_shear``    ``paper_wind_shear`` with RotorS-like odometry
``realistic_wind_blow``     ``paper_wind_blow`` with RotorS-like odometry
``realistic_payload``       ``paper_payload`` with RotorS-like odometry
``dryden``                  hover at (1, 1, 2) m in light Dryden turbulence (15 kt at 20 ft)
``sensor_noise``            hover at (1, 1, 2) m, Gaussian noise on x1, x2 (SensorNoise defaults)
``model_mismatch``          hover at (1, 1, 2) m, true mass +20 %, true inertia +30 %
``motor_fault``             hover at (1, 1, 2) m, rotor 1 loses 30 % of its thrust at 10 s
``combined``                all four of the above at once
==========================  ===================================================================

Every flight starts on the ground (``initial_state="ground"``) and takes off along a minimum-jerk
set point, as in the paper. Where things are:

* what a scenario is, and the one rule that shortens it (:meth:`Scenario.scaled`):
  :mod:`hexa_gym.evaluation.scenario`;
* the paper's cases and their realistic-sensing twins: :mod:`hexa_gym.evaluation.paper_cases`
  (the tracking flight: :mod:`hexa_gym.evaluation.flight`);
* the harder cases: :mod:`hexa_gym.evaluation.harder_cases`;
* the paper's numbers and how ours are judged: :mod:`hexa_gym.evaluation.claims`.

The groups (:data:`PAPER_SCENARIOS`, :data:`REALISTIC_SCENARIOS`, :data:`HARDER_SCENARIOS`) come from
each scenario's :attr:`Scenario.group <hexa_gym.evaluation.scenario.Scenario.group>`.
"""

from __future__ import annotations

from hexa_gym.evaluation import harder_cases as harder
from hexa_gym.evaluation import paper_cases as paper
from hexa_gym.evaluation.claims import PaperClaim
from hexa_gym.evaluation.flight import FEASIBILITY_MARGIN, STRESS_F_T_HZ, flyable_frequency
from hexa_gym.evaluation.paper_cases import change_times
from hexa_gym.evaluation.scenario import QUICK_TIME_SCALE, Scenario, WrapperSpec, check_time_scale
from hexa_gym.wrappers.randomization import ModelMismatch  # noqa: F401  (its old home; now in hexa_gym.wrappers)

__all__ = [
    "FEASIBILITY_MARGIN",
    "HARDER_SCENARIOS",
    "PAPER_SCENARIOS",
    "QUICK_TIME_SCALE",
    "REALISTIC_SCENARIOS",
    "SCENARIOS",
    "SCENARIO_NAMES",
    "STRESS_F_T_HZ",
    "PaperClaim",
    "Scenario",
    "WrapperSpec",
    "change_times",
    "flyable_frequency",
    "get_scenario",
    "realistic_twin",
]

_tracking, _shear, _blow, _payload = paper.tracking(), paper.wind_shear(), paper.wind_blow(), paper.payload()

SCENARIOS: tuple[Scenario, ...] = (
    _tracking,
    paper.tracking(stress=True),
    _shear,
    _blow,
    _payload,
    paper.smc_comparison(),
    paper.realistic(_tracking),
    paper.realistic(_shear),
    paper.realistic(_blow),
    paper.realistic(_payload),
    harder.dryden(),
    harder.sensor_noise(),
    harder.model_mismatch(),
    harder.motor_fault(),
    harder.combined(),
)
"""Every scenario at full length, in report order."""

_BY_NAME = {s.name: s for s in SCENARIOS}
SCENARIO_NAMES: tuple[str, ...] = tuple(_BY_NAME)
"""Every scenario's name, in report order."""
PAPER_SCENARIOS: tuple[str, ...] = tuple(s.name for s in SCENARIOS if s.group == "paper")
"""The paper's case studies with ideal sensing."""
REALISTIC_SCENARIOS: tuple[str, ...] = tuple(s.name for s in SCENARIOS if s.group == "realistic")
"""Paper cases repeated with realistic sensing (each names its case in ``paper_case``)."""
HARDER_SCENARIOS: tuple[str, ...] = tuple(s.name for s in SCENARIOS if s.group == "harder")
"""Cases the paper never tried."""


def get_scenario(name: str, time_scale: float = 1.0, *, quick: bool = False) -> Scenario:
    """Scenario ``name`` with every time multiplied by ``time_scale`` in [MIN_TIME_SCALE, 1] (:meth:`Scenario.scaled`).

    ``quick=True`` is ``time_scale=QUICK_TIME_SCALE``, the short test version. An unknown name
    raises ``ValueError`` listing the valid ones.
    """
    if name not in _BY_NAME:
        raise ValueError(f"unknown scenario {name!r}; valid scenarios: {', '.join(SCENARIO_NAMES)}")
    k = check_time_scale(time_scale)
    if quick:
        if k != 1.0:
            raise ValueError(f"give quick=True or time_scale, not both (got time_scale={time_scale!r})")
        k = QUICK_TIME_SCALE
    return _BY_NAME[name].scaled(k)


def realistic_twin(name: str) -> str | None:
    """The name of the scenario that repeats ``name`` with realistic sensing, or ``None``."""
    return next((s.name for s in SCENARIOS if s.paper_case == name), None)
