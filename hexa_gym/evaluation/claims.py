"""The report's claims: the paper's numbers for each case study, our realistic-sensing targets, and how both are judged.

A :class:`PaperClaim` is one number the paper reports for a case (the cases carry theirs in
:attr:`Scenario.claims <hexa_gym.evaluation.scenario.Scenario.claims>`); :func:`claim_value` reads our
number from the runs and :func:`verdict` compares. :data:`TARGETS` are the bounds we set ourselves
for the realistic-sensing cases.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

Run = dict[str, Any]


@dataclass(frozen=True)
class PaperClaim:
    """One number the paper reports for a case study, and how to read ours.

    ``metric`` is a key of the run metrics, or ``"events_on:<field>:<axis>"``: the mean of that
    onset-record field (see :func:`~hexa_gym.evaluation.metrics.event_metrics`) over the onsets
    whose window has a non-zero true force. ``policy`` is the policy whose runs are compared;
    ``kind`` says how to judge: ``"bound"`` (paper: at most ``value``), ``"value"`` (paper: about
    ``value``; a match within ``tolerance``, relative), ``"zero"`` (paper: about 0; a match below
    ``value``) or ``"report"`` (shown, not judged). ``scale`` multiplies our number before the
    comparison and display (e.g. 100 for a percentage).
    """

    label: str
    paper_text: str
    value: float
    metric: str
    policy: str = "adrc"
    kind: str = "bound"
    tolerance: float = 0.25
    scale: float = 1.0
    unit: str = "m"
    note: str = ""


def _mean(values: list[Any]) -> float | None:
    v = [float(x) for x in values if x is not None]
    return float(np.mean(v)) if v else None


def claim_value(claim: PaperClaim, runs: list[Run]) -> float | None:
    """Our number for ``claim`` over ``runs`` (summary entries): the mean over seeds, times ``claim.scale``."""
    if claim.metric.startswith("events_on:"):
        _, key, axis = claim.metric.split(":")
        vals = []
        for r in runs:
            on = [e for e in r["events"] if e.get(key) is not None and sum(e.get("mean_abs_true_force_n") or [0]) > 0]
            if on:
                vals.append(float(np.mean([e[key][int(axis)] for e in on])))
        v = _mean(vals)
    else:
        v = _mean([r["metrics"].get(claim.metric) for r in runs])
    return None if v is None else v * claim.scale


def verdict(claim: PaperClaim, ours: float | None, crashed: bool) -> str:
    """``"beats"`` (at most half a bound), ``"matches"``, ``"falls short"`` (or ``"differs"``, ``"-"``) for one claim."""
    if claim.kind == "report":
        return "-"
    if ours is None or crashed:
        return "falls short" + (" (crashed)" if crashed else " (no value)")
    if claim.kind == "bound":
        return "beats" if ours <= 0.5 * claim.value else ("matches" if ours <= claim.value else "falls short")
    if claim.kind == "zero":
        return "matches" if abs(ours) <= claim.value else "falls short"
    close = abs(ours - claim.value) <= claim.tolerance * abs(claim.value)
    return "matches" if close else ("differs (higher)" if ours > claim.value else "differs (lower)")


TARGETS: tuple[tuple[str, str, str, str, float], ...] = (
    ("sensor_noise", "adrc", "rms_position_error_m", "ADRC RMS position error, SensorNoise defaults", 0.01),
    ("sensor_noise", "adrc", "saturation_fraction", "ADRC steps with a rotor at a limit", 0.05),
    ("realistic_wind_shear", "adrc", "max_lateral_deviation_m", "ADRC max x-y deviation (paper +/-15 cm)", 0.03),
    ("realistic_wind_blow", "adrc", "max_lateral_deviation_m", "ADRC max x-y deviation (paper +/-5 cm)", 0.01),
    ("realistic_payload", "adrc", "max_deviation_m", "ADRC peaks when the load comes and goes (paper 20 cm)", 0.04),
)
"""Realistic-sensing targets: (scenario, policy, metric, what, upper bound in the metric's unit)."""
