"""Metrics of hexa_gym.evaluation on synthetic logs with known answers (no engine)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hexa_gym.evaluation.metrics import METRIC_UNITS, RunLog, clean_for_json, compute_metrics, event_metrics
from hexa_gym.model.params import HexarotorParams

DT = 0.004  # s, 250 Hz
P = HexarotorParams()
AIRFRAME = {"mass_nominal": P.mass, "hover_speed": P.hover_speed, "omega_max": P.omega_max}


def make_log(duration: float = 20.0, offset=(0.0, 0.0, 0.0), **overrides) -> RunLog:
    """Hover at (1, 1, 2) with a constant position offset ``offset`` (m)."""
    t = np.arange(1, int(round(duration / DT)) + 1) * DT
    n = len(t)
    ref = np.tile([1.0, 1.0, 2.0, 0.0, 0.0, 0.0], (n, 1))
    x1 = ref.copy()
    x1[:, :3] -= np.asarray(offset)
    kw = dict(
        t=t, x1=x1, x2=np.zeros((n, 6)), ref_pose=ref, ref_vel=np.zeros((n, 6)),
        action=np.full((n, 6), P.hover_speed), rotor_speeds=np.full((n, 6), P.hover_speed), saturated=np.zeros(n, bool),
        force_world=np.zeros((n, 3)), torque_body=np.zeros((n, 3)), estimate=np.full((n, 6), np.nan),
        **AIRFRAME,
    )  # fmt: skip
    kw.update(overrides)
    return RunLog(**kw)


def test_constant_offset_gives_rms_and_steady_state():
    m, _ = compute_metrics(make_log(offset=(0.02, 0.0, 0.0)))
    np.testing.assert_allclose(m["rms_position_error_m"], 0.02, rtol=1e-12)
    np.testing.assert_allclose(m["max_position_error_m"], 0.02, rtol=1e-12)
    np.testing.assert_allclose(m["steady_state_position_error_m"], 0.02, rtol=1e-12)
    assert m["rms_attitude_error_deg"] == 0.0
    assert m["control_effort"] == 0.0 and m["saturation_fraction"] == 0.0
    assert m["crashed"] is False and m["crash_time_s"] is None
    assert list(m) == list(METRIC_UNITS)


def test_offset_3d_norm_and_attitude_in_degrees():
    log = make_log(offset=(0.03, 0.0, 0.04))
    log.x1[:, 5] = math.radians(10.0) + 2 * math.pi  # wrapped: a 10 deg yaw error, not 350
    m, _ = compute_metrics(log)
    np.testing.assert_allclose(m["rms_position_error_m"], 0.05, rtol=1e-12)
    np.testing.assert_allclose(m["max_attitude_error_deg"], 10.0, rtol=1e-9)


def test_steady_state_uses_last_five_seconds():
    log = make_log(duration=20.0)
    log.x1[log.t < 14.0, 0] += 0.5  # a big error that ends 6 s before the end
    m, _ = compute_metrics(log)
    assert m["steady_state_position_error_m"] == 0.0
    np.testing.assert_allclose(m["max_position_error_m"], 0.5)


def test_step_deviation_gives_known_recovery_time():
    log = make_log(duration=20.0, offset=(0.05, 0.0, 0.0))  # standing 5 cm offset: not a deviation
    hit = (log.t >= 10.0 - 1e-9) & (log.t < 12.5 - 1e-9)
    log.x1[hit, 1] -= 0.10  # 10 cm lateral step for 2.5 s after the onset at 10 s
    m, events = compute_metrics(log, events_s=(10.0,))
    np.testing.assert_allclose(events[0]["recovery_time_s"], 2.5, atol=DT)
    np.testing.assert_allclose(m["recovery_time_s"], 2.5, atol=DT)
    np.testing.assert_allclose(m["max_lateral_deviation_m"], 0.10, rtol=1e-9)
    assert m["n_unrecovered_events"] == 0


def test_exponential_decay_recovery_time():
    log = make_log(duration=20.0)
    tau, peak, t0 = 0.5, 0.2, 5.0
    after = log.t >= t0
    log.x1[after, 2] -= peak * np.exp(-(log.t[after] - t0) / tau)
    (ev,) = event_metrics(log, [t0], recovery_tol_m=0.02)
    np.testing.assert_allclose(ev["recovery_time_s"], tau * math.log(peak / 0.02), atol=2 * DT)
    np.testing.assert_allclose(ev["peak_deviation_m"], peak, rtol=1e-3)
    assert ev["peak_lateral_deviation_m"] == 0.0


def test_never_leaving_the_band_is_zero_and_never_returning_is_none():
    log = make_log(duration=10.0)
    log.x1[log.t >= 6.0, 0] += 0.3  # leaves at 6 s and never comes back
    events = event_metrics(log, [2.0, 5.0])
    assert events[0]["recovery_time_s"] == 0.0 and events[0]["recovered"]
    assert events[1]["recovery_time_s"] is None and not events[1]["recovered"]
    m, _ = compute_metrics(log, events_s=[2.0, 5.0])
    assert m["recovery_time_s"] is None and m["n_unrecovered_events"] == 1


def test_saturation_effort_and_crash():
    log = make_log(duration=4.0)
    log.saturated[: len(log) // 4] = True
    log.rotor_speeds[:] = P.hover_speed + 150.0
    log.crashed, log.crash_time_s, log.crash_reason = True, 4.0, "tilt"
    m, events = compute_metrics(log, events_s=[3.0, 6.0])
    np.testing.assert_allclose(m["saturation_fraction"], 0.25)
    np.testing.assert_allclose(m["control_effort"], (150.0 / P.omega_max) ** 2)
    assert m["crashed"] is True and m["crash_time_s"] == 4.0 and m["crash_reason"] == "tilt"
    assert events[1]["peak_deviation_m"] is None  # the crash came before this onset


def test_estimate_error_against_external_force_plus_weight():
    log = make_log(duration=10.0)
    n = len(log)
    log.force_world[log.t >= 5.0, 0] = 0.5
    est = np.zeros((n, 6))
    est[:, 2] = -9.81
    est[:, 0] = log.force_world[:, 0] / log.mass_nominal + 0.1 / log.mass_nominal  # 0.1 N too high in x
    log.estimate = est
    m, events = compute_metrics(log, events_s=[5.0])
    np.testing.assert_allclose(m["estimate_error_rms_n"], 0.1, rtol=1e-9)
    np.testing.assert_allclose(m["estimate_weight_n"], -9.81 * log.mass_nominal)
    np.testing.assert_allclose(events[0]["mean_abs_estimate_force_n"], [0.6, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(events[0]["mean_abs_true_force_n"], [0.5, 0.0, 0.0])


def test_window_metrics_and_json_cleaning():
    log = make_log(duration=10.0, offset=(0.01, 0.0, 0.0))
    log.x1[log.t > 8.0, 0] -= 0.09
    m, _ = compute_metrics(log, eval_window_s=(2.0, 8.0))
    np.testing.assert_allclose(m["window_max_position_error_m"], 0.01)
    assert clean_for_json({"a": [float("nan"), np.float64(1.5)], "b": float("inf")}) == {"a": [None, 1.5], "b": None}


def test_log_round_trip(tmp_path):
    log = make_log(duration=1.0, crashed=True, crash_time_s=1.0, crash_reason="tilt")
    path = tmp_path / "run.npz"
    log.save(path)
    back = RunLog.load(path)
    np.testing.assert_array_equal(back.x1, log.x1)
    assert back.crashed and back.crash_time_s == 1.0 and back.crash_reason == "tilt" and back.error is None
    assert back.saturated.dtype == bool


@pytest.mark.parametrize("n", [0, 1, 2])
def test_short_crashed_log_does_not_raise(n):
    # a flight that crashed after n control steps (0: before the first) flew n * DT seconds
    log = make_log(duration=0.012)
    short = RunLog(**{k: getattr(log, k)[:n] for k in RunLog._ARRAYS}, **AIRFRAME, crashed=True, crash_time_s=n * DT)
    m, _ = compute_metrics(short, events_s=[1.0])
    assert m["crashed"] and m["crash_time_s"] == n * DT
    np.testing.assert_allclose(m["flight_time_s"], n * DT, rtol=1e-12)
    assert list(m) == list(METRIC_UNITS)
    if n:  # hovering exactly on the reference: no error
        assert m["max_position_error_m"] == 0.0


def test_estimate_error_skips_the_time_on_the_ground():
    log = make_log(duration=6.0)
    n = len(log)
    on_ground = log.t < 2.0
    log.x1[on_ground, 2] = 0.1  # resting on the landing gear: the contact force cancels the weight
    est = np.zeros((n, 6))
    est[~on_ground, 2] = -9.81  # perfect once airborne, "wrong" (zero) on the ground
    log.estimate = est
    m, _ = compute_metrics(log, estimate_settle_s=0.5)
    np.testing.assert_allclose(m["estimate_error_rms_n"], 0.0, atol=1e-12)
