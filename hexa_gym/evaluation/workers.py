"""Worker processes of the sweeps: their environment, a pool that stops at once, and the stop signals.

Shared by :mod:`~hexa_gym.evaluation.runner` (compare.py), :mod:`~hexa_gym.evaluation.ray_backend` and
:mod:`~hexa_gym.evaluation.robustness`; it imports neither of them.

* :data:`WORKER_ENV`: one BLAS thread per worker, a headless matplotlib; :func:`worker_environment` starts the
  workers with it.
* :func:`process_map`: ``(k, fn(items[k]))`` as they complete on spawned processes. If the caller is
  interrupted (Ctrl-C, or :class:`Terminated` from SIGTERM), the pending runs are cancelled and the
  workers are terminated before the exception goes on, so the process ends within a second instead
  of working through its queue.
* :func:`worker_init`: each worker ignores SIGINT (a Ctrl-C to the process group is the parent's to
  handle) and, on Linux, asks the kernel for SIGTERM when its parent dies (``prctl(PR_SET_PDEATHSIG)``),
  so a parent killed with SIGKILL leaves no workers behind.
* :func:`terminate_on_sigterm`: inside it, SIGTERM raises :class:`Terminated` in the main thread.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

WORKER_ENV = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
"""Environment of every worker process (processes and Ray backends alike): one BLAS thread each. A spawned worker
must start with it (:func:`worker_environment`): BLAS reads its thread count when numpy loads, which a spawned
worker does before any initializer runs."""

PR_SET_PDEATHSIG = 1
"""``prctl`` option: the signal a process gets when its parent dies (Linux, ``<linux/prctl.h>``)."""

SIGTERM_EXIT = 143
"""Exit status of a sweep stopped by SIGTERM (128 + 15, what the shell reports for a process it killed)."""

SIGINT_EXIT = 130
"""Exit status of a sweep stopped by Ctrl-C / SIGINT (128 + 2)."""


class Terminated(BaseException):
    """Raised in the main thread by SIGTERM inside :func:`terminate_on_sigterm` (a ``BaseException``, as
    ``KeyboardInterrupt``, so that the runs' own ``except Exception`` does not swallow it)."""


def _die_with_parent(parent_pid: int) -> None:
    if sys.platform.startswith("linux"):
        import ctypes

        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
        except (OSError, AttributeError):  # no prctl: the parent's own clean-up still terminates the pool
            pass
    if os.getppid() != parent_pid:  # the parent died before the request above: go now
        os._exit(1)


@contextlib.contextmanager
def worker_environment() -> Iterator[None]:
    """:data:`WORKER_ENV` in this process's environment inside the block, so that the worker processes started
    there begin with it; the previous values come back after (this process's own BLAS, loaded already, keeps its
    threads). Without it each worker's BLAS ran one thread per core, and on this project's 2-core machine two
    workers' ADRC maps spun four threads (a robustness map: 33 s of CPU for 17 s of wall time, against 17 s with
    one thread)."""
    old = {k: os.environ.get(k) for k in WORKER_ENV}
    os.environ.update(WORKER_ENV)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def worker_init(parent_pid: int) -> None:
    """Initializer of every pool worker: :data:`WORKER_ENV`, SIGINT ignored, SIGTERM when the parent dies."""
    os.environ.update(WORKER_ENV)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent(parent_pid)


def process_map(fn: Callable[[Any], Any], items: list[Any], workers: int) -> Iterator[tuple[int, Any]]:
    """``(k, fn(items[k]))`` as they complete, on ``workers`` spawned processes (1: here, in order).

    A worker that died yields its ``BrokenProcessPool``; an item or a result that could not be sent between the
    processes (pickling) yields that exception. Any exception in the caller (Ctrl-C,
    :class:`Terminated`, an error) cancels what is pending and terminates the workers at once.
    """
    if workers <= 1:
        for k, item in enumerate(items):
            yield k, fn(item)
        return
    import multiprocessing as mp

    ex = ProcessPoolExecutor(
        max_workers=workers, mp_context=mp.get_context("spawn"), initializer=worker_init, initargs=(os.getpid(),)
    )
    try:
        with worker_environment():  # the workers start at the first submits
            futures = {ex.submit(fn, item): k for k, item in enumerate(items)}
        for fut in as_completed(futures):
            try:
                yield futures[fut], fut.result()
            except Exception as exc:  # BrokenProcessPool, or an item or result that did not pickle across
                yield futures[fut], exc
    except BaseException:
        stop_pool(ex)
        raise
    ex.shutdown(wait=False)  # every result is in: the workers' teardown need not hold up the caller


def stop_pool(ex: ProcessPoolExecutor) -> None:
    """Cancel the pending runs of ``ex`` and terminate its worker processes (they do not finish their run)."""
    procs = list(getattr(ex, "_processes", {}).values())  # the executor offers no public handle on them
    ex.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        with contextlib.suppress(Exception):
            p.terminate()
    for p in procs:
        with contextlib.suppress(Exception):
            p.join(timeout=2.0)
            if p.is_alive():
                p.kill()
    # A worker terminated while it wrote its result leaves the pool's manager thread reading a partial message
    # forever, and the interpreter joins that thread at exit. With every worker gone, closing this process's own
    # end of the result pipe gives that read an end of file, so the thread sees a broken pool and ends.
    writer = getattr(getattr(ex, "_result_queue", None), "_writer", None)
    if writer is not None:
        with contextlib.suppress(Exception):
            writer.close()


@contextlib.contextmanager
def terminate_on_sigterm() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`Terminated` in the main thread (the old handler comes back after)."""

    def handler(signum: int, frame: Any) -> None:
        raise Terminated(f"signal {signum}")

    try:
        old = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread: signals cannot be handled here
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def pid_alive(pid: int) -> bool:
    """Whether a process with this id exists (``kill(pid, 0)``; a process of another user counts as alive)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
