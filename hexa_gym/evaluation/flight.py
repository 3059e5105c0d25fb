"""The paper's tracking flight (section 5.1) and how fast it may be flown.

:class:`PaperFlight` takes off, goes to the start of the lemniscate (eq. 40), flies it and hovers.
The printed ``f_t = 0.5`` Hz asks for 41 m/s^2 sideways, far beyond the airframe
(docs/paper-notes.md#e8): :func:`flyable_frequency` picks the fastest ``f_t`` the
feasibility check (:mod:`hexa_gym.task.feasibility`) accepts with a margin, and the stress case keeps
the paper's :data:`STRESS_F_T_HZ`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from hexa_gym.model.params import GROUND_CLEARANCE, HexarotorParams
from hexa_gym.task.trajectories import Hover, Lemniscate, Piecewise, SetPoint
from hexa_gym.validation import check_nonnegative, integer, positive, real, real_array

FEASIBILITY_MARGIN = 0.6
"""Fraction of the weakest-direction lateral authority a flyable lemniscate may use (the rest is
left to feedback); with it the feasibility check picks f_t = 0.08 Hz (peak 1.06 m/s^2)."""
STRESS_F_T_HZ = 0.5
"""The paper's f_t (eq. 40), kept as a stress case (docs/paper-notes.md#e8)."""
MAX_LOOPS = 10**6
"""Largest number of lemniscate periods :class:`PaperFlight` accepts."""


def flyable_frequency(params: HexarotorParams | None = None, margin: float = FEASIBILITY_MARGIN) -> float:
    """Largest f_t on a 0.01 Hz grid whose lemniscate (a = 1.4 m) is feasible with ``margin``.

    Uses :meth:`Lemniscate.feasibility <hexa_gym.task.trajectories.Lemniscate.feasibility>`
    (docs/paper-notes.md#e8): the peak horizontal acceleration must stay below ``margin`` times the
    weakest-direction authority (1.8 m/s^2 for the default airframe).
    """
    best = 0.01
    for f in np.arange(0.01, 0.51, 0.01):
        feas = Lemniscate(f_t=float(f)).feasibility(params)
        if feas.max_acceleration <= margin * feas.weakest_limit:
            best = round(float(f), 2)
    return best


class PaperFlight(Piecewise):
    """The paper's tracking case (section 5.1): take off, go to the start, fly eq. 40, hover.

    1. Take off from ``(x0, y0, ground_z)`` to ``takeoff_height`` (minimum jerk, ``takeoff_s``);
       ``ground_z`` = :data:`hexa_gym.model.params.GROUND_CLEARANCE` (0.1 m) is where the env rests the centre
       of mass on the ground.
    2. Go to the lemniscate's start ``(x0 + a, y0, takeoff_height)`` (minimum jerk, ``goto_s``).
    3. Fly ``loops`` periods of the lemniscate (duration ``loops / f_t + ramp_s``), with smooth
       ``ramp_s`` start and stop, climbing at ``b`` m/s.
    4. Hover at its end point (``hover_s``, then forever).

    Lengths in m, times in s, ``f_t`` in Hz. The default f_t = 0.08 Hz is flyable (peak 1.06 m/s^2;
    docs/paper-notes.md#e8); pass ``f_t=0.5`` for the paper's stress case. :attr:`total_duration`
    gives the flight length in s; the segments are a :class:`~hexa_gym.task.trajectories.Piecewise`'s.
    """

    def __init__(
        self,
        a: float = 1.4,
        b: float = 0.2,
        f_t: float = 0.08,
        loops: int = 1,
        origin_xy: ArrayLike = (0.0, 0.0),
        takeoff_height: float = 1.0,
        ground_z: float = GROUND_CLEARANCE,
        takeoff_s: float = 4.0,
        goto_s: float = 4.0,
        ramp_s: float = 2.0,
        hover_s: float = 5.0,
    ) -> None:
        self.a, self.b, self.f_t = a, b, positive("f_t", f_t, "Hz")
        self.loops = integer("loops", loops, 1, MAX_LOOPS)
        self.origin_xy = tuple(real_array("origin_xy", origin_xy, (2,)).tolist())
        self.ground_z = real("ground_z", ground_z, "a finite number (m)")
        self.takeoff_height = real("takeoff_height", takeoff_height, "a finite number (m)")
        self.takeoff_s, self.goto_s = positive("takeoff_s", takeoff_s, "s"), positive("goto_s", goto_s, "s")
        self.ramp_s, self.hover_s = check_nonnegative("ramp_s", ramp_s), check_nonnegative("hover_s", hover_s)
        x0, y0 = self.origin_xy
        ground = np.array([x0, y0, self.ground_z, 0.0, 0.0, 0.0])
        up = np.array([x0, y0, self.takeoff_height, 0.0, 0.0, 0.0])
        t1 = self.takeoff_s
        t2 = t1 + self.goto_s
        lem_T = self.loops / self.f_t + self.ramp_s
        lem = Lemniscate(a, b, self.f_t, origin=(x0, y0, self.takeoff_height), t0=t2, duration=lem_T, ramp=self.ramp_s)
        t3 = t2 + lem_T
        super().__init__(
            [
                (0.0, SetPoint(up, start=ground, duration=self.takeoff_s, t0=0.0)),
                (t1, SetPoint(lem.start_pose, start=up, duration=self.goto_s, t0=t1)),
                (t2, lem),
                (t3, Hover(lem.sample(t3).pose)),
            ],
            total_duration=t3 + self.hover_s,
        )

    @property
    def lemniscate(self) -> Lemniscate:
        """The eq. 40 segment."""
        return self.segments[2]

    def scaled(self, time_scale: float) -> PaperFlight:
        """The same flight ``1 / time_scale`` times faster, with the lemniscate ``time_scale ** 2`` times smaller.

        Every time (take-off, go-to, ramp, hover, the period ``1 / f_t``) is multiplied by
        ``time_scale``. A lemniscate flown faster on the same path would need ``1 / time_scale ** 2``
        times its peak acceleration ``~ a (2 pi f_t)^2``, which the airframe cannot give (E8), so its
        size ``a`` shrinks by ``time_scale ** 2`` (and its climb rate ``b`` by ``time_scale``): every
        acceleration of the loop and of the go-to stays as in the full flight. (Vertical take-offs
        keep their height; the rotors have ample vertical authority.)
        """
        k = float(time_scale)
        return PaperFlight(
            a=self.a * k**2,
            b=self.b * k,
            f_t=self.f_t / k,
            loops=self.loops,
            origin_xy=self.origin_xy,
            takeoff_height=self.takeoff_height,
            ground_z=self.ground_z,
            takeoff_s=self.takeoff_s * k,
            goto_s=self.goto_s * k,
            ramp_s=self.ramp_s * k,
            hover_s=self.hover_s * k,
        )
