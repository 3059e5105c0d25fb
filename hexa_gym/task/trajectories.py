"""Reference trajectories: any object with ``sample(t) -> Reference``.

A :class:`Reference` holds the desired pose, velocity and acceleration, each of shape (6,) in the
order (x, y, z, phi, theta, psi) and their derivatives (m, rad and per second). The env samples the
task's trajectory at every control step and puts the result in the observation.

Batched sampling, for the vector engine's N vehicles:

- every trajectory here has ``sample_many(t)``: the references at an array of n times as one (n, 18) array
  (pose, velocity, acceleration side by side), equal to stacking ``sample(t_k)`` (to an ulp, see the tests);
- :class:`TrajectoryBatch` holds one task per vehicle and samples all of them at their own times in one
  array call per kind of trajectory (:class:`Hover`, :class:`SetPoint`, :class:`Lemniscate`), from parameter
  rows it keeps up to date as tasks change; any other task (a user's, a :class:`Piecewise`) is sampled by its
  own ``sample(t)``, one vehicle at a time.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexa_gym.model.kinematics import wrap_angle
from hexa_gym.model.params import HexarotorParams
from hexa_gym.task import feasibility
from hexa_gym.task.feasibility import Feasibility
from hexa_gym.validation import (
    positive,
    real,
    real_array,
    reference_vector,  # re-exported: it used to live here
)

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Reference:
    """Desired pose (m, rad), velocity (m/s, rad/s), acceleration (m/s^2, rad/s^2), shape (6,) each."""

    pose: Array
    velocity: Array = field(default_factory=lambda: np.zeros(6))
    acceleration: Array = field(default_factory=lambda: np.zeros(6))


@runtime_checkable
class Trajectory(Protocol):
    """Anything that gives a :class:`Reference` at time ``t`` (s)."""

    def sample(self, t: float) -> Reference: ...


def sample_reference(task: Trajectory, t: float) -> Reference:
    """``task.sample(t)``, checked with :func:`hexa_gym.validation.reference_vector` (errors name the task)."""
    ref = task.sample(t)
    reference_vector(ref, t)
    return ref


def _pose6(pose: ArrayLike, name: str = "pose") -> Array:
    try:
        arr: Array | None = real_array(name, pose).reshape(-1)  # TypeError for non-numbers
    except ValueError:  # ragged, NaN or inf
        arr = None
    if arr is not None and arr.shape == (3,):
        arr = np.concatenate([arr, np.zeros(3)])
    if arr is None or arr.shape != (6,):
        raise ValueError(
            f"{name} must be 3 finite numbers (x, y, z in m) or 6 (plus phi, theta, psi in rad), got {pose!r}"
        )
    return arr


class Hover:
    """Hold one pose forever: zero velocity and acceleration.

    Parameters
    ----------
    pose:
        (x, y, z) in m, or (x, y, z, phi, theta, psi) with angles in rad.
    """

    def __init__(self, pose: ArrayLike = (0.0, 0.0, 1.0)) -> None:
        self.pose = _pose6(pose)
        self._reference = Reference(self.pose.copy(), np.zeros(6), np.zeros(6))

    def sample(self, t: float) -> Reference:
        return self._reference

    def batch_parameters(self) -> Array:
        """The row of :meth:`sample_rows`: the pose (6,)."""
        return self.pose.copy()

    @staticmethod
    def sample_rows(params: Array, t: Array) -> Array:
        """References (n, 18) of hovers with parameter rows ``params`` (n, 6) at times ``t`` (n,) in s."""
        out = np.zeros((len(t), 18))
        out[:, :6] = params
        return out

    def sample_many(self, t: ArrayLike) -> Array:
        """References at the times ``t`` (n,) in s, (n, 18): pose, velocity, acceleration of ``sample``."""
        return _sample_many(self, t)

    def __repr__(self) -> str:
        return f"Hover(pose={self.pose.tolist()})"


# ----------------------------------------------------------------------------- helpers
def minimum_jerk(tau: float) -> tuple[float, float, float]:
    """Minimum-jerk blend ``s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5`` and its first two derivatives.

    ``tau`` is clipped to [0, 1]; the derivatives are with respect to ``tau``. ``s`` goes from 0 to 1
    with zero velocity and acceleration at both ends.
    """
    if tau <= 0.0:
        return 0.0, 0.0, 0.0
    if tau >= 1.0:
        return 1.0, 0.0, 0.0
    t2 = tau * tau
    t3 = t2 * tau
    return (
        t3 * (10.0 - 15.0 * tau + 6.0 * t2),
        30.0 * t2 * (1.0 - 2.0 * tau + t2),
        60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2),
    )


def minimum_jerk_array(tau: ArrayLike) -> tuple[Array, Array, Array]:
    """:func:`minimum_jerk` at each entry of the array ``tau``: three arrays of its shape (the same numbers)."""
    x = np.asarray(tau, dtype=np.float64)
    inside = (x > 0.0) & (x < 1.0)
    u = np.where(inside, x, 0.0)
    t2 = u * u
    t3 = t2 * u
    s = np.where(inside, t3 * (10.0 - 15.0 * u + 6.0 * t2), np.where(x >= 1.0, 1.0, 0.0))
    ds = np.where(inside, 30.0 * t2 * (1.0 - 2.0 * u + t2), 0.0)
    dds = np.where(inside, 60.0 * u * (1.0 - 3.0 * u + 2.0 * t2), 0.0)
    return s, ds, dds


def _times(t: ArrayLike) -> Array:
    """``t`` as a 1-D float64 array of finite times in s (``ValueError`` otherwise)."""
    arr = np.asarray(t, dtype=np.float64).reshape(-1)
    if not np.isfinite(arr).all():
        raise ValueError(f"times must be finite numbers (s), got {t!r:.200}")
    return arr


def _sample_many(traj: Any, t: ArrayLike) -> Array:
    """``traj.sample_rows`` on ``traj``'s own parameter row at each of the times ``t``: (n, 18)."""
    times = _times(t)
    return type(traj).sample_rows(traj.batch_parameters()[None, :], times)


def _angle_delta(goal: Array, start: Array) -> Array:
    """``goal - start`` with the angle entries (3:) taken the short way round."""
    d = goal - start
    d[3:] = wrap_angle(d[3:])
    return d


def _check_time(name: str, value: float, allow_zero: bool = True) -> float:
    if not allow_zero:
        return positive(name, value, "s")
    v = real(name, value, "a finite number >= 0 s")
    if v < 0.0:
        raise ValueError(f"{name} must be a finite number >= 0 s, got {value!r}")
    return v


# ----------------------------------------------------------------------------- set points
class SetPoint:
    """Go to ``pose`` and hold it, optionally along a minimum-jerk path from ``start``.

    Parameters
    ----------
    pose:
        Goal (x, y, z) in m or (x, y, z, phi, theta, psi) with angles in rad.
    start:
        Where the transition begins (same forms). ``None``: no transition, the goal from t = 0.
    duration:
        Length of the transition in s (0: a step at ``t0``).
    t0:
        When the transition starts, s; before it the reference is ``start``.

    The angles are blended the short way round. Velocity and acceleration are the analytic
    derivatives of the blend (zero at both ends), so references are never steps when
    ``duration > 0``.
    """

    def __init__(self, pose: ArrayLike, start: ArrayLike | None = None, duration: float = 0.0, t0: float = 0.0) -> None:
        self.pose = _pose6(pose)
        self.start = None if start is None else _pose6(start, "start")
        self.duration = _check_time("duration", duration)
        self.t0 = _check_time("t0", t0)
        self._goal_ref = Reference(self.pose.copy(), np.zeros(6), np.zeros(6))
        if self.start is not None:
            self._start_ref = Reference(self.start.copy(), np.zeros(6), np.zeros(6))
            self._delta = _angle_delta(self.pose, self.start)

    @property
    def end_time(self) -> float:
        """Time in s after which the reference is the goal."""
        return self.t0 + self.duration if self.start is not None else 0.0

    def sample(self, t: float) -> Reference:
        if self.start is None or t >= self.t0 + self.duration:
            return self._goal_ref
        if t < self.t0:
            return self._start_ref
        s, ds, dds = minimum_jerk((t - self.t0) / self.duration)
        T = self.duration
        return Reference(self.start + s * self._delta, (ds / T) * self._delta, (dds / T**2) * self._delta)

    def batch_parameters(self) -> Array:
        """The row of :meth:`sample_rows` (21,): goal (6), start (6), the blend's delta (6), duration s, t0 s and
        1.0 if there is a transition (0.0: the goal from t = 0; start and delta are then zeros)."""
        if self.start is None:
            return np.concatenate([self.pose, np.zeros(12), [self.duration, self.t0, 0.0]])
        return np.concatenate([self.pose, self.start, self._delta, [self.duration, self.t0, 1.0]])

    @staticmethod
    def sample_rows(params: Array, t: Array) -> Array:
        """References (n, 18) of set points with parameter rows ``params`` (n, 21) at times ``t`` (n,) in s:
        :meth:`sample`'s three cases as masks."""
        goal, start, delta = params[:, 0:6], params[:, 6:12], params[:, 12:18]
        T, t0, moving = params[:, 18], params[:, 19], params[:, 20] > 0.5
        at_goal = ~moving | (t >= t0 + T)
        before = ~at_goal & (t < t0)
        blend = ~at_goal & ~before
        safe_T = np.where(blend, T, 1.0)
        s, ds, dds = minimum_jerk_array(np.where(blend, (t - t0) / safe_T, 0.0))
        out = np.zeros((len(t), 18))
        out[:, :6] = np.where(at_goal[:, None], goal, np.where(before[:, None], start, start + s[:, None] * delta))
        b = blend[:, None]
        out[:, 6:12] = np.where(b, (ds / safe_T)[:, None] * delta, 0.0)
        out[:, 12:] = np.where(b, (dds / safe_T**2)[:, None] * delta, 0.0)
        return out

    def sample_many(self, t: ArrayLike) -> Array:
        """References at the times ``t`` (n,) in s, (n, 18): pose, velocity, acceleration of ``sample``."""
        return _sample_many(self, t)

    def __repr__(self) -> str:
        start = None if self.start is None else self.start.tolist()
        return f"SetPoint(pose={self.pose.tolist()}, start={start}, duration={self.duration}, t0={self.t0})"


class YawSetPoint(SetPoint):
    """A position set point with a yaw angle (the paper's SMC comparison: (0, 0, 2) m, 10 deg).

    Parameters
    ----------
    position:
        (x, y, z) in m.
    yaw:
        Desired yaw in rad (roll and pitch are zero). Use ``math.radians(10)`` for 10 deg.
    start, duration, t0:
        As for :class:`SetPoint`.
    """

    def __init__(
        self,
        position: ArrayLike = (0.0, 0.0, 2.0),
        yaw: float = np.radians(10.0),
        start: ArrayLike | None = None,
        duration: float = 0.0,
        t0: float = 0.0,
    ) -> None:
        pos = real_array("position", position, (3,))
        self.yaw = real("yaw", yaw, "a finite number (rad)")
        super().__init__(np.concatenate([pos, [0.0, 0.0, self.yaw]]), start, duration, t0)


# ----------------------------------------------------------------------------- lemniscate
def _lemniscate_shape(a: float | Array, theta: float | Array) -> tuple[tuple[Any, Any, Any], tuple[Any, Any, Any]]:
    """Eq. 40's (x, y) at angle ``theta`` (rad) for half-width ``a`` (m), each with its first two derivatives in
    theta: ``((x, x', x''), (y, y', y''))``; ``a`` and ``theta`` may be arrays of one shape (or broadcast)."""
    s, c = np.sin(theta), np.cos(theta)
    s2, c2 = np.sin(2.0 * theta), np.cos(2.0 * theta)
    D, dD, ddD = 1.0 + s * s, s2, 2.0 * c2
    out = []
    for N, dN, ddN in ((a * c, -a * s, -a * c), (0.5 * a * s2, a * c2, -2.0 * a * s2)):
        f = N / D
        df = (dN * D - N * dD) / D**2
        ddf = (ddN * D - N * ddD) / D**2 - 2.0 * dD * (dN * D - N * dD) / D**3
        out.append((f, df, ddf))
    return out[0], out[1]


def _ramp_in_array(t: Array, R: Array) -> tuple[Array, Array, Array]:
    """:meth:`Lemniscate._ramp_in` for arrays of local times ``t`` and ramps ``R`` (s)."""
    full = (R == 0.0) | (t >= R)
    safe_R = np.where(full, 1.0, R)
    tau = np.where(full, 0.0, t / safe_R)
    s, ds, _ = minimum_jerk_array(tau)
    integral = safe_R * tau**4 * (2.5 - 3.0 * tau + tau * tau)
    return (
        np.where(full, t - 0.5 * R, integral),
        np.where(full, 1.0, s),
        np.where(full, 0.0, ds / safe_R),
    )


def _lemniscate_warp(t: Array, T: Array, R: Array) -> tuple[Array, Array, Array]:
    """:meth:`Lemniscate._warp` for arrays: ``(g, g', g'')`` at local times ``t`` (s since t0), durations ``T``
    (s, inf: forever) and ramps ``R`` (s)."""
    started = t > 0.0
    cruise = started & (t <= T - R)
    ended = started & ~cruise & (t >= T)
    ramp_out = started & ~cruise & ~ended
    g_in, dg_in, ddg_in = _ramp_in_array(np.where(cruise, t, 0.0), R)
    g_out, dg_out, ddg_out = _ramp_in_array(np.where(ramp_out, T - t, 0.0), R)
    g_end = np.where(ended | ramp_out, T - R, 0.0)
    g = np.where(cruise, g_in, np.where(ended, g_end, np.where(ramp_out, g_end - g_out, 0.0)))
    dg = np.where(cruise, dg_in, np.where(ramp_out, dg_out, 0.0))
    ddg = np.where(cruise, ddg_in, np.where(ramp_out, -ddg_out, 0.0))
    return g, dg, ddg


class Lemniscate:
    """The lemniscate of eq. 40 with analytic derivatives, a smooth start/stop and a feasibility check.

    .. math::  x = \\frac{a \\cos\\theta}{1 + \\sin^2\\theta}, \\quad
               y = \\frac{a \\sin\\theta \\cos\\theta}{1 + \\sin^2\\theta}, \\quad
               z = b\\, t, \\qquad \\theta = 2 \\pi f_t t

    offset by ``origin``. Eq. 40 starts at ``origin + (a, 0, 0)`` (docs/paper-notes.md#e8; the paper's text says
    (0, 1.4, 1)). The attitude reference is level with yaw ``yaw``.

    Parameters
    ----------
    a:
        Half-width in m (paper: 1.4).
    b:
        Climb rate in m/s (paper: 0.2).
    f_t:
        Frequency in Hz (paper: 0.5, which is not flyable: docs/paper-notes.md#e8; about 0.08 Hz is).
    origin:
        (x, y, z) offset in m added to eq. 40.
    t0:
        Start time in s: before it the reference holds the start point.
    duration:
        Length of the flight in s (``None``: forever). After it the reference holds the end point.
    ramp:
        Seconds over which the path speed ramps smoothly from 0 to its full value (and back to 0
        at the end when ``duration`` is set); 0 follows eq. 40 exactly, with a velocity step at
        the start. The time warp ``t -> g(t)`` has ``g' = minimum-jerk(0 -> 1)``.
    yaw:
        Yaw reference in rad.
    """

    def __init__(
        self,
        a: float = 1.4,
        b: float = 0.2,
        f_t: float = 0.5,
        origin: ArrayLike = (0.0, 0.0, 0.0),
        t0: float = 0.0,
        duration: float | None = None,
        ramp: float = 0.0,
        yaw: float = 0.0,
    ) -> None:
        self.a, self.f_t = positive("a", a, "m"), positive("f_t", f_t, "Hz")
        self.b, self.yaw = real("b", b, "a finite number (m/s)"), real("yaw", yaw, "a finite number (rad)")
        self.origin = real_array("origin", origin, (3,))
        self.t0 = _check_time("t0", t0)
        self.ramp = _check_time("ramp", ramp)
        self.duration = None if duration is None else _check_time("duration", duration, allow_zero=False)
        if self.duration is not None and self.duration < 2.0 * self.ramp:
            raise ValueError(f"duration ({duration} s) must be at least twice the ramp ({ramp} s)")
        self.omega = 2.0 * np.pi * self.f_t

    # time warp g(t) with g' ramping 0 -> 1 (and 1 -> 0 before the end)
    def _ramp_in(self, t: float) -> tuple[float, float, float]:
        R = self.ramp
        if R == 0.0 or t >= R:
            return t - 0.5 * R, 1.0, 0.0
        tau = t / R
        s, ds, _ = minimum_jerk(tau)
        integral = R * tau**4 * (2.5 - 3.0 * tau + tau * tau)
        return integral, s, ds / R

    def _warp(self, t: float) -> tuple[float, float, float]:
        """``(g, g', g'')`` at local time ``t`` (s since ``t0``)."""
        if t <= 0.0:
            return 0.0, 0.0, 0.0
        T = self.duration
        if T is None or t <= T - self.ramp:
            return self._ramp_in(t)
        g_end = T - self.ramp
        if t >= T:
            return g_end, 0.0, 0.0
        g, dg, ddg = self._ramp_in(T - t)
        return g_end - g, dg, -ddg

    def planar_shape(self, theta: float | Array) -> tuple[Array, Array, Array]:
        """Planar shape (x, y) of eq. 40 at angle ``theta`` and its first two derivatives in theta (m, m/rad, m/rad^2).

        ``theta`` (rad) may be an array of n angles: each result then has shape (2, n)."""
        (x, dx, ddx), (y, dy, ddy) = _lemniscate_shape(self.a, theta)
        return np.array([x, y]), np.array([dx, dy]), np.array([ddx, ddy])

    def sample(self, t: float) -> Reference:
        g, dg, ddg = self._warp(float(t) - self.t0)
        w = self.omega
        q, dq, ddq = self.planar_shape(w * g)
        pose = np.zeros(6)
        vel = np.zeros(6)
        acc = np.zeros(6)
        pose[:2] = self.origin[:2] + q
        pose[2] = self.origin[2] + self.b * g
        pose[5] = self.yaw
        vel[:2] = dq * w * dg
        vel[2] = self.b * dg
        acc[:2] = ddq * (w * dg) ** 2 + dq * w * ddg
        acc[2] = self.b * ddg
        return Reference(pose, vel, acc)

    def batch_parameters(self) -> Array:
        """The row of :meth:`sample_rows` (10,): a m, b m/s, omega rad/s, origin (3) m, t0 s, duration s (inf:
        forever), ramp s, yaw rad."""
        T = math.inf if self.duration is None else self.duration
        return np.array([self.a, self.b, self.omega, *self.origin, self.t0, T, self.ramp, self.yaw])

    @staticmethod
    def sample_rows(params: Array, t: Array) -> Array:
        """References (n, 18) of lemniscates with parameter rows ``params`` (n, 10) at times ``t`` (n,) in s:
        :meth:`sample` with the time warp's cases as masks."""
        a, b, w = params[:, 0], params[:, 1], params[:, 2]
        origin, t0, T, R, yaw = params[:, 3:6], params[:, 6], params[:, 7], params[:, 8], params[:, 9]
        g, dg, ddg = _lemniscate_warp(t - t0, T, R)
        (x, dx, ddx), (y, dy, ddy) = _lemniscate_shape(a, w * g)
        out = np.zeros((len(t), 18))
        out[:, 0] = origin[:, 0] + x
        out[:, 1] = origin[:, 1] + y
        out[:, 2] = origin[:, 2] + b * g
        out[:, 5] = yaw
        out[:, 6] = dx * w * dg
        out[:, 7] = dy * w * dg
        out[:, 8] = b * dg
        wdg2 = (w * dg) ** 2
        out[:, 12] = ddx * wdg2 + dx * w * ddg
        out[:, 13] = ddy * wdg2 + dy * w * ddg
        out[:, 14] = b * ddg
        return out

    def sample_many(self, t: ArrayLike) -> Array:
        """References at the times ``t`` (n,) in s, (n, 18): pose, velocity, acceleration of ``sample``."""
        return _sample_many(self, t)

    @property
    def start_pose(self) -> Array:
        """Pose at the start, shape (6,): ``origin + (a, 0, 0)``, level, yaw ``yaw``."""
        return self.sample(self.t0).pose

    @property
    def end_time(self) -> float | None:
        return None if self.duration is None else self.t0 + self.duration

    # The feasibility analysis lives in hexa_gym.task.feasibility; these methods are its short names.
    def max_speed(self, n: int = 4096) -> float:
        """Largest speed in m/s at full path speed: :func:`hexa_gym.task.feasibility.max_speed`."""
        return feasibility.max_speed(self, n)

    def max_acceleration(self, n: int = 4096) -> float:
        """Largest horizontal acceleration in m/s^2 at full path speed: :func:`hexa_gym.task.feasibility.max_acceleration`."""
        return feasibility.max_acceleration(self, n)

    def feasibility(self, params: HexarotorParams | None = None) -> Feasibility:
        """Peak acceleration against the airframe's authority: :func:`hexa_gym.task.feasibility.lemniscate_feasibility`."""
        return feasibility.lemniscate_feasibility(self, params)

    def check_feasible(self, params: HexarotorParams | None = None) -> None:
        """``ValueError`` if the airframe cannot fly it: :func:`hexa_gym.task.feasibility.check_lemniscate_feasible`."""
        feasibility.check_lemniscate_feasible(self, params)

    def __repr__(self) -> str:
        return (
            f"Lemniscate(a={self.a}, b={self.b}, f_t={self.f_t}, origin={self.origin.tolist()}, t0={self.t0}, "
            f"duration={self.duration}, ramp={self.ramp})"
        )


# ----------------------------------------------------------------------------- composite
class Piecewise:
    """Play trajectories one after another: ``segments = [(t_start, trajectory), ...]``.

    Each trajectory is sampled with the *global* time, so build segments with their own ``t0``
    (as :class:`hexa_gym.evaluation.flight.PaperFlight` does). The segment with the largest ``t_start <= t`` is used.
    """

    def __init__(self, segments: list[tuple[float, Trajectory]], total_duration: float | None = None) -> None:
        self.total_duration = total_duration
        """Suggested episode length in s (``None``: open-ended)."""
        if not segments:
            raise ValueError("Piecewise needs at least one (t_start, trajectory) segment")
        starts = [float(s) for s, _ in segments]
        if starts[0] != 0.0 or any(b <= a for a, b in zip(starts, starts[1:])):
            raise ValueError(f"segment start times must begin at 0 and increase, got {starts}")
        for _, traj in segments:
            if not isinstance(traj, Trajectory):
                raise TypeError(f"every segment needs a sample(t) method, got {type(traj).__name__}")
        self.starts = np.array(starts)
        self.segments = [traj for _, traj in segments]

    def sample(self, t: float) -> Reference:
        i = int(np.searchsorted(self.starts, t, side="right")) - 1
        return self.segments[max(i, 0)].sample(t)

    def sample_many(self, t: ArrayLike) -> Array:
        """References at the times ``t`` (n,) in s, (n, 18): each segment samples its own times in one call
        (its ``sample_many`` if it has one, else its ``sample`` time by time)."""
        times = _times(t)
        seg = np.maximum(np.searchsorted(self.starts, times, side="right") - 1, 0)
        out = np.zeros((len(times), 18))
        for k in np.unique(seg).tolist():
            rows = np.flatnonzero(seg == k)
            out[rows] = sample_times(self.segments[k], times[rows])
        return out

    def __repr__(self) -> str:
        return f"Piecewise({list(zip(self.starts.tolist(), self.segments))})"


# ----------------------------------------------------------------------------- batches
def sample_times(task: Trajectory, t: ArrayLike) -> Array:
    """``task``'s references at the times ``t`` (n,) in s as (n, 18): its ``sample_many`` if it has one, else
    :func:`sample_reference` time by time (checked: errors name the task)."""
    times = _times(t)
    many = getattr(task, "sample_many", None)
    if callable(many):
        return np.asarray(many(times), dtype=np.float64).reshape(len(times), 18)
    return np.array([reference_vector(task.sample(float(tk)), float(tk)) for tk in times.tolist()]).reshape(-1, 18)


def _kernel_class(task: Any) -> type | None:
    """The class whose ``sample_rows`` computes ``task.sample`` (the built-in kinds; ``None`` for any other task,
    a subclass that overrides ``sample`` included)."""
    for kind in (Hover, SetPoint, Lemniscate):
        if isinstance(task, kind) and type(task).sample is kind.sample:
            return kind
    return None


class TrajectoryBatch:
    """N tasks (one per vehicle) sampled together: one array call per kind of trajectory.

    Parameters
    ----------
    tasks:
        One :class:`Trajectory` per vehicle.

    :meth:`sample` gives every vehicle's reference at its own time. The built-in kinds (:class:`Hover`,
    :class:`SetPoint` and its subclass :class:`YawSetPoint`, :class:`Lemniscate`) are sampled from parameter
    rows kept here (``sample_rows``), which :meth:`set` updates when a vehicle gets a new task; any other task is
    sampled by its own ``sample(t)``. :attr:`tasks` lists the tasks (keep it in step through :meth:`set`).
    """

    KINDS: tuple[type, ...] = (Hover, SetPoint, Lemniscate)

    def __init__(self, tasks: Sequence[Trajectory]) -> None:
        self.tasks: list[Trajectory] = list(tasks)
        n = len(self.tasks)
        self._kind = np.full(n, -1, dtype=np.int64)  # index into KINDS; -1: the task's own sample
        self._rows = [np.zeros((n, len(k.batch_parameters(_EXAMPLES[k])))) for k in self.KINDS]
        for i, task in enumerate(self.tasks):
            self.set(i, task)

    def __len__(self) -> int:
        return len(self.tasks)

    def set(self, i: int, task: Trajectory) -> None:
        """Vehicle ``i`` flies ``task`` from now on."""
        self.tasks[i] = task
        kind = _kernel_class(task)
        if kind is None:
            self._kind[i] = -1
            return
        k = self.KINDS.index(kind)
        self._kind[i] = k
        self._rows[k][i] = task.batch_parameters()  # type: ignore[attr-defined]

    def sample(self, t: ArrayLike, ids: ArrayLike | None = None) -> Array:
        """References (m, 18) of the vehicles ``ids`` (default: all N) at their times ``t`` (m,) in s."""
        times = _times(t)
        rows = np.arange(len(self.tasks)) if ids is None else np.asarray(ids, dtype=np.intp).reshape(-1)
        if times.shape != rows.shape:
            raise ValueError(f"t must hold one time per vehicle sampled ({len(rows)}), got {times.shape}")
        out = np.empty((len(rows), 18))
        kinds = self._kind[rows]
        for k in np.unique(kinds).tolist():
            sel = np.flatnonzero(kinds == k)
            if k >= 0:
                out[sel] = self.KINDS[k].sample_rows(self._rows[k][rows[sel]], times[sel])
                continue
            for j in sel.tolist():  # a task of another kind: its own sample, one vehicle at a time
                i, tj = int(rows[j]), float(times[j])
                out[j] = reference_vector(self.tasks[i].sample(tj), tj)
        return out


_EXAMPLES: dict[type, Any] = {Hover: Hover(), SetPoint: SetPoint((0.0, 0.0, 1.0)), Lemniscate: Lemniscate()}
"""One task of each batched kind (to size the parameter rows)."""
