"""Per-run logs and the metrics computed from them (pure numpy, no engine).

A :class:`RunLog` holds one flight sampled at the control rate: the *true* state (never the
noisy measurement), the reference, the action, the rotor speeds, the true external disturbance
and the observer's estimate where the policy has one. :func:`compute_metrics` turns it into a
flat dict whose keys carry their units; :func:`event_metrics` gives the peak deviation and the
recovery time after each disturbance onset.

Definitions (``e_p = p_ref - p`` in m, ``e_eta = wrap(eta_ref - eta)`` in rad):

* ``rms_position_error_m`` = ``sqrt(mean |e_p|^2)``; ``max_position_error_m`` = ``max |e_p|``.
* ``rms_attitude_error_deg`` / ``max_attitude_error_deg``: the same for ``|e_eta|``, in deg.
* ``steady_state_position_error_m``: RMS of ``|e_p|`` over the last ``steady_window_s`` (5 s) of the
  flight; a constant offset ``d`` gives ``d``, an oscillation counts too.
* ``position_error_before_observer_m``: mean ``|e_p|`` over the second before the observer enters
  the feedback (``estimate_from_s`` > 0; the paper's payload case), else ``None``.
* ``max_lateral_deviation_m`` / ``max_deviation_m``: the largest horizontal (x, y) / 3-D
  deviation ``|e_p(t) - e_pre|`` after any onset, where ``e_pre`` is the mean error over the
  second before that onset (so a standing offset is not counted as a deviation).
* ``recovery_time_s``: the worst, over the onsets, of the time from the onset until the 3-D
  deviation re-enters, and then stays in, a band of ``recovery_tol_m`` (2 cm) until the next
  onset; 0 if it never leaves the band; ``None`` (and ``n_unrecovered_events`` > 0) if it is
  still outside when the next onset (or the end) comes.
* ``control_effort``: mean over time and rotors of ``((w - w_hover) / omega_max)^2``, dimensionless
  (the env's reward term), with ``w`` the actual rotor speeds.
* ``saturation_fraction``: fraction of control steps where a rotor command sat at 0 or
  ``omega_max`` (the env's ``info["saturated"]``, whoever clipped it) or the policy could not
  deliver the wrench it asked for (``policy.saturated``: requested != delivered).
* ``estimate_error_rms_n``: RMS over time of ``|m_nom xhat3_p - (f_ext - m_nom g e3)|`` in N, i.e.
  the observer's translational total disturbance (eq. 28, world frame, times the nominal mass,
  docs/paper-notes.md#e6) against the true external force plus the nominal weight; ``None`` without an observer.
  Samples before ``estimate_from_s`` (the observer switch-on) or, for a flight that starts on the
  ground, before lift-off (z > 0.15 m: the ground's contact force is not an external force), plus
  ``estimate_settle_s``, are skipped.
* ``crashed`` / ``crash_time_s`` / ``crash_reason``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hexa_gym.model.kinematics import wrap_angle
from hexa_gym.model.params import GRAVITY

Array = NDArray[np.float64]

GRAVITY_M_S2 = GRAVITY
"""Gravity in m/s^2: :data:`hexa_gym.model.params.GRAVITY` (this name is kept for the plots)."""
LIFTOFF_Z_M = 0.15
"""Height (m) above which a flight that started on the ground (z = 0.1 m) counts as airborne."""

METRIC_UNITS: dict[str, str] = {
    "rms_position_error_m": "m",
    "max_position_error_m": "m",
    "rms_attitude_error_deg": "deg",
    "max_attitude_error_deg": "deg",
    "steady_state_position_error_m": "m",
    "window_rms_position_error_m": "m",
    "window_max_position_error_m": "m",
    "position_error_before_observer_m": "m",
    "max_lateral_deviation_m": "m",
    "max_deviation_m": "m",
    "recovery_time_s": "s",
    "n_unrecovered_events": "count",
    "control_effort": "1",
    "max_rotor_speed_rad_s": "rad/s",
    "command_rate_rms_rad_s2": "rad/s^2",
    "saturation_fraction": "1",
    "estimate_error_rms_n": "N",
    "estimate_weight_n": "N",
    "flight_time_s": "s",
    "crashed": "bool",
    "crash_time_s": "s",
    "crash_reason": "str",
}
"""Every metric key of :func:`compute_metrics` and its unit, in report order."""


@dataclass
class RunLog:
    """One flight sampled at the control rate (``N`` samples, after each control step).

    Attributes
    ----------
    t: (N,) s.
    x1, x2: (N, 6) true pose (m, rad) and its rates (m/s, rad/s).
    ref_pose, ref_vel: (N, 6) the reference at the same times.
    action: (N, 6) the policy's command (rad/s).
    rotor_speeds: (N, 6) actual rotor speeds, rad/s.
    saturated: (N,) bool, a rotor command at a limit or clipped by the env.
    force_world: (N, 3) true external force, N, world frame (``info["disturbance"]``).
    torque_body: (N, 3) true external torque, N m, body frame.
    estimate: (N, 6) the observer's total disturbance ``xhat3`` (m/s^2, rad/s^2), NaN where none.
    mass_nominal: kg; hover_speed: rad/s; omega_max: rad/s (the nominal airframe; NaN, unknown, unless given:
        a log carries no physical default).
    crashed, crash_time_s, crash_reason, error: how the run ended (``error`` is an exception text).
    """

    t: Array
    x1: Array
    x2: Array
    ref_pose: Array
    ref_vel: Array
    action: Array
    rotor_speeds: Array
    saturated: NDArray[np.bool_]
    force_world: Array
    torque_body: Array
    estimate: Array
    mass_nominal: float = math.nan
    hover_speed: float = math.nan
    omega_max: float = math.nan
    crashed: bool = False
    crash_time_s: float | None = None
    crash_reason: str | None = None
    error: str | None = None
    extra: dict[str, Array] = field(default_factory=dict)

    _ARRAYS = ("t", "x1", "x2", "ref_pose", "ref_vel", "action", "rotor_speeds", "saturated",
               "force_world", "torque_body", "estimate")  # fmt: skip

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def save(self, path: str | Path) -> None:
        """Write a compressed ``.npz``: arrays as float32 (time as float64), scalar metadata, ``None``
        stored as NaN / ''. Metrics are computed from the in-memory float64 log, not from the file."""
        data: dict[str, Any] = {  # float32 halves the files; time stays float64
            k: getattr(self, k) if k in ("t", "saturated") else np.asarray(getattr(self, k), dtype=np.float32)
            for k in self._ARRAYS
        }
        for f in fields(self):
            if f.name in self._ARRAYS or f.name == "extra":
                continue
            v = getattr(self, f.name)
            data[f.name] = np.asarray(np.nan if v is None and f.name == "crash_time_s" else ("" if v is None else v))
        for k, v in self.extra.items():
            data[f"extra_{k}"] = v
        np.savez_compressed(path, **data)

    @classmethod
    def load(cls, path: str | Path) -> RunLog:
        """Read a log written by :meth:`save`."""
        with np.load(path, allow_pickle=False) as z:
            kw: dict[str, Any] = {k: z[k].astype(float) for k in cls._ARRAYS}
            kw["saturated"] = kw["saturated"].astype(bool)
            for name in ("mass_nominal", "hover_speed", "omega_max"):
                kw[name] = float(z[name])
            kw["crashed"] = bool(z["crashed"])
            ct = float(z["crash_time_s"])
            kw["crash_time_s"] = None if math.isnan(ct) else ct
            for name in ("crash_reason", "error"):
                s = str(z[name])
                kw[name] = s or None
            kw["extra"] = {k[6:]: z[k] for k in z.files if k.startswith("extra_")}
        return cls(**kw)


def position_error(log: RunLog) -> Array:
    """``p_ref - p`` in m, shape (N, 3)."""
    return log.ref_pose[:, :3] - log.x1[:, :3]


def attitude_error(log: RunLog) -> Array:
    """``wrap(eta_ref - eta)`` in rad, shape (N, 3)."""
    return wrap_angle(log.ref_pose[:, 3:] - log.x1[:, 3:])


def state_error_norm(log: RunLog) -> Array:
    """Norm of the paper's full state error ``x~ = (x1d - x1, x2d - x2)`` (m, rad, per s), shape (N,)."""
    e1 = np.concatenate([position_error(log), attitude_error(log)], axis=1)
    e2 = log.ref_vel - log.x2
    return np.sqrt(np.sum(e1**2, axis=1) + np.sum(e2**2, axis=1))


def _rms(x: Array) -> float:
    return float(np.sqrt(np.mean(x**2))) if x.size else float("nan")


def _max(x: Array) -> float:
    return float(np.max(x)) if x.size else float("nan")


def estimated_force(log: RunLog) -> Array:
    """The observer's translational total disturbance as a force, ``m_nom xhat3[:3]`` in N (world), (N, 3)."""
    return log.mass_nominal * log.estimate[:, :3]


def true_total_force(log: RunLog, g: float = GRAVITY_M_S2) -> Array:
    """What ``m_nom xhat3[:3]`` should converge to: ``f_ext - m_nom g e3`` in N, shape (N, 3)."""
    out = np.array(log.force_world, dtype=float, copy=True)
    out[:, 2] -= log.mass_nominal * g
    return out


def event_metrics(
    log: RunLog, events_s: tuple[float, ...] | list[float], recovery_tol_m: float = 0.02, baseline_s: float = 1.0
) -> list[dict[str, Any]]:
    """Peak deviation and recovery after each disturbance onset (see the module docstring).

    Each onset's window runs to the next onset (or the end of the log). Onsets after the end
    of the log (a crash) are reported with ``None`` values. Returns one dict per onset with
    ``t_s``, ``peak_deviation_m``, ``peak_lateral_deviation_m``, ``recovery_time_s``, ``recovered``,
    ``mean_estimate_force_n`` / ``mean_true_force_n`` (3 values each, over the second half of the
    window, N) and ``mean_abs_estimate_force_n`` / ``mean_abs_true_force_n`` (the same, per-axis
    absolute values, with the nominal weight removed from z).
    """
    t = log.t
    e = position_error(log)
    times = sorted(float(v) for v in events_s)
    out: list[dict[str, Any]] = []
    has_est = bool(np.any(np.isfinite(log.estimate)))
    for i, t0 in enumerate(times):
        t1 = times[i + 1] if i + 1 < len(times) else math.inf
        rec: dict[str, Any] = {"t_s": t0, "peak_deviation_m": None, "peak_lateral_deviation_m": None,
                               "recovery_time_s": None, "recovered": False}  # fmt: skip
        win = (t >= t0) & (t < t1)
        if len(t) == 0 or t0 > t[-1] or not np.any(win):
            out.append(rec)
            continue
        pre = (t >= t0 - baseline_s) & (t < t0)
        e_pre = e[pre].mean(axis=0) if np.any(pre) else np.zeros(3)
        d_vec = e[win] - e_pre
        d = np.linalg.norm(d_vec, axis=1)
        rec["peak_deviation_m"] = float(d.max())
        rec["peak_lateral_deviation_m"] = float(np.linalg.norm(d_vec[:, :2], axis=1).max())
        outside = np.flatnonzero(d > recovery_tol_m)
        tw = t[win]
        if outside.size == 0:
            rec["recovery_time_s"], rec["recovered"] = 0.0, True
        elif outside[-1] + 1 < len(tw):
            rec["recovery_time_s"], rec["recovered"] = float(tw[outside[-1] + 1] - t0), True
        half = win & (t >= t0 + 0.5 * (min(t1, t[-1]) - t0))
        if not np.any(half):
            half = win
        f_true = true_total_force(log)[half]
        rec["mean_true_force_n"] = f_true.mean(axis=0).tolist()
        ext = np.abs(log.force_world[half])
        rec["mean_abs_true_force_n"] = ext.mean(axis=0).tolist()
        if has_est:
            f_est = estimated_force(log)[half]
            rec["mean_estimate_force_n"] = np.nanmean(f_est, axis=0).tolist()
            ext_est = f_est.copy()
            ext_est[:, 2] += log.mass_nominal * GRAVITY_M_S2
            rec["mean_abs_estimate_force_n"] = np.nanmean(np.abs(ext_est), axis=0).tolist()
        out.append(rec)
    return out


def compute_metrics(
    log: RunLog,
    events_s: tuple[float, ...] | list[float] = (),
    steady_window_s: float = 5.0,
    recovery_tol_m: float = 0.02,
    eval_window_s: tuple[float, float] | None = None,
    estimate_from_s: float = 0.0,
    estimate_settle_s: float = 1.0,
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Metrics of one run (see the module docstring) and the per-onset records of :func:`event_metrics`.

    Parameters
    ----------
    log:
        The flight.
    events_s:
        Disturbance onset times, s.
    steady_window_s:
        Length of the final window for ``steady_state_position_error_m``, s.
    recovery_tol_m:
        Half-width of the recovery band, m.
    eval_window_s:
        ``(t_start, t_end)`` in s for ``window_rms/max_position_error_m`` (e.g. the lemniscate
        part of the tracking case); ``None`` gives ``None`` for those keys.
    estimate_from_s, estimate_settle_s:
        The observer error is computed from ``estimate_from_s + estimate_settle_s`` on, s.
    """
    t = log.t
    n = len(log)
    e_p = np.linalg.norm(position_error(log), axis=1)
    e_a = np.degrees(np.linalg.norm(attitude_error(log), axis=1))
    m: dict[str, Any] = {}
    m["rms_position_error_m"] = _rms(e_p)
    m["max_position_error_m"] = _max(e_p)
    m["rms_attitude_error_deg"] = _rms(e_a)
    m["max_attitude_error_deg"] = _max(e_a)
    tail = t >= (t[-1] - steady_window_s) if n else np.zeros(0, bool)
    m["steady_state_position_error_m"] = _rms(e_p[tail])
    if eval_window_s is not None and n:
        w = (t >= eval_window_s[0]) & (t <= eval_window_s[1])
        m["window_rms_position_error_m"] = _rms(e_p[w]) if np.any(w) else None
        m["window_max_position_error_m"] = _max(e_p[w]) if np.any(w) else None
    else:
        m["window_rms_position_error_m"] = m["window_max_position_error_m"] = None

    m["position_error_before_observer_m"] = None
    if estimate_from_s > 0.0 and n:
        pre = (t >= estimate_from_s - 1.0) & (t < estimate_from_s)
        m["position_error_before_observer_m"] = float(np.mean(e_p[pre])) if np.any(pre) else None

    events = event_metrics(log, events_s, recovery_tol_m)
    seen = [ev for ev in events if ev["peak_deviation_m"] is not None]
    m["max_lateral_deviation_m"] = max((ev["peak_lateral_deviation_m"] for ev in seen), default=None)
    m["max_deviation_m"] = max((ev["peak_deviation_m"] for ev in seen), default=None)
    unrecovered = sum(1 for ev in events if not ev["recovered"])
    rec = [ev["recovery_time_s"] for ev in events if ev["recovery_time_s"] is not None]
    m["recovery_time_s"] = max(rec) if rec and unrecovered == 0 else None
    m["n_unrecovered_events"] = unrecovered

    if n:
        dev = (log.rotor_speeds - log.hover_speed) / log.omega_max
        m["control_effort"] = float(np.mean(dev**2))
        m["max_rotor_speed_rad_s"] = float(np.max(log.rotor_speeds))
        rate = np.diff(log.action, axis=0) / np.diff(t)[:, None] if n > 1 else np.zeros((0, 6))
        m["command_rate_rms_rad_s2"] = _rms(rate) if rate.size else 0.0
        m["saturation_fraction"] = float(np.mean(log.saturated))
    else:
        m["control_effort"] = m["max_rotor_speed_rad_s"] = m["command_rate_rms_rad_s2"] = None
        m["saturation_fraction"] = None

    m["estimate_error_rms_n"] = m["estimate_weight_n"] = None
    # the ground's contact force is not an external force of the protocol: score the observer from lift-off
    up = np.flatnonzero(log.x1[:, 2] > LIFTOFF_Z_M) if n else np.zeros(0, int)
    airborne_s = float(t[up[0]]) if up.size else math.inf
    valid = np.all(np.isfinite(log.estimate[:, :3]), axis=1) & (
        t >= max(estimate_from_s, airborne_s if n and log.x1[0, 2] <= LIFTOFF_Z_M else 0.0) + estimate_settle_s
    )
    if np.any(valid):
        err = np.linalg.norm(estimated_force(log)[valid] - true_total_force(log)[valid], axis=1)
        m["estimate_error_rms_n"] = _rms(err)
        calm = valid & (np.linalg.norm(log.force_world, axis=1) < 1e-9)
        if np.any(calm):
            m["estimate_weight_n"] = float(np.mean(estimated_force(log)[calm, 2]))

    m["flight_time_s"] = float(t[-1]) if n else 0.0
    m["crashed"] = bool(log.crashed)
    m["crash_time_s"] = log.crash_time_s
    m["crash_reason"] = log.crash_reason
    return {k: m[k] for k in METRIC_UNITS}, events


def clean_for_json(value: Any) -> Any:
    """Turn NaN / inf into ``None`` and numpy scalars into Python ones, recursively."""
    if isinstance(value, dict):
        return {k: clean_for_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [clean_for_json(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
