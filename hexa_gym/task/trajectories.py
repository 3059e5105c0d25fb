"""Reference trajectories: any object with ``sample(t) -> Reference``.

A :class:`Reference` holds the desired pose, velocity and acceleration, each of shape (6,) in the
order (x, y, z, phi, theta, psi) and their derivatives (m, rad and per second). The env samples the
task's trajectory at every control step and puts the result in the observation.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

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
        s, c = np.sin(theta), np.cos(theta)
        s2, c2 = np.sin(2.0 * theta), np.cos(2.0 * theta)
        D, dD, ddD = 1.0 + s * s, s2, 2.0 * c2
        a = self.a
        out = []
        for N, dN, ddN in ((a * c, -a * s, -a * c), (0.5 * a * s2, a * c2, -2.0 * a * s2)):
            f = N / D
            df = (dN * D - N * dD) / D**2
            ddf = (ddN * D - N * ddD) / D**2 - 2.0 * dD * (dN * D - N * dD) / D**3
            out.append((f, df, ddf))
        (x, dx, ddx), (y, dy, ddy) = out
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

    def __repr__(self) -> str:
        return f"Piecewise({list(zip(self.starts.tolist(), self.segments))})"
