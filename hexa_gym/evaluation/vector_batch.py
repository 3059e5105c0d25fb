"""Flying one batch of a vector-engine sweep: the runs of every policy at one control rate as one batch of vehicles.

:func:`run_batch` flies a list of :class:`~hexa_gym.evaluation.runner.Job` and returns, in its order,
``(entry, log, seconds)`` exactly as the PyBullet engine's :func:`~hexa_gym.evaluation.runner.execute` gives them
(the same :class:`~hexa_gym.evaluation.metrics.RunLog` fields, metrics and entry), so the report and the figures
work unchanged; :mod:`hexa_gym.evaluation.vector_sweep` runs the batches of a sweep. How a batch flies:

* **Batches.** The jobs whose policies share a control rate fly together in one
  :class:`~hexa_gym.vector.tasks.FixedTaskVectorEnv`: vehicle ``i`` is job ``i``, with its scenario's task, start
  and duration and its own seed (``reset(seed=[seed_0, ...])``: the env's and every wrapper's streams of
  vehicle ``i`` are those of a single env reset with ``seed_i``). A vehicle that ends (its duration, a crash, a
  divergence) is masked out: nothing of it is logged after its end; the batch stops when the last one ends.
  A wrapper layer whose vehicles have all ended is paused, a policy whose vehicles have all ended is no
  longer called (the Python cost of a step does not depend on the number of vehicles, but on the layers and
  the policy calls).
* **Wrappers.** Each scenario's wrappers become their batched twins
  (:meth:`Scenario.vector_factories <hexa_gym.evaluation.scenario.Scenario.vector_factories>`), each on the
  vehicles of the scenarios that have it (:class:`~hexa_gym.wrappers.vector.VectorSubset`); one wrapper with the
  same arguments serves every scenario that has it. A wrapper without a twin is a ``ValueError`` naming it,
  before anything runs.
* **Policies.** Vehicles of one policy that agree on what a policy factory reads of its env (the nominal
  params, the control rate, the sensing model of the chain's ``SensorNoise``) and on the time the scenario
  switches observers on share one batched policy (:meth:`PolicySpec.build_batch
  <hexa_gym.evaluation.registry.PolicySpec.build_batch>`), built on a single env of the first of their
  scenarios (what the PyBullet engine builds it on), so every policy gets the tuning it gets there; the
  classical policies of one name then fly as one policy holding each vehicle's gains
  (:meth:`ClassicalPolicy.stack <hexa_gym.controllers.base.ClassicalPolicy.stack>`): one ``predict`` per policy
  and step. Policies that take one observation are called per vehicle. The planning (layers and groups) is
  :mod:`hexa_gym.evaluation.vector_plan`.
* **Logs.** What is scored is the true state (the engine's own observation, inside every wrapper); the
  disturbance is the external wrench the wrappers set; the estimate and the policy's saturation flag are read
  per vehicle from the batched policy.

The two engines differ only where the documentation says (ground contact: PyBullet's solver against the
vector engine's rest rule, docs/environment.md); every case here takes off from the ground, so the metrics agree
to the size of that difference, which :func:`hexa_gym.evaluation.engines.engine_table` measures against a PyBullet sweep.

``seconds`` of a run is its batch's wall time shared by control steps (a batch flies its runs together).
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable
from typing import Any

import numpy as np

from hexa_gym.evaluation.metrics import RunLog
from hexa_gym.evaluation.policies import PHYSICS_HZ
from hexa_gym.evaluation.registry import PerVehiclePolicy
from hexa_gym.evaluation.runner import (
    Job,
    error_log,
    estimate_of,
    run_entry,
    stack_columns,
)
from hexa_gym.evaluation.scenario import Scenario
from hexa_gym.evaluation.vector_plan import (
    Group,
    Layer,
    build_group,
    merge_groups,
    plan_groups,
    plan_layers,
    regroup,
    stack_groups,
)
from hexa_gym.task.observation import POSITION, REF_POSE, REF_VEL, X1, X2
from hexa_gym.task.settings import episode_steps

DIVERGENCE_M = 5.0
"""A run whose position error exceeds this (m) is stopped and recorded as diverged (as on PyBullet)."""
CHUNK_STEPS = 512
"""Control steps logged into one block of arrays before it is split per vehicle (and progress is reported)."""


# ---------------------------------------------------------------------------------------------- per-vehicle reads
def _estimate_source(policy: Any) -> Any:
    """What :func:`~hexa_gym.evaluation.runner.estimate_of` finds (the policy or its ``base`` with a
    ``disturbance_estimate``), looked up on the class so that the property is not evaluated."""
    for p in (policy, getattr(policy, "base", None)):
        if p is not None and (hasattr(type(p), "disturbance_estimate") or "disturbance_estimate" in vars(p)):
            return p
    return None


def _estimates(policy: Any, n: int, src: Any) -> np.ndarray | None:
    """Each vehicle's total-disturbance estimate (n, 6) (m/s^2, rad/s^2) after the last ``predict``, or None;
    ``src``: the policy's :func:`_estimate_source`."""
    if isinstance(policy, PerVehiclePolicy):
        rows = []
        for p in policy.policies:
            one = estimate_of(p)
            rows.append(np.full(6, np.nan) if one is None else np.asarray(one.disturbance_estimate, dtype=float))
        return np.stack(rows)
    if src is None:
        return None
    batch = getattr(src, "_batch", None)  # a ClassicalPolicy's batch memory: its observer holds every vehicle
    observer = getattr(batch, "observer", None)
    if observer is not None:
        return observer.estimates[2].reshape(n, 6)
    est = np.asarray(src.disturbance_estimate, dtype=float)
    return est.reshape(n, 6) if est.size == 6 * n else None


def _policy_saturated(policy: Any, n: int) -> np.ndarray:
    """Whether each vehicle's policy could not give the wrench it asked for at the last step, (n,) bool."""
    if isinstance(policy, PerVehiclePolicy):
        return np.array([bool(getattr(p, "saturated", False)) for p in policy.policies])
    batch = getattr(policy, "_batch", None)  # a ClassicalPolicy: its ``saturated`` test, per row
    req, got = getattr(batch, "last_wrench", None), getattr(batch, "last_achieved", None)
    if req is not None and got is not None:
        req, got = np.asarray(req, dtype=float), np.asarray(got, dtype=float)
        return np.abs(req - got).max(axis=1) > 1e-9 * (1.0 + np.abs(req).max(axis=1))
    flag = np.asarray(getattr(policy, "saturated", False), dtype=bool)
    return flag.reshape(n) if flag.size == n else np.zeros(n, dtype=bool)


# ---------------------------------------------------------------------------------------------- flying a batch
def _rows(vehicles: list[int]) -> slice | np.ndarray:
    """A group's rows of the batch's arrays: a slice where they are consecutive (as :func:`run_batch` numbers
    them; a view instead of a gather at each of the group's reads and writes of a step), else their indices."""
    first, last = vehicles[0], vehicles[-1]
    return slice(first, last + 1) if vehicles == list(range(first, last + 1)) else np.array(vehicles)


def _truth_tap(env: Any) -> Any:
    """A vector wrapper right around the engine that keeps its own (noise-free) observation of the last step."""
    from gymnasium.vector import VectorWrapper

    class _VectorTruthTap(VectorWrapper):
        last_obs: np.ndarray

        def reset(self, **kwargs: Any) -> Any:
            obs, info = self.env.reset(**kwargs)
            self.last_obs = np.array(obs, dtype=float)
            return obs, info

        def step(self, actions: Any) -> Any:
            obs, reward, terminated, truncated, info = self.env.step(actions)
            self.last_obs = np.array(obs, dtype=float)
            return obs, reward, terminated, truncated, info

    return _VectorTruthTap(env)


_WIDTHS = {"t": (), "saturated": (), "force_world": (3,), "torque_body": (3,)}


class _Recorder:
    """Logs every vehicle's columns in blocks of :data:`CHUNK_STEPS` steps, then keeps each vehicle's rows."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.k = 0
        self.block = {
            key: np.zeros((CHUNK_STEPS, n) + _WIDTHS.get(key, (6,)), dtype=bool if key == "saturated" else float)
            for key in RunLog._ARRAYS
        }
        self.parts: list[dict[str, list[np.ndarray]]] = [{key: [] for key in RunLog._ARRAYS} for _ in range(n)]
        self.rows = np.zeros(n, dtype=np.int64)  # rows of the current block that belong to each vehicle
        self.start = 0  # first row of the block still open to each vehicle
        self.open = np.ones(n, dtype=bool)

    def row(self) -> dict[str, np.ndarray]:
        """The block's next row (one entry per vehicle) to fill."""
        return {key: b[self.k] for key, b in self.block.items()}

    def advance(self, logging: np.ndarray) -> None:
        """Close the row just filled; ``logging`` (n,) marks the vehicles it belongs to."""
        self.rows[logging] = self.k + 1
        self.k += 1
        if self.k == CHUNK_STEPS:
            self.flush()

    def flush(self) -> None:
        for i in np.flatnonzero(self.rows).tolist():
            m = int(self.rows[i])
            for key, b in self.block.items():
                self.parts[i][key].append(b[:m, i].copy())
        self.rows[:] = 0
        self.k = 0

    def columns(self, i: int) -> dict[str, np.ndarray]:
        """Vehicle ``i``'s stacked columns (after :meth:`flush`)."""
        parts = self.parts[i]
        if not parts["t"]:
            return stack_columns({key: [] for key in RunLog._ARRAYS})
        return {key: np.concatenate(v) for key, v in parts.items()}


def _fly_batch(jobs: list[Job], groups: list[Group], control_hz: int, progress: Callable[[float], None] | None,
               done_before: float) -> list[tuple[RunLog | None, str | None]]:  # fmt: skip
    """Fly ``jobs`` (vehicle ``i`` = ``jobs[i]``) with the built ``groups``; one ``(log, error)`` per job."""
    from hexa_gym.vector.tasks import FixedTaskVectorEnv
    from hexa_gym.wrappers.vector import VectorSubset

    built: dict[tuple[str, float], Scenario] = {}  # one scenario object (so one task object) per name and scale
    for job in jobs:
        key = (job.scenario, float(job.time_scale))
        if key not in built:
            built[key] = job.scenario_spec
    scenarios = [built[(job.scenario, float(job.time_scale))] for job in jobs]
    n = len(jobs)
    steps_of = np.array([episode_steps(s.duration_s, control_hz) for s in scenarios], dtype=float)
    costs = np.array([job.cost() for job in jobs], dtype=float)
    try:  # a case that the engine or a wrapper rejects: every run of the batch is an error run, as on PyBullet
        env = FixedTaskVectorEnv(
            [s.task for s in scenarios],
            [s.initial_state for s in scenarios],
            duration=max(s.duration_s for s in scenarios),
            physics_hz=PHYSICS_HZ,
            control_hz=control_hz,
        )
        env.compute_rewards = False  # the runs' logs and metrics do not read them
        tap = _truth_tap(env)
        chain: Any = tap
        subsets = []  # (the layer, its vehicles): paused once all its runs have ended
        for layer in plan_layers(scenarios):

            def make(view: Any, layer: Layer = layer) -> Any:
                return layer.factory(view, **layer.kwargs, source=layer.source)

            chain = VectorSubset(chain, make, layer.vehicles, report=False)
            subsets.append((chain, np.array(layer.vehicles)))
    except Exception as exc:
        failure = f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=4)}"
        return [(error_log(failure), failure) for _ in jobs]
    nominal = env.params
    omega_limit = float(nominal.omega_max) * (1.0 - 1e-6)
    rec = _Recorder(n)
    crash: list[tuple[float, str] | None] = [None] * n
    active = np.ones(n, dtype=bool)
    actions = np.zeros((n, nominal.n_rotors))
    estimate = np.full((n, 6), np.nan)
    policy_sat = np.zeros(n, dtype=bool)
    members = [(g, _rows(g.vehicles), len(g.vehicles), _estimate_source(g.policy)) for g in groups]
    step = 0
    try:
        obs, info = chain.reset(seed=[int(job.seed) for job in jobs])
        for g, *_ in members:
            if hasattr(g.policy, "reset"):
                g.policy.reset()
        start = True
        while active.any():
            for g, ids, k, src in members:
                if not (start or active[ids].any()):  # its runs have ended: their last actions stand
                    continue
                a, _ = g.policy.predict(obs[ids], episode_start=start, deterministic=True)
                actions[ids] = np.asarray(a, dtype=float).reshape(k, -1)
                est = _estimates(g.policy, k, src)
                estimate[ids] = np.nan if est is None else est
                policy_sat[ids] = _policy_saturated(g.policy, k)
            start = False
            obs, _, terminated, truncated, info = chain.step(actions)
            step += 1
            truth = tap.last_obs
            row = rec.row()
            row["t"][:] = info["sim_time"]
            row["x1"][:] = truth[:, X1]
            row["x2"][:] = truth[:, X2]
            row["ref_pose"][:] = truth[:, REF_POSE]
            row["ref_vel"][:] = truth[:, REF_VEL]
            row["action"][:] = actions
            row["rotor_speeds"][:] = info["rotor_speeds"]
            # a rotor at a limit (min/max: the any() of the comparisons, NaN included, at a third of the cost)
            at_limit = (actions.min(axis=1) <= 0.0) | (actions.max(axis=1) >= omega_limit)
            env_sat = at_limit | (np.asarray(info["n_clipped"]) > 0) | np.asarray(info["saturated"]).any(axis=1)
            row["saturated"][:] = env_sat | policy_sat
            row["force_world"][:] = info["external_force_world"]
            row["torque_body"][:] = info["external_torque_body"]
            row["estimate"][:] = estimate
            rec.advance(active)
            miss = truth[:, REF_POSE][:, :3] - truth[:, POSITION]
            error = np.sqrt((miss * miss).sum(axis=1))  # np.linalg.norm's formula, without its wrapper
            t = np.asarray(info["sim_time"], dtype=float)
            for i in np.flatnonzero(active & (terminated | (error > DIVERGENCE_M) | (step >= steps_of))).tolist():
                if terminated[i]:
                    crash[i] = (float(t[i]), str(info["crash_reason"][i] or "terminated"))
                elif error[i] > DIVERGENCE_M:
                    crash[i] = (float(t[i]), "divergence")
                active[i] = False
                env.idle[i] = True
                for layer, ids in subsets:
                    layer.paused = layer.paused or not active[ids].any()
            if progress is not None and rec.k == 0:  # each run's cost, in the share of its steps flown
                progress(done_before + float(costs @ (np.minimum(step, steps_of) / steps_of)))
    except Exception as exc:  # the batch stops; its unfinished runs are recorded as errors, the sweep goes on
        failure = f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=4)}"
        unfinished = active.copy()
    else:
        failure, unfinished = None, np.zeros(n, dtype=bool)
    finally:
        chain.close()
    rec.flush()
    out: list[tuple[RunLog | None, str | None]] = []
    for i in range(n):
        cols = rec.columns(i)
        crashed, t_crash, reason = crash[i] is not None, None, None
        if crashed:
            t_crash, reason = crash[i]
        error = failure if unfinished[i] else None
        if error is not None:
            crashed, reason = True, "error"
            t_crash = float(cols["t"][-1]) if len(cols["t"]) else 0.0
        log = RunLog(
            **cols,
            mass_nominal=float(nominal.mass),
            hover_speed=float(nominal.hover_speed),
            omega_max=float(nominal.omega_max),
            crashed=crashed,
            crash_time_s=t_crash,
            crash_reason=reason,
            error=error,
        )
        out.append((log, error))
    return out


# ---------------------------------------------------------------------------------------------- one batch
def run_batch(
    batch: list[Job], control_hz: int, progress: Callable[[float], None] | None = None, done_before: float = 0.0
) -> list[tuple[dict[str, Any], RunLog, float]]:
    """Fly ``batch`` (jobs whose policies run at ``control_hz``) as one batch of vehicles; ``(entry, log, seconds)``
    per job, in its order. ``progress(done_before + cost flown)`` is called after every block of steps."""
    t0 = time.perf_counter()
    results: dict[int, tuple[dict[str, Any], RunLog, float]] = {}
    groups = plan_groups(batch)
    for g in groups:
        build_group(g, control_hz)
    flying = merge_groups([g for g in groups if g.error is None])
    for g in groups:
        if g.error is not None:
            for i in g.vehicles:
                log = error_log(g.error)
                results[i] = (run_entry(batch[i], log, g.config), log, 0.0)
    ids = [i for g in flying for i in g.vehicles]
    if ids:
        local = {i: j for j, i in enumerate(ids)}
        regrouped = [regroup(g, local) for g in stack_groups(flying)]
        logs = _fly_batch([batch[i] for i in ids], regrouped, control_hz, progress, done_before)
        wall = time.perf_counter() - t0
        costs = np.array([batch[i].cost() for i in ids], dtype=float)
        share = wall * costs / costs.sum()
        config = {i: g.config for g in flying for i in g.vehicles}
        for j, i in enumerate(ids):
            log, _ = logs[j]
            results[i] = (run_entry(batch[i], log, config[i]), log, float(share[j]))
    return [results[i] for i in range(len(batch))]
