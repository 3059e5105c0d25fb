"""What a scenario is: a task, env options, a wrapper stack, seeds, what the metrics need, and a time scale.

A :class:`Scenario` is plain data at the paper's full length. :meth:`Scenario.scaled` gives a short
version of the same case for tests by one rule, applied to every time in it:

* the episode length, the disturbance onsets, the evaluation window, the steady-state window and
  the time the observer enters the feedback are multiplied by ``time_scale``;
* so is every time argument of every wrapper (:data:`TIME_ARGUMENTS`: ``start``, ``duration``,
  ``period``), given or left at its default: eq. 41's square waves switch ``1 / time_scale`` times as often;
* so are the task's transition times (a :class:`~hexa_gym.task.trajectories.SetPoint`'s ``t0`` and
  ``duration``; a :class:`~hexa_gym.task.trajectories.Hover` has none). A task of another type scales by
  its own ``scaled(time_scale)`` method: the only one is the tracking flight,
  :meth:`PaperFlight.scaled <hexa_gym.evaluation.flight.PaperFlight.scaled>`, whose lemniscate also
  shrinks by ``time_scale ** 2`` so that its peak acceleration stays what the airframe can fly.

A scenario runs on either engine: :meth:`Scenario.wrap` stacks its wrappers on a single env,
:meth:`Scenario.wrap_vector` their batched twins (:func:`vector_twin`, :mod:`hexa_gym.wrappers.vector`) on a
vector env, with the same arguments.

What does not scale: the airframe, the motors and the controllers keep their time constants, and
sensors their rates and delays. A short version is therefore a faster flight, not a similar one; it
exercises the same code, wrappers and metrics in a fraction of the time. :data:`QUICK_TIME_SCALE` is
the scale of ``--quick``.
"""

from __future__ import annotations

import inspect
import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import gymnasium as gym

from hexa_gym.task.trajectories import Hover, SetPoint, Trajectory

if TYPE_CHECKING:
    from hexa_gym.evaluation.claims import PaperClaim

QUICK_TIME_SCALE = 0.2
"""The time scale of the short test versions (``--quick``, ``get_scenario(name, quick=True)``)."""
TIME_ARGUMENTS = ("start", "duration", "period")
"""Names of the wrapper arguments that are times in s (scaled by :meth:`WrapperSpec.scaled`)."""


def _times(t_s: float, k: float) -> float:
    """``t_s * k`` to the nanosecond (so that 31 s x 0.2 reads 6.2 s, not 6.200000000000001)."""
    return round(float(t_s) * k, 9)


MIN_TIME_SCALE = 0.05
"""Smallest accepted time scale: the shortest scenario (20 s) still lasts 1 s and the closest events of the
wind-shear case (0.416 s apart) stay 5 control steps apart at 250 Hz. Below it the runs measure nothing."""


def check_time_scale(time_scale: Any) -> float:
    """``time_scale`` as a float in [:data:`MIN_TIME_SCALE`, 1]; ``TypeError`` for a non-number or a bool,
    ``ValueError`` otherwise."""
    if isinstance(time_scale, bool) or not isinstance(time_scale, numbers.Real):
        raise TypeError(
            f"time_scale must be a number in [{MIN_TIME_SCALE:g}, 1], got {time_scale!r} ({type(time_scale).__name__}); "
            f"for the short test version pass quick=True (time scale {QUICK_TIME_SCALE})"
        )
    k = float(time_scale)
    if not (math.isfinite(k) and MIN_TIME_SCALE <= k <= 1.0):
        raise ValueError(
            f"time_scale must be a number in [{MIN_TIME_SCALE:g}, 1] (1: full length; below {MIN_TIME_SCALE:g} the "
            f"runs are too short to measure), got {time_scale!r}"
        )
    return k


@dataclass(frozen=True)
class WrapperSpec:
    """One wrapper of a scenario's stack: ``factory(env, **kwargs)``, applied inside-out."""

    factory: Callable[..., gym.Env]
    kwargs: dict[str, Any] = field(default_factory=dict)

    @property
    def name(self) -> str:
        return getattr(self.factory, "__name__", str(self.factory))

    def describe(self) -> str:
        args = ", ".join(f"{k}={_fmt(v)}" for k, v in self.kwargs.items())
        return f"{self.name}({args})"

    @property
    def vector_factory(self) -> Callable[..., Any]:
        """The batched twin of :attr:`factory` (:func:`vector_twin`; ``ValueError`` if it has none)."""
        return vector_twin(self.factory)

    def scaled(self, time_scale: float) -> WrapperSpec:
        """The same wrapper with every :data:`TIME_ARGUMENTS` argument (given, or its default) times ``time_scale``."""
        k = check_time_scale(time_scale)
        if k == 1.0:
            return self
        kwargs = dict(self.kwargs)
        try:
            params = inspect.signature(self.factory).parameters
        except (TypeError, ValueError):  # no signature: only the given arguments
            params = {}
        for name in TIME_ARGUMENTS:
            if name in kwargs:
                kwargs[name] = _times(kwargs[name], k)
            elif name in params and isinstance(params[name].default, (int, float)):
                kwargs[name] = _times(params[name].default, k)
        return WrapperSpec(self.factory, kwargs)


def vector_twin(factory: Callable[..., Any]) -> Callable[..., Any]:
    """The batched twin in :mod:`hexa_gym.wrappers.vector` of the single-env wrapper ``factory`` (same arguments).

    A factory with a ``vector_twin`` attribute (a user's wrapper) names its own twin. ``ValueError`` naming the
    wrapper and the ones that have twins otherwise.
    """
    own = getattr(factory, "vector_twin", None)
    if own is not None:
        return own
    twins = _vector_twins()
    if factory in twins:
        return twins[factory]
    name = getattr(factory, "__name__", repr(factory))
    raise ValueError(
        f"wrapper {name} has no vector twin, so it cannot run on the vector engine; wrappers with one: "
        f"{', '.join(sorted(f.__name__ for f in twins))} (or give the factory a vector_twin attribute)"
    )


def _vector_twins() -> dict[Any, Callable[..., Any]]:
    from hexa_gym import wrappers as single
    from hexa_gym.wrappers import vector

    return {
        single.DrydenWind: vector.VectorDrydenWind,
        single.ModelMismatch: vector.VectorModelMismatch,
        single.MotorFault: vector.VectorMotorFault,
        single.ParameterRandomization: vector.VectorParameterRandomization,
        single.Payload: vector.VectorPayload,
        single.PayloadMass: vector.VectorPayloadMass,
        single.RandomWindAndPayload: vector.VectorRandomWindAndPayload,
        single.SensorNoise: vector.VectorSensorNoise,
        single.WindBlow: vector.VectorWindBlow,
        single.WindShear: vector.VectorWindShear,
        single.WrenchSchedule: vector.VectorWrenchSchedule,
    }


def scale_task(task: Trajectory, time_scale: float) -> Trajectory:
    """``task`` flown ``1 / time_scale`` times faster (see the module docstring); ``TypeError`` if it cannot be."""
    k = check_time_scale(time_scale)
    if k == 1.0 or type(task) is Hover:
        return task
    if type(task) is SetPoint:
        return SetPoint(task.pose, task.start, duration=task.duration * k, t0=task.t0 * k)
    scaled = getattr(task, "scaled", None)
    if scaled is None:
        raise TypeError(f"cannot time-scale a task of type {type(task).__name__}: give it a scaled(time_scale) method")
    return scaled(k)


@dataclass(frozen=True)
class Scenario:
    """A task, its env options, its wrappers and its seeds.

    Attributes
    ----------
    name, description:
        Identifier and one line for reports.
    task:
        A trajectory (``sample(t) -> Reference``).
    duration_s:
        Episode length, s.
    initial_state:
        The env's ``initial_state`` (default ``"ground"``).
    wrappers:
        Applied in order (the first is innermost).
    seeds:
        Seeds to run (deterministic scenarios need one).
    events_s:
        Disturbance onsets, s (for the deviation and recovery metrics).
    eval_window_s:
        ``(start, end)`` in s for the window metrics (the lemniscate of the tracking cases).
    observer_on_after_s:
        When an observer enters the feedback, s (the paper's payload case: 10 s).
    paper_setup, paper_result:
        The paper's text for the case (docs/paper-notes.md#case-studies), empty for the other cases.
    claims:
        The paper's numbers against which ours are judged in the report
        (:class:`~hexa_gym.evaluation.claims.PaperClaim`).
    sensing:
        Name of the :meth:`SensingModel.preset <hexa_gym.disturbances.sensing.SensingModel.preset>` the
        scenario's ``SensorNoise`` applies (``None``: perfect sensing, or the wrapper's defaults).
    paper_case:
        For a case that repeats a paper case under realistic sensing, the name of that case.
    steady_window_s:
        Length of the final window of the steady-state metric, s.
    time_scale:
        1 for the full-length case; the factor of :meth:`scaled` otherwise.
    """

    name: str
    description: str
    task: Trajectory
    duration_s: float
    initial_state: str | dict[str, Any] = "ground"
    wrappers: tuple[WrapperSpec, ...] = ()
    seeds: tuple[int, ...] = (0,)
    events_s: tuple[float, ...] = ()
    eval_window_s: tuple[float, float] | None = None
    observer_on_after_s: float = 0.0
    paper_setup: str = ""
    paper_result: str = ""
    claims: tuple[PaperClaim, ...] = ()
    sensing: str | None = None
    paper_case: str | None = None
    steady_window_s: float = 5.0
    time_scale: float = 1.0

    @property
    def group(self) -> str:
        """``"paper"`` (a case study of the paper, ideal sensing), ``"realistic"`` (one repeated with
        realistic sensing: :attr:`paper_case` is set) or ``"harder"`` (a case the paper never tried)."""
        if self.paper_case:
            return "realistic"
        return "paper" if self.paper_setup else "harder"

    def wrap(self, env: gym.Env) -> gym.Env:
        """Apply :attr:`wrappers` to ``env`` (innermost first)."""
        for spec in self.wrappers:
            env = spec.factory(env, **spec.kwargs)
        return env

    def wrap_vector(self, env: Any) -> Any:
        """Apply the batched twins of :attr:`wrappers` to the vector env ``env`` (innermost first), on every vehicle.

        ``ValueError`` naming the scenario and the wrapper if one has no twin (:func:`vector_twin`).
        """
        factories = self.vector_factories()
        for factory, spec in zip(factories, self.wrappers):
            env = factory(env, **spec.kwargs)
        return env

    def vector_factories(self) -> list[Callable[..., Any]]:
        """The batched twin of each wrapper; ``ValueError`` naming the scenario and the wrapper if one has none."""
        out = []
        for spec in self.wrappers:
            try:
                out.append(spec.vector_factory)
            except ValueError as exc:
                raise ValueError(f"scenario {self.name!r} cannot run on the vector engine: {exc}") from None
        return out

    def scaled(self, time_scale: float) -> Scenario:
        """The same case with every time multiplied by ``time_scale`` in [MIN_TIME_SCALE, 1] (the module docstring's rule)."""
        k = check_time_scale(time_scale)
        if k == 1.0:
            return self
        window = self.eval_window_s
        return replace(
            self,
            description=f"{self.description} (time scale {k:g}: every time x {k:g})",
            task=scale_task(self.task, k),
            duration_s=_times(self.duration_s, k),
            wrappers=tuple(w.scaled(k) for w in self.wrappers),
            events_s=tuple(_times(t, k) for t in self.events_s),
            eval_window_s=None if window is None else (_times(window[0], k), _times(window[1], k)),
            observer_on_after_s=_times(self.observer_on_after_s, k),
            steady_window_s=_times(self.steady_window_s, k),
            time_scale=self.time_scale * k,
        )

    def describe(self) -> dict[str, Any]:
        """JSON-friendly summary of the set-up."""
        return {
            "description": self.description,
            "duration_s": self.duration_s,
            "initial_state": self.initial_state if isinstance(self.initial_state, str) else "custom",
            "task": repr(self.task),
            "wrappers": [w.describe() for w in self.wrappers],
            "seeds": list(self.seeds),
            "events_s": [round(t, 3) for t in self.events_s],
            "eval_window_s": None if self.eval_window_s is None else list(self.eval_window_s),
            "observer_on_after_s": self.observer_on_after_s,
            "sensing": self.sensing,
        }


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, (tuple, list)):
        return "(" + ", ".join(_fmt(x) for x in v) + ")"
    return repr(v)
