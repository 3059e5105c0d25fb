"""Evaluation: the paper's case studies and harder ones, run for every policy, scored and reported.

* :func:`compare` (:mod:`~hexa_gym.evaluation.comparison`): the whole comparison from Python, the same code as
  ``hexa-gym compare``; returns the runs and their metrics as records and writes the report when ``out`` is given.
* :mod:`~hexa_gym.evaluation.scenarios`: every scenario in report order (``SCENARIOS``),
  :func:`get_scenario` by name and :func:`register_scenario` for your own; what a scenario is and the one time scale that shortens it
  (:meth:`Scenario.scaled`) are in :mod:`~hexa_gym.evaluation.scenario`; the cases in
  :mod:`~hexa_gym.evaluation.paper_cases` (with :mod:`~hexa_gym.evaluation.flight`, the tracking flight)
  and :mod:`~hexa_gym.evaluation.harder_cases`; the paper's numbers in :mod:`~hexa_gym.evaluation.claims`.
* :mod:`~hexa_gym.evaluation.registry`: every policy by name (``POLICIES``), :func:`register_policy` for your own
  controller, the ``hexa_gym.policies`` entry-point group for a package's; :mod:`~hexa_gym.evaluation.policies`
  registers the built-in ADRC, SMC and PD.
* :mod:`~hexa_gym.evaluation.study`: plug-ins ``NAME=module:factory`` and the TOML study file (``--study``).
* :mod:`~hexa_gym.evaluation.runner`: :func:`run_sweep` over scenario x policy x seed, in processes, on Ray or
  on the vector engine.
* :mod:`~hexa_gym.evaluation.metrics`: :class:`RunLog` and :func:`compute_metrics` (keys carry units).
* :mod:`~hexa_gym.evaluation.plots`, :mod:`~hexa_gym.evaluation.report`: figures and markdown.
* :mod:`~hexa_gym.evaluation.cli`: ``hexa-gym compare`` (``python experiments/compare.py``).

A comparison from Python::

    from hexa_gym.evaluation import compare
    result = compare(policies=["adrc", "pd"], scenarios=["paper_smc_comparison"], seeds=[0], quick=True)
    result.records  # one row per run: scenario, policy, seed and every metric

One run from Python::

    from hexa_gym.evaluation import Job, run_one
    entry = run_one(Job("paper_wind_shear", "adrc", seed=0, log_dir="results/logs"))
    entry["metrics"]["max_lateral_deviation_m"]
"""

from hexa_gym.evaluation.comparison import Comparison, compare
from hexa_gym.evaluation.metrics import METRIC_UNITS, RunLog, compute_metrics, event_metrics
from hexa_gym.evaluation.policies import describe_policy, sensing_model_of
from hexa_gym.evaluation.registry import (
    POLICIES,
    PerVehiclePolicy,
    PolicySpec,
    PolicyUnavailable,
    UnknownPolicyError,
    get_policy,
    policy_names,
    register_policy,
)
from hexa_gym.evaluation.runner import Job, fly, make_env, run_one, run_sweep
from hexa_gym.evaluation.scenario import QUICK_TIME_SCALE, Scenario, WrapperSpec
from hexa_gym.evaluation.scenarios import (
    PAPER_SCENARIOS,
    SCENARIO_NAMES,
    SCENARIOS,
    get_scenario,
    register_scenario,
    scenario_names,
)

__all__ = [
    "METRIC_UNITS",
    "PAPER_SCENARIOS",
    "POLICIES",
    "QUICK_TIME_SCALE",
    "SCENARIOS",
    "SCENARIO_NAMES",
    "Comparison",
    "Job",
    "PerVehiclePolicy",
    "PolicySpec",
    "PolicyUnavailable",
    "RunLog",
    "Scenario",
    "UnknownPolicyError",
    "WrapperSpec",
    "compare",
    "compute_metrics",
    "describe_policy",
    "event_metrics",
    "fly",
    "get_policy",
    "get_scenario",
    "make_env",
    "policy_names",
    "register_policy",
    "register_scenario",
    "run_one",
    "run_sweep",
    "scenario_names",
    "sensing_model_of",
]
