"""The sweep on the vector engine: its jobs grouped by control rate into batches, flown side by side.

:func:`run_jobs` takes the :class:`~hexa_gym.evaluation.runner.Job` list of a sweep and returns, in its order,
``(entry, log, seconds)`` exactly as the PyBullet engine's :func:`~hexa_gym.evaluation.runner.execute` gives them;
:func:`run_sweep` adds the progress bar and saves the logs. The jobs of every policy at one control rate fly as one
batch of vehicles (:mod:`hexa_gym.evaluation.vector_batch`, which says how); with several batches, the one with
the most control steps flies in the calling process and the others in spawned workers.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from hexa_gym.evaluation.metrics import RunLog
from hexa_gym.evaluation.registry import POLICIES
from hexa_gym.evaluation.runner import CostProgress, Job, error_log, run_entry, save_log
from hexa_gym.evaluation.vector_batch import run_batch
from hexa_gym.task.settings import episode_steps


def check_jobs(jobs: list[Job]) -> None:
    """``ValueError`` naming the first scenario whose wrappers have no vector twin (before anything runs)."""
    seen: set[str] = set()
    for job in jobs:
        if job.scenario not in seen:
            seen.add(job.scenario)
            job.scenario_spec.vector_factories()


def _portable(jobs: list[Job]) -> bool:
    """Whether a fresh process knows every job's scenario and policy by name (built in, or an entry point):
    only then may the batches run in worker processes."""
    from hexa_gym.evaluation.scenarios import SCENARIO_NAMES

    return all(
        job.scenario in SCENARIO_NAMES
        and getattr(POLICIES[job.policy].factory, "__module__", "").startswith("hexa_gym.")
        for job in jobs
    )


_PROGRESS_QUEUE: Any = None
"""A worker process's queue back to the parent: ``(batch index, cost flown)``."""


def _worker_init(parent_pid: int, queue: Any) -> None:
    from hexa_gym.evaluation.workers import worker_init

    global _PROGRESS_QUEUE
    worker_init(parent_pid)
    _PROGRESS_QUEUE = queue


def _worker_batch(k: int, batch: list[Job], control_hz: int, spool: str) -> list[tuple[dict[str, Any], RunLog, float]]:
    """Fly ``batch`` in a worker; its logs' arrays go to a file in ``spool`` (:func:`_spool_logs`), the rest back."""

    def report(cost: float) -> None:
        _PROGRESS_QUEUE.put((k, cost))

    return _spool_logs(run_batch(batch, control_hz, report), _spool_file(spool, k))


_NO_ROWS = np.empty(0)


def _spool_file(spool: str, k: int) -> Path:
    """The file in the folder ``spool`` through which batch ``k``'s worker hands its logs back."""
    return Path(spool) / f"batch-{k}.npy"


def _spool_logs(
    outcomes: list[tuple[dict[str, Any], RunLog, float]], path: Path
) -> list[tuple[dict[str, Any], RunLog, float]]:
    """Write the arrays of every log of ``outcomes`` to ``path`` (``np.save`` after ``np.save``, in order) and return
    the outcomes with those arrays left out; :func:`_unspool_logs` puts them back.

    A batch's logs are hundreds of MB (the 250 Hz batch of the default sweep: 504 MB). Sent back through the
    pool's pipe, they arrive 64 KB at a time, and the parent's thread that reads them takes the GIL from the batch
    flying there for every piece: 10.5 s from the worker's end to the result, with that batch slowed meanwhile.
    Through a file, they are read in one call per array."""
    with open(path, "wb") as f:
        for _, log, _ in outcomes:
            for key in RunLog._ARRAYS:
                np.save(f, getattr(log, key), allow_pickle=False)
    return [(entry, replace(log, **dict.fromkeys(RunLog._ARRAYS, _NO_ROWS)), s) for entry, log, s in outcomes]


def _unspool_logs(
    outcomes: list[tuple[dict[str, Any], RunLog, float]], path: Path
) -> list[tuple[dict[str, Any], RunLog, float]]:
    """The outcomes of :func:`_spool_logs` with their logs' arrays read back from ``path`` (then removed)."""
    with open(path, "rb") as f:
        out = [
            (entry, replace(log, **{key: np.load(f, allow_pickle=False) for key in RunLog._ARRAYS}), s)
            for entry, log, s in outcomes
        ]
    path.unlink()
    return out


def _steps(members: list[int], control_hz: int, jobs: list[Job]) -> int:
    """Control steps a batch flies: its longest run's (the Python cost of a batch goes with its steps)."""
    return max(episode_steps(jobs[i].scenario_spec.duration_s, control_hz) for i in members)


def _run_parallel(
    batches: list[tuple[list[int], int]], jobs: list[Job], lanes: int, progress: Callable[[float], None] | None
) -> dict[int, tuple[dict[str, Any], RunLog, float]]:
    """The batches on ``lanes`` processes: the batch with the most control steps (the one likely to end last) flies
    here, the others on ``lanes - 1`` spawned workers (Ctrl-C or an error here terminates them at once).

    Flying the longest batch here spares it a worker's start and the transfer of its logs back."""
    import multiprocessing as mp
    import os
    import queue as queue_module
    import shutil
    import tempfile
    from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, ThreadPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    from hexa_gym.evaluation.workers import stop_pool, worker_environment

    here = max(range(len(batches)), key=lambda k: _steps(*batches[k], jobs))
    ctx = mp.get_context("spawn")
    channel = ctx.Queue()
    ex = ProcessPoolExecutor(lanes - 1, mp_context=ctx, initializer=_worker_init, initargs=(os.getpid(), channel))
    results: dict[int, tuple[dict[str, Any], RunLog, float]] = {}
    # a worker's logs are read back on this thread while the batch here flies on: np.load reads with the GIL
    # released, on the core the finished worker left free (0.4-0.5 s for the 250 Hz batch's 504 MB)
    reader = ThreadPoolExecutor(1, thread_name_prefix="hexa_gym-unspool")
    reading: dict[int, Future[list[tuple[dict[str, Any], RunLog, float]]]] = {}
    flown = [0.0] * len(batches)
    reported = 0.0

    def collect(timeout: float) -> None:
        """Take in what the workers have done (within ``timeout`` s) and report the progress of every batch."""
        nonlocal pending, reported
        done, pending = wait(pending, timeout=timeout, return_when=FIRST_COMPLETED) if pending else (set(), pending)
        while True:
            try:
                k, cost = channel.get_nowait()
            except queue_module.Empty:
                break
            flown[k] = max(flown[k], cost)
        for fut in done:
            k = futures[fut]
            members = batches[k][0]
            try:
                reading[k] = reader.submit(_unspool_logs, fut.result(), _spool_file(spool, k))
            except BrokenProcessPool as exc:  # the worker died: its runs are error runs, the sweep goes on
                logs = [error_log(f"{type(exc).__name__}: {exc}") for _ in members]
                outcomes = [(run_entry(jobs[i], log, {}), log, float("nan")) for i, log in zip(members, logs)]
                results.update(zip(members, outcomes))
            flown[k] = sum(jobs[i].cost() for i in members)
        if progress is not None and sum(flown) > reported:
            reported = sum(flown)
            progress(reported)

    def flying_here(cost: float) -> None:
        flown[here] = cost
        collect(0.0)

    spool = tempfile.mkdtemp(prefix="hexa_gym-sweep-")  # the workers' logs (removed in the end, Ctrl-C included)
    try:
        with worker_environment():  # the workers start at the first submits
            futures = {
                ex.submit(_worker_batch, k, [jobs[i] for i in members], hz, spool): k
                for k, (members, hz) in enumerate(batches)
                if k != here
            }
        pending = set(futures)
        members, hz = batches[here]
        for i, outcome in zip(members, run_batch([jobs[i] for i in members], hz, flying_here)):
            results[i] = outcome
        flown[here] = sum(jobs[i].cost() for i in members)
        while pending:
            collect(0.25)
        collect(0.0)
        for k, read in reading.items():
            results.update(zip(batches[k][0], read.result()))
    except BaseException:
        stop_pool(ex)
        raise
    finally:
        reader.shutdown(wait=True, cancel_futures=True)  # a read under way ends before its file is removed
        shutil.rmtree(spool, ignore_errors=True)
    # every result is in: the workers exit on their own, and their interpreters' teardown (about a second with torch
    # and numba loaded) need not hold up the caller (the pool's thread joins them, at the latest at exit)
    ex.shutdown(wait=False)
    return results


def run_jobs(
    jobs: list[Job], progress: Callable[[float], None] | None = None, *, workers: int | None = None
) -> list[tuple[dict[str, Any], RunLog, float]]:
    """Run the jobs on the vector engine; return, in the order of ``jobs``, ``(entry, log, seconds)`` as
    :func:`hexa_gym.evaluation.runner._timed` returns them for the PyBullet engine.

    The jobs of all policies at one control rate fly as one batch (:mod:`~hexa_gym.evaluation.vector_batch`). With
    several batches, they run on ``workers`` processes (default: 2, or the CPU count if lower; 1: all here, one
    after the other): the batch with the most control steps here, the others on ``workers - 1`` spawned ones,
    provided a fresh process knows every scenario and policy by name (built in, or an entry point); otherwise all
    here. ``progress(cost_done)`` is called as the batches go, with the cost (:meth:`Job.cost` units, cumulative)
    flown so far: each run counts the share of its cost that its flown steps are of its steps. ``ValueError``
    naming the scenario and the wrapper if a scenario's wrapper has no vector twin, before anything runs. Ctrl-C
    (``KeyboardInterrupt``) stops it at once (the workers are terminated) and propagates; nothing is written.
    """
    import os

    jobs = list(jobs)
    check_jobs(jobs)
    by_rate: dict[int, list[int]] = {}
    for k, job in enumerate(jobs):
        by_rate.setdefault(POLICIES[job.policy].control_hz, []).append(k)
    batches = sorted(((m, hz) for hz, m in by_rate.items()), key=lambda b: -sum(jobs[k].cost() for k in b[0]))
    lanes = min(2, os.cpu_count() or 1) if workers is None else int(workers)
    lanes = min(lanes, len(batches))
    if lanes > 1 and _portable(jobs):
        results = _run_parallel(batches, jobs, lanes, progress)
    else:
        results = {}
        done = 0.0
        for members, control_hz in batches:
            outcomes = run_batch([jobs[k] for k in members], control_hz, progress, done)
            results.update(zip(members, outcomes))
            done += sum(jobs[k].cost() for k in members)
            if progress is not None:
                progress(done)
    return [results[k] for k in range(len(jobs))]


def run_sweep(
    jobs: list[Job], workers: int = 2, progress: bool = True, save_logs: bool = True
) -> tuple[list[dict[str, Any]], dict[str, float]]:
    """:func:`hexa_gym.evaluation.runner.run_sweep` on the vector engine: :func:`run_jobs` with the same
    cost-weighted progress bar, each run's log saved (``save_logs=False``: nothing written). Returns the entries in
    the order of ``jobs`` and the wall time of each run (s, by stem: its share of its batch's time)."""
    bar = CostProgress(jobs, 1, enabled=progress)
    try:
        outcomes = run_jobs(jobs, progress=bar.advance_to, workers=workers)
        bar.bar.set_description_str(f"runs {len(jobs)}/{len(jobs)}", refresh=False)
        bar.advance_to(sum(bar.costs))
    finally:
        bar.close()
    walls: dict[str, float] = {}
    runs = []
    for job, (entry, log, wall) in zip(jobs, outcomes, strict=True):
        if save_logs:
            save_log(job, log)
        runs.append(entry)
        walls[job.stem] = wall
    return runs, walls
